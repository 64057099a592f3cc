"""Block poses from images: overhead detection through the calibration file, and a fine pose from the
wrist camera held straight above a block (practical section 4.2.1, extended with a yaw).

Overhead (:func:`detect_blocks`): background subtraction and blobs (:func:`~lfd.perception.localization.
localize_blobs`), every blob pixel mapped to the robot (base) frame through the calibration, and the
blob's footprint described by its centroid and its minimum-area rectangle (length >= width [m] and the
direction of the long side). The overhead image may be rendered at an integer multiple of the
calibration's image size (``supersample``): pixel indices are mapped back to the calibrated size
(``u = (u_s + 0.5) / s - 0.5``) so the same calibration applies.

Wrist (:func:`wrist_block_pose`): in an image from the wrist camera looking straight down, the block
is the saturated blob nearest the image centre (chroma against an achromatic table, so shadows drop
out); its outline pixels are cast onto the horizontal plane of the block's top (camera pose from the
arm's kinematics) and described the same way, now at about 0.3 mm per pixel instead of 1.9.

Yaw with symmetry (:func:`block_yaw`): the footprint rectangle gives the long-side direction modulo pi
(a 2-fold symmetric box) or, when the sides are nearly equal, modulo pi/2; the catalogue's block
geometry decides which applies (local x is the long side of every box and prism; a cylinder has no
yaw). Frames: xy in the Katana base frame (overhead) or the world (wrist) [m]; yaws [rad] about +z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError
from lfd.learn.calibration import Calibration
from lfd.perception.localization import localize_blobs
from lfd.sim.camera import CameraIntrinsics


@dataclass(frozen=True)
class Footprint:
    """A blob's footprint on the table plane.

    Attributes:
        xy: centroid (2,) [m] (frame of the mapping used).
        length, width: sides of the minimum-area rectangle [m], ``length >= width``.
        axis_yaw: direction of the long side [rad], in (-pi/2, pi/2].
        area_px: blob size [px].
        hue_deg: mean hue of the blob's central pixels [deg] (NaN if not measured).
    """

    xy: np.ndarray
    length: float
    width: float
    axis_yaw: float
    area_px: int
    hue_deg: float = float("nan")

    @property
    def elongation(self) -> float:
        """``length / width`` (1 for a square or a disc)."""
        return self.length / max(self.width, 1e-9)

    def to_dict(self) -> dict[str, object]:
        return {"xy": self.xy.tolist(), "length_m": self.length, "width_m": self.width,
                "axis_yaw": self.axis_yaw, "area_px": self.area_px, "hue_deg": self.hue_deg}


def _wrap_half(a: float) -> float:
    """Wrap an axis direction to (-pi/2, pi/2]."""
    a = float((a + np.pi / 2) % np.pi - np.pi / 2)
    return np.pi / 2 if a <= -np.pi / 2 + 1e-12 else a


def footprint_of(points_xy: npt.ArrayLike, area_px: int | None = None) -> Footprint:
    """Footprint of table points (N, 2) [m] (a blob's pixels or its outline, mapped to the table)."""
    import cv2

    p = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    if len(p) < 3:
        raise InvalidInputError(f"a footprint needs at least 3 points, got {len(p)}")
    centre = p.mean(axis=0)
    scale = 1e4  # cv2 wants a modest coordinate range: 0.1 mm units around the centroid
    (_, _), (w, h), ang = cv2.minAreaRect(((p - centre) * scale).astype(np.float32))
    w, h = w / scale, h / scale
    a = np.deg2rad(ang)
    long_yaw = a if w >= h else a + np.pi / 2  # cv2's angle is that of the "width" side
    return Footprint(centre, float(max(w, h)), float(min(w, h)), _wrap_half(long_yaw),
                     int(len(p) if area_px is None else area_px))


@dataclass(frozen=True)
class OverheadDetection:
    """A blob of the overhead image: its pixel centroid, its footprint in the robot frame, its pixels."""

    centroid_px: np.ndarray
    footprint: Footprint
    bbox_px: tuple[int, int, int, int]


def detect_blocks(image: npt.ArrayLike, background: npt.ArrayLike, calibration: Calibration, *,
                  supersample: int = 1, threshold: float = 20.0, min_area: int = 40, max_obj: int = 10,
                  exclude_mask: npt.ArrayLike | None = None) -> list[OverheadDetection]:
    """Blobs of an overhead RGB image (H, W, 3) against its empty-table background, as robot-frame
    footprints (largest first). ``min_area`` is in pixels of the calibrated image size."""
    import cv2

    s = int(supersample)
    if s < 1:
        raise InvalidInputError(f"supersample: expected >= 1, got {supersample}")
    loc = localize_blobs(image, background, max_obj=max_obj, threshold=threshold, min_area=min_area * s * s,
                         exclude_mask=exclude_mask, open_radius=s)
    n, labels = cv2.connectedComponents(loc.mask.astype(np.uint8), connectivity=8)
    out = []
    for b in loc.blobs:
        u0, v0 = (int(round(c)) for c in b.centroid_px)
        lab = labels[min(max(v0, 0), labels.shape[0] - 1), min(max(u0, 0), labels.shape[1] - 1)]
        if lab == 0:  # a ring-shaped blob's centroid outside it: take the bbox pixels
            x, y, w, h = b.bbox
            vs, us = np.nonzero(loc.mask[y:y + h, x:x + w])
            vs, us = vs + y, us + x
        else:
            vs, us = np.nonzero(labels == lab)
        uv = (np.stack([us, vs], axis=1).astype(np.float64) + 0.5) / s - 0.5
        xy = calibration.pixel_to_robot(uv)
        cen = (b.centroid_px + 0.5) / s - 0.5
        fp = footprint_of(xy, b.area_px // (s * s))
        fp = Footprint(calibration.pixel_to_robot(cen), fp.length, fp.width, fp.axis_yaw, fp.area_px)
        out.append(OverheadDetection(cen, fp, b.bbox))
    return out


def chroma(image: npt.ArrayLike) -> np.ndarray:
    """Distance of each pixel's colour from the grey axis (H, W) [0-255 units]: ~0 on the grey table and
    in shadows, large on the saturated blocks."""
    img = np.asarray(image, dtype=np.float32)
    g = img.mean(axis=2, keepdims=True)
    return np.linalg.norm(img - g, axis=2)


def _nearest_component(mask: np.ndarray, min_area: int) -> np.ndarray | None:
    """The connected component of ``mask`` nearest the image centre (bool (H, W)), or None."""
    import cv2

    n, labels, stats, cents = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    h, w = mask.shape
    best, best_d = 0, np.inf
    for i in range(1, n):
        if stats[i, cv2.CC_STAT_AREA] < min_area:
            continue
        comp_d = float(np.hypot(cents[i, 0] - (w - 1) / 2, cents[i, 1] - (h - 1) / 2))
        if labels[h // 2, w // 2] == i:
            comp_d = -1.0  # the component under the optical axis wins
        if comp_d < best_d:
            best, best_d = i, comp_d
    return None if best == 0 else labels == best


def wrist_block_pose(image: npt.ArrayLike, cam2world: npt.ArrayLike, intrinsics: CameraIntrinsics,
                     plane_z: float, *, threshold: float = 40.0, min_area: int = 300,
                     hue_tol_deg: float = 20.0) -> Footprint | None:
    """Footprint [m, world] of the block nearest the centre of a wrist image (H, W, 3) taken looking
    down, cast onto the plane ``z = plane_z`` [m, world] (the block's top); None if no blob.

    The blob is the saturated region nearest the optical axis; it is then cut to the pixels whose hue
    lies within ``hue_tol_deg`` of that region's central hue, which separates a block from another of
    a different colour that touches it (a block on the tower and the one below it)."""
    import cv2

    img = np.ascontiguousarray(np.asarray(image, dtype=np.uint8))
    mask = (chroma(img) > threshold).astype(np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8)).astype(bool)
    comp = _nearest_component(mask, min_area)
    if comp is None:
        return None
    hue = cv2.cvtColor(img, cv2.COLOR_RGB2HSV)[..., 0].astype(np.float64) * 2.0  # degrees
    h, w = comp.shape
    vs, us = np.nonzero(comp)
    d = np.hypot(us - (w - 1) / 2, vs - (h - 1) / 2)
    central = d <= np.percentile(d, 10)
    ang = np.deg2rad(hue[vs[central], us[central]])
    h0 = np.rad2deg(np.arctan2(np.sin(ang).mean(), np.cos(ang).mean()))
    dh = np.abs((hue - h0 + 180.0) % 360.0 - 180.0)
    comp2 = _nearest_component(mask & (dh <= hue_tol_deg), min_area)
    if comp2 is not None:
        comp = comp2
    vs, us = np.nonzero(comp)
    t = np.asarray(cam2world, dtype=float)
    rays_cam = np.stack([(us - intrinsics.cx) / intrinsics.fx, (vs - intrinsics.cy) / intrinsics.fy,
                         np.ones(len(us))], axis=1)
    rays = rays_cam @ t[:3, :3].T
    lam = (plane_z - t[2, 3]) / rays[:, 2]
    pts = t[:3, 3] + lam[:, None] * rays
    fp = footprint_of(pts[:, :2], int(len(us)))
    return Footprint(fp.xy, fp.length, fp.width, fp.axis_yaw, fp.area_px, float(h0 % 360.0))


#: Hue [deg] of the blocks' colour names (:attr:`lfd.sim.katana_scene.BlockInfo.colour`), from the scene's
#: material colours (e.g. red 0.85 0.12 0.1 -> 1 deg).
COLOUR_HUE_DEG = {"red": 1.0, "yellow": 49.0, "green": 131.0, "blue": 224.0, "purple": 289.0}


def hue_distance(a: float, b: float) -> float:
    """Circular distance between two hues [deg]."""
    return float(abs((a - b + 180.0) % 360.0 - 180.0))


def block_yaw(footprint: Footprint, size_xy: tuple[float, float], rotation_symmetric: bool = False) -> float:
    """Block yaw [rad] from a footprint, with the block's symmetry: a disc has none (0); a block whose
    local x side is the longer (``size_xy[0] > size_xy[1]``) has yaw = the long side's direction
    (mod pi); a square block's yaw is the rectangle's side direction mod pi/2."""
    if rotation_symmetric:
        return 0.0
    sx, sy = size_xy
    if abs(sx - sy) < 1e-9:
        return float((footprint.axis_yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4)
    return footprint.axis_yaw if sx > sy else _wrap_half(footprint.axis_yaw + np.pi / 2)


def yaw_error(a: float, b: float, period: float) -> float:
    """Smallest difference [rad] between two yaws known modulo ``period`` (pi, pi/2; 0 = none)."""
    if period <= 0:
        return 0.0
    d = (a - b) % period
    return float(min(d, period - d))


__all__ = [
    "COLOUR_HUE_DEG",
    "Footprint",
    "OverheadDetection",
    "block_yaw",
    "chroma",
    "detect_blocks",
    "footprint_of",
    "hue_distance",
    "wrist_block_pose",
    "yaw_error",
]
