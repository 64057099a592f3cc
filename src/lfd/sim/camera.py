"""Camera geometry of MuJoCo cameras: pinhole intrinsics and OpenCV-convention extrinsics.

Frames: MuJoCo cameras look along their local -z with +y up. We report poses in the OpenCV
convention (x right, y down, z forward), which is what depth back-projection uses.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

import lfd._gl  # noqa: F401  (MUJOCO_GL default is set before an OpenGL context is made)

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


def metric_depth(zbuffer: np.ndarray, model: mujoco.MjModel) -> np.ndarray:
    """Reversed-Z depth buffer values (H, W) in [0, 1] (MuJoCo's ``mjDEPTH_ZEROFAR`` read-back) to
    depth [m] along the optical axis of a perspective camera, float32; the arithmetic of
    :class:`mujoco.Renderer` (float32 clip planes, float64 division), so both give identical depths."""
    extent = model.stat.extent
    znear = np.float32(model.vis.map.znear * extent)
    zfar = np.float32(model.vis.map.zfar * extent)
    c_coef = -(zfar + znear) / (zfar - znear)
    d_coef = -(np.float32(2) * zfar * znear) / (zfar - znear)
    c_coef = np.float32(-0.5) * c_coef - np.float32(0.5)
    d_coef = np.float32(-0.5) * d_coef
    return (d_coef / (zbuffer.astype(np.float64) + c_coef)).astype(np.float32)


class RGBDRenderer:
    """One kept-alive offscreen OpenGL context that renders a model's fixed cameras at ``width`` x
    ``height`` [px]: colour **and** depth from a single ``mjr_render`` pass (:class:`mujoco.Renderer`
    needs one pass per kind) when the model renders offscreen without multisampling, into read-back
    buffers allocated once; with multisampling depth takes its own pass (see :attr:`single_pass`).

    Shadows and reflections are off by default (software GL: about 3 ms instead of 50 ms a frame).
    :meth:`render` keeps the last frame of every camera, keyed by the simulation state (time, ``qpos``,
    mocap poses, geom and material colours), so asking again for an unchanged scene costs nothing: e.g.
    the detection and the recorded cloud taken at the same instant share one render. Call
    :meth:`invalidate` after any other change of the model's appearance between renders of one state.
    """

    def __init__(self, model: mujoco.MjModel, width: int, height: int, *, shadows: bool = False,
                 reflections: bool = False) -> None:
        from mujoco import gl_context

        self.model = model
        self.width, self.height = int(width), int(height)
        if self.width > model.vis.global_.offwidth or self.height > model.vis.global_.offheight:
            raise ValueError(f"render size {self.width}x{self.height} exceeds the model's offscreen buffer "
                             f"{model.vis.global_.offwidth}x{model.vis.global_.offheight}")
        self._gl = gl_context.GLContext(self.width, self.height)
        self._gl.make_current()
        self._con: mujoco.MjrContext | None = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
        self._con.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self._scene = mujoco.MjvScene(model, maxgeom=max(1000, 2 * model.ngeom))
        self._option = mujoco.MjvOption()
        self._perturb = mujoco.MjvPerturb()
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self._rgb = np.empty((self.height, self.width, 3), np.uint8)
        self._z = np.empty((self.height, self.width), np.float32)
        self._shadows, self._reflections = bool(shadows), bool(reflections)
        self._cache: dict[tuple[int, bool], tuple[bytes, np.ndarray, np.ndarray | None]] = {}
        self.renders = 0
        #: colour and depth from one pass: exact only without multisampling (``offsamples="0"``,
        #: as in the UR-10 cell); otherwise depth takes a second, unsampled pass
        self.single_pass = int(model.vis.quality.offsamples) == 0

    def _state_key(self, data: mujoco.MjData) -> bytes:
        m = self.model  # appearance edited at run time (e.g. the table's colour) counts as a new state
        return np.float64(data.time).tobytes() + data.qpos.tobytes() + data.mocap_pos.tobytes() \
            + data.mocap_quat.tobytes() + m.geom_rgba.tobytes() + m.mat_rgba.tobytes() + m.geom_matid.tobytes()

    def invalidate(self) -> None:
        """Forget the kept frames (the next :meth:`render` of every camera renders anew)."""
        self._cache.clear()

    def render(self, data: mujoco.MjData, camera_id: int, *, depth: bool = True
               ) -> tuple[np.ndarray, np.ndarray | None]:
        """RGB (H, W, 3) uint8 and, if ``depth``, depth (H, W) float32 [m along the optical axis;
        background beyond the far plane] of fixed camera ``camera_id`` for the state in ``data``.

        The arrays are the renderer's kept frames: treat them as read-only."""
        if self._con is None:
            raise RuntimeError("render called after close")
        key = self._state_key(data)
        for want_depth in ((True,) if depth else (False, True)):
            hit = self._cache.get((int(camera_id), want_depth))
            if hit is not None and hit[0] == key:
                return hit[1], hit[2] if depth else None
        self._camera.fixedcamid = int(camera_id)
        mujoco.mjv_updateScene(self.model, data, self._option, self._perturb, self._camera,
                               mujoco.mjtCatBit.mjCAT_ALL, self._scene)
        flags = self._scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self._shadows
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = self._reflections
        self._gl.make_current()
        mujoco.mjr_render(self._rect, self._scene, self._con)
        single = depth and self.single_pass
        mujoco.mjr_readPixels(self._rgb, self._z if single else None, self._rect, self._con)
        if depth and not single:
            # multisampled colour: depth read back from it is resolved off the pixel centres, so
            # depth gets its own unsampled pass, as mujoco.Renderer does it (segment mode)
            flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
            mujoco.mjr_render(self._rect, self._scene, self._con)
            mujoco.mjr_readPixels(None, self._z, self._rect, self._con)
            flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = False
            self.renders += 1
        self.renders += 1
        rgb = self._rgb[::-1].copy()  # OpenGL rows run bottom-up
        z = metric_depth(self._z[::-1], self.model) if depth else None
        for arr in (rgb, z):
            if arr is not None:
                arr.flags.writeable = False
        self._cache[(int(camera_id), depth)] = (key, rgb, z)
        return rgb, z

    def close(self) -> None:
        """Free the OpenGL context (idempotent)."""
        if self._con is not None:
            self._gl.make_current()
            self._con.free()
            self._con = None
            self._gl.free()
        self._cache.clear()


__all__ = [
    "MUJOCO_TO_OPENCV",
    "CameraIntrinsics",
    "RGBDRenderer",
    "metric_depth",
]
