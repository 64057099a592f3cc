"""Point clouds from the cell's depth cameras, and object positions from them (study section 3.4).

Pipeline (each step a function tests can call alone):

1. :func:`render_cloud` renders one camera (RGB + depth), adds seeded depth noise, back-projects the
   depth image to points in the OpenCV camera frame and maps them to the world with the camera's
   ``cam2world`` (the *believed* extrinsics: :func:`perturb_extrinsics` makes them drift like the
   study's Kinects).
2. :func:`merge_clouds` concatenates the four clouds; :func:`passthrough` keeps a world-frame box
   (the table area up to 10 cm above its surface).
3. Per object, :class:`~lfd.perception.color_filter.RGBThreshold` keeps its colour and
   :func:`remove_statistical_outliers` removes stray points (PCL's StatisticalOutlierRemoval).
4. :func:`estimate_position` turns the object's points into a position.

Position estimate. The study averaged the points. A mean of *surface* points is biased: the cameras
see only the top and the sides facing them, so the mean sits above the centre (for a 7 cm ball about
1.5 cm too high) and toward the cameras that see most of the object. The default ``"extent"``
method uses the centre of the visible extent instead: x and y are the midpoint of the robust
(2nd..98th percentile) extent of the points, z is half-way between the table surface and the top of
the object (the 98th percentile of z). It needs no object model, so it also works for a toppled
duck. ``"mean"`` is the study's plain average, kept for comparison.

All positions are in the world frame [m]; colours are 8-bit RGB.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np
import numpy.typing as npt
from scipy.spatial import cKDTree

from lfd.errors import InvalidInputError
from lfd.perception.color_filter import RGBThreshold
from lfd.sim.camera import CameraIntrinsics
from lfd.sim.cell import Cell
from lfd.sim.transforms import make_transform
from lfd.validation import check_array, check_choice

POSITION_METHODS = ("extent", "mean")


@dataclass(frozen=True)
class PointCloud:
    """Points (N, 3) float32 [m] in the world frame with their colours (N, 3) uint8."""

    points: np.ndarray
    colors: np.ndarray

    def __post_init__(self) -> None:
        if self.points.ndim != 2 or self.points.shape[1] != 3:
            raise InvalidInputError(f"points: expected shape (*, 3), got {self.points.shape}")
        if self.colors.shape != self.points.shape:
            raise InvalidInputError(f"colors: expected shape {self.points.shape}, got {self.colors.shape}")

    def __len__(self) -> int:
        return int(self.points.shape[0])

    def select(self, mask: np.ndarray) -> PointCloud:
        """The points where ``mask`` (N,) bool is true (or at the given indices)."""
        return PointCloud(self.points[mask], self.colors[mask])

    @classmethod
    def empty(cls) -> PointCloud:
        return cls(np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint8))


def perturb_extrinsics(cam2world: npt.ArrayLike, rng: np.random.Generator, *, translation_m: float = 0.0,
                       rotation_deg: float = 0.0) -> np.ndarray:
    """A drifted copy of ``cam2world`` (4, 4): the camera believed to be where it no longer is.

    The drift is a rotation of ``rotation_deg`` [deg] about a random axis through the camera centre
    and a translation of ``translation_m`` [m] in a random direction (fixed magnitudes, random
    directions drawn from ``rng``).
    """
    t = check_array(cam2world, "cam2world", (4, 4))
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = np.deg2rad(rotation_deg)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    rot = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)
    shift = rng.normal(size=3)
    shift *= translation_m / np.linalg.norm(shift)
    return make_transform(rot @ t[:3, :3], t[:3, 3] + shift)


class FastRenderer:
    """An offscreen renderer with shadows and reflections off, for RGB-D capture of a cell's cameras.

    With software OpenGL a 320 x 240 RGB frame costs about 50 ms with shadows and 3 ms without,
    which decides whether the four-camera vision can run at 5 Hz during a push. Colour and depth
    come from one render pass (:meth:`rgbd`), and a frame of an unchanged scene is not rendered
    again (see :class:`lfd.sim.camera.RGBDRenderer`). Returned images are read-only.
    """

    def __init__(self, cell: Cell, width: int, height: int) -> None:
        from lfd.sim.camera import RGBDRenderer

        self.cell = cell
        self.width, self.height = int(width), int(height)
        self._renderer = RGBDRenderer(cell.model, self.width, self.height)

    @property
    def renders(self) -> int:
        """Render passes made so far."""
        return self._renderer.renders

    def rgbd(self, camera: str, data: mujoco.MjData | None = None) -> tuple[np.ndarray, np.ndarray]:
        """RGB (H, W, 3) uint8 and depth (H, W) float32 [m along the optical axis], one pass, of the
        cell's live state or of ``data`` (a kept copy of an earlier state of the same model)."""
        rgb, depth = self._renderer.render(self.cell.data if data is None else data, self.cell.camera_id(camera),
                                           depth=True)
        assert depth is not None
        return rgb, depth

    def rgb(self, camera: str) -> np.ndarray:
        """RGB image (H, W, 3) uint8."""
        return self._renderer.render(self.cell.data, self.cell.camera_id(camera), depth=False)[0]

    def depth(self, camera: str) -> np.ndarray:
        """Depth image (H, W) float32 [m along the optical axis]."""
        return self.rgbd(camera)[1]

    def invalidate(self) -> None:
        """Forget kept frames (after changing the model's colours or materials)."""
        self._renderer.invalidate()

    def close(self) -> None:
        self._renderer.close()


_RAYS: dict[tuple, np.ndarray] = {}


def world_rays(k: CameraIntrinsics, rot: np.ndarray) -> np.ndarray:
    """Per pixel the world-frame direction (H, W, 3) of unit optical depth: ``rot @ ((u - cx) / fx,
    (v - cy) / fy, 1)`` for a camera with intrinsics ``k`` and ``cam2world`` rotation ``rot`` (3, 3).
    A point of depth z [m] at pixel (u, v) lies at ``z * rays[v, u] + cam2world translation``.
    Kept for the last few cameras (fixed cameras ask for the same grid at every frame)."""
    key = (k.width, k.height, k.fx, k.fy, k.cx, k.cy, np.asarray(rot, dtype=float).tobytes())
    rays = _RAYS.get(key)
    if rays is None:
        if len(_RAYS) >= 64:
            _RAYS.clear()
        u = (np.arange(k.width, dtype=np.float64) - k.cx) / k.fx
        v = (np.arange(k.height, dtype=np.float64) - k.cy) / k.fy
        cam = np.stack(np.broadcast_arrays(u[None, :], v[:, None], np.ones((1, 1))), axis=-1)
        rays = cam @ np.asarray(rot, dtype=float).T
        rays.flags.writeable = False
        _RAYS[key] = rays
    return rays


def render_cloud(cell: Cell, camera: str, width: int = 320, height: int = 240, *,
                 cam2world: npt.ArrayLike | None = None, depth_noise_m: float = 0.0,
                 rng: np.random.Generator | None = None, max_depth_m: float = 4.0,
                 renderer: FastRenderer | None = None,
                 pixel_mask: Callable[[np.ndarray], np.ndarray] | None = None,
                 box: tuple[np.ndarray, np.ndarray] | None = None, noise: np.ndarray | None = None,
                 data: mujoco.MjData | None = None) -> PointCloud:
    """Render ``camera`` (RGB + depth) and return its points in the world frame.

    Args:
        cam2world: extrinsics (4, 4) used to map the points (OpenCV camera frame to world);
            defaults to the camera's true pose. Pass a perturbed one to simulate calibration drift.
        depth_noise_m: standard deviation [m] of Gaussian noise added to every depth pixel
            (needs ``rng``).
        max_depth_m: pixels farther than this (and the background) are dropped.
        renderer: a :class:`FastRenderer` of this size (no shadows); default the cell's renderer.
        pixel_mask: optional ``f(rgb (H, W, 3)) -> (H, W) bool`` applied before back-projection
            (a colour filter run on the image, so only the object's pixels become points).
        box: optional pass-through box (lower (3,), upper (3,)) [m, world]: only points inside it
            are kept (the same as :func:`passthrough` on the result, without building the rest).
        noise: the depth noise (H, W) [m] already drawn for this frame (see
            :meth:`VisionSystem.draw_noise`), added instead of drawing from ``rng``.
        data: render this kept state of the cell's model instead of the live one (needs ``renderer``).
    """
    if renderer is not None:
        rgb, depth32 = renderer.rgbd(camera, data)
        depth = depth32.astype(np.float64)
    elif data is not None:
        raise InvalidInputError("rendering a kept state (data) needs a FastRenderer (renderer)")
    else:
        rgb = cell.render_rgb(camera, width, height)
        depth = cell.render_depth(camera, width, height).astype(np.float64)
    if noise is not None:
        if noise.shape != depth.shape:
            raise InvalidInputError(f"noise: expected shape {depth.shape}, got {noise.shape}")
        depth += noise
    elif depth_noise_m > 0:
        if rng is None:
            raise InvalidInputError("depth_noise_m > 0 needs a seeded rng")
        depth += rng.normal(0.0, depth_noise_m, size=depth.shape)
    valid = (depth > 0.0) & (depth < max_depth_m)
    if pixel_mask is not None:
        valid &= pixel_mask(rgb)
    v, u = np.nonzero(valid)
    z = depth[v, u]
    k = cell.camera_intrinsics(camera, width, height)
    t = cell.camera_pose(camera) if cam2world is None else check_array(cam2world, "cam2world", (4, 4))
    pts = z[:, None] * world_rays(k, t[:3, :3])[v, u]
    pts += t[:3, 3]
    if box is not None:
        keep = in_box(pts, box[0], box[1])
        pts, v, u = pts[keep], v[keep], u[keep]
    return PointCloud(pts.astype(np.float32), rgb[v, u])


def merge_clouds(clouds: Sequence[PointCloud]) -> PointCloud:
    """One cloud holding every point of ``clouds``."""
    if not clouds:
        return PointCloud.empty()
    return PointCloud(np.concatenate([c.points for c in clouds]), np.concatenate([c.colors for c in clouds]))


def passthrough(cloud: PointCloud, lower: npt.ArrayLike, upper: npt.ArrayLike) -> PointCloud:
    """Keep the points inside the world-frame box ``lower`` (3,) .. ``upper`` (3,) [m]."""
    lo = check_array(lower, "lower", (3,))
    hi = check_array(upper, "upper", (3,))
    return cloud.select(in_box(cloud.points, lo, hi))


def in_box(points: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """(N,) bool: the points (N, 3) inside the axis-aligned box ``lower`` .. ``upper`` [m], bounds included."""
    return np.all((points >= lower) & (points <= upper), axis=1)


def remove_statistical_outliers(cloud: PointCloud, k: int = 8, std_ratio: float = 2.0) -> PointCloud:
    """PCL-style statistical outlier removal.

    For each point the mean distance to its ``k`` nearest neighbours is computed; points whose mean
    distance exceeds (mean + ``std_ratio`` * std) over the cloud are dropped. Clouds with at most
    ``k`` points are returned unchanged.
    """
    n = len(cloud)
    if n <= k:
        return cloud
    tree = cKDTree(cloud.points)
    dist, _ = tree.query(cloud.points, k=k + 1)
    mean_d = dist[:, 1:].mean(axis=1)
    limit = mean_d.mean() + std_ratio * mean_d.std()
    return cloud.select(mean_d <= limit)


def voxel_downsample(cloud: PointCloud, voxel_m: float) -> PointCloud:
    """One point per occupied voxel of size ``voxel_m`` [m]: the mean position and mean colour."""
    if len(cloud) == 0 or voxel_m <= 0:
        return cloud
    cells = np.floor(cloud.points / voxel_m).astype(np.int64)
    cells -= cells.min(axis=0)
    span = cells.max(axis=0) + 1
    keys = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    m = counts.shape[0]
    # per-voxel sums by bincount (the points' order, as a sequential sum), one column at a time
    pts: np.ndarray = np.stack([np.bincount(inverse, cloud.points[:, j], m) for j in range(3)], axis=1)
    cols: np.ndarray = np.stack([np.bincount(inverse, cloud.colors[:, j], m) for j in range(3)], axis=1)
    pts = pts / counts[:, None]
    cols = cols / counts[:, None]
    return PointCloud(pts.astype(np.float32), np.round(cols).astype(np.uint8))


def estimate_position(points: npt.ArrayLike, *, table_z: float, method: str = "extent") -> np.ndarray:
    """Position (3,) [m, world] of an object from its segmented points (N, 3); see the module doc.

    ``method``: ``"extent"`` (centre of the visible extent; z half-way between the table surface
    ``table_z`` and the object's top) or ``"mean"`` (the study's average of the points).
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] == 0:
        raise InvalidInputError(f"points: expected a non-empty (*, 3) array, got {p.shape}")
    if check_choice(method, POSITION_METHODS, "position method", plural="methods") == "mean":
        return p.mean(axis=0)
    lo = np.percentile(p[:, :2], 2.0, axis=0)  # extent
    hi = np.percentile(p[:, :2], 98.0, axis=0)
    top = float(np.percentile(p[:, 2], 98.0))
    return np.array([(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (table_z + top) / 2.0])


@dataclass(frozen=True)
class Detection:
    """An object found (or not) in a cloud.

    Attributes:
        found: enough points passed the colour and outlier filters.
        position: estimated position (3,) [m, world]; NaN when not found.
        n_points: points left after filtering.
        points: the object's filtered cloud.
    """

    found: bool
    position: np.ndarray
    n_points: int
    points: PointCloud


@dataclass
class VisionSystem:
    """The four-camera vision of the push cell. Build once per cell; :meth:`capture` then :meth:`locate`.

    Attributes:
        cell: the cell to render.
        cameras: depth camera names.
        table_lower, table_upper: the pass-through box (3,) each [m, world]; the default z range is
            the table surface -1 cm .. +10 cm.
        width, height: render size [px].
        depth_noise_m: Gaussian depth noise std [m] (seeded by the rng given to :meth:`capture`).
        cam2world: believed extrinsics per camera (defaults to the true poses); see :meth:`drift`.
        method: position estimate, ``"extent"`` or ``"mean"``.
        min_points: fewer object points than this means "not found".
    """

    cell: Cell
    cameras: tuple[str, ...]
    table_lower: np.ndarray
    table_upper: np.ndarray
    table_z: float
    width: int = 320
    height: int = 240
    depth_noise_m: float = 0.0
    method: str = "extent"
    min_points: int = 15
    outlier_k: int = 8
    outlier_std: float = 2.0
    cam2world: dict[str, np.ndarray] = field(default_factory=dict)
    fast: bool = True

    def __post_init__(self) -> None:
        self._renderer = FastRenderer(self.cell, self.width, self.height) if self.fast else None
        for cam in self.cameras:
            self.cell.camera_id(cam)
        check_choice(self.method, POSITION_METHODS, "position method", plural="methods")
        self.table_lower = check_array(self.table_lower, "table_lower", (3,))
        self.table_upper = check_array(self.table_upper, "table_upper", (3,))

    @classmethod
    def for_table(cls, cell: Cell, cameras: Sequence[str], *, table_z: float, half_x: float, half_y: float,
                  center_xy: tuple[float, float] = (0.0, 0.0), height_m: float = 0.10,
                  **kwargs: object) -> VisionSystem:
        """A vision system whose pass-through box is the table (centre, half sizes [m]) up to
        ``height_m`` above its surface at ``table_z`` [m]."""
        lo = np.array([center_xy[0] - half_x, center_xy[1] - half_y, table_z - 0.01])
        hi = np.array([center_xy[0] + half_x, center_xy[1] + half_y, table_z + height_m])
        return cls(cell, tuple(cameras), lo, hi, float(table_z), **kwargs)  # type: ignore[arg-type]

    def drift(self, rng: np.random.Generator, *, translation_m: float, rotation_deg: float) -> None:
        """Perturb every camera's believed extrinsics (the study's drifting Kinects)."""
        self.cell.forward()
        for cam in self.cameras:
            self.cam2world[cam] = perturb_extrinsics(self.cell.camera_pose(cam), rng,
                                                     translation_m=translation_m, rotation_deg=rotation_deg)

    def capture(self, rng: np.random.Generator | None = None) -> PointCloud:
        """Render all cameras, merge, and keep the pass-through box: the filtered scene cloud."""
        box = (self.table_lower, self.table_upper)
        return merge_clouds([render_cloud(self.cell, cam, self.width, self.height, cam2world=self.cam2world.get(cam),
                                          depth_noise_m=self.depth_noise_m, rng=rng, renderer=self._renderer,
                                          box=box) for cam in self.cameras])

    def draw_noise(self, rng: np.random.Generator | None) -> list[np.ndarray] | None:
        """The depth noise (H, W) [m] of one frame of every camera, drawn from ``rng`` exactly as
        :meth:`locate_now` would draw it (None without noise): a frame can then be rendered later
        (``locate_now(..., noise=..., data=...)``) while ``rng`` moves on as if it had been now."""
        if self.depth_noise_m <= 0:
            return None
        if rng is None:
            raise InvalidInputError("depth_noise_m > 0 needs a seeded rng")
        return [rng.normal(0.0, self.depth_noise_m, size=(self.height, self.width)) for _ in self.cameras]

    def locate_now(self, threshold: RGBThreshold, rng: np.random.Generator | None = None, *,
                   noise: list[np.ndarray] | None = None, data: mujoco.MjData | None = None) -> Detection:
        """Render and locate one object, back-projecting only the pixels that pass its colour filter.

        Same result as ``locate(capture(rng), threshold)`` (every filter is per point) at a fraction of
        the cost; used to track the object at 5+ Hz during a push. ``noise`` (from :meth:`draw_noise`)
        and ``data`` (a copy of an earlier state): render that frame later, with the noise drawn then.
        """
        def mask(rgb: np.ndarray) -> np.ndarray:
            return threshold.mask(rgb.reshape(-1, 3)).reshape(rgb.shape[:2])

        box = (self.table_lower, self.table_upper)
        clouds = [render_cloud(self.cell, cam, self.width, self.height, cam2world=self.cam2world.get(cam),
                               depth_noise_m=self.depth_noise_m, rng=rng, renderer=self._renderer,
                               pixel_mask=mask, box=box, noise=None if noise is None else noise[i], data=data)
                  for i, cam in enumerate(self.cameras)]
        return self.locate(merge_clouds(clouds), threshold)

    def locate(self, cloud: PointCloud, threshold: RGBThreshold) -> Detection:
        """Colour filter + outlier removal + position estimate for one object in a filtered cloud."""
        obj = cloud.select(threshold.mask(cloud.colors))
        obj = remove_statistical_outliers(obj, self.outlier_k, self.outlier_std)
        if len(obj) < self.min_points:
            return Detection(False, np.full(3, np.nan), len(obj), obj)
        pos = estimate_position(obj.points, table_z=self.table_z, method=self.method)
        return Detection(True, pos, len(obj), obj)

    def close(self) -> None:
        """Free the renderer."""
        if self._renderer is not None:
            self._renderer.close()


__all__ = [
    "POSITION_METHODS",
    "Detection",
    "FastRenderer",
    "PointCloud",
    "VisionSystem",
    "estimate_position",
    "in_box",
    "merge_clouds",
    "passthrough",
    "perturb_extrinsics",
    "remove_statistical_outliers",
    "render_cloud",
    "voxel_downsample",
    "world_rays",
]
