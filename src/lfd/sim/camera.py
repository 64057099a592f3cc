"""Camera geometry of MuJoCo cameras: pinhole intrinsics and OpenCV-convention extrinsics.

Frames: MuJoCo cameras look along their local -z with +y up. We report poses in the OpenCV
convention (x right, y down, z forward), which is what depth back-projection uses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Maps a MuJoCo camera frame to the OpenCV camera frame (flip y and z).
MUJOCO_TO_OPENCV = np.diag([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics for an image of ``width`` x ``height`` pixels.

    ``fx, fy`` in pixels; ``cx, cy`` the principal point in pixel-index coordinates (the centre of
    pixel (u, v) is at (u, v)).
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_fovy(cls, fovy_deg: float, width: int, height: int) -> CameraIntrinsics:
        """Square pixels with vertical field of view ``fovy_deg`` [deg], as MuJoCo renders."""
        fy = 0.5 * height / np.tan(np.deg2rad(fovy_deg) / 2.0)
        return cls(width, height, fy, fy, (width - 1) / 2.0, (height - 1) / 2.0)

    def matrix(self) -> np.ndarray:
        """The 3 x 3 camera matrix K."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def project(self, points_cam: np.ndarray) -> np.ndarray:
        """Project points (N, 3) in the OpenCV camera frame [m] to pixels (N, 2) (u, v)."""
        p = np.asarray(points_cam, dtype=float)
        return np.stack([self.fx * p[:, 0] / p[:, 2] + self.cx, self.fy * p[:, 1] / p[:, 2] + self.cy], axis=1)

    def backproject(self, depth: np.ndarray) -> np.ndarray:
        """Depth image (H, W) [m, along the optical axis] to points (H, W, 3) in the camera frame."""
        h, w = depth.shape
        u = np.arange(w, dtype=np.float64)[None, :]
        v = np.arange(h, dtype=np.float64)[:, None]
        z = depth.astype(np.float64)
        return np.stack([(u - self.cx) * z / self.fx, (v - self.cy) * z / self.fy, z], axis=-1)


__all__ = [
    "MUJOCO_TO_OPENCV",
    "CameraIntrinsics",
]
