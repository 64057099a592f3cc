"""The UR-10 push cell: the simulated cell with one object on one surface, the arm, its IK, the four
depth cameras (full-resolution vision and a low-resolution tracker), the image renderer.

:class:`PushCellConfig` says which object, surface and camera settings; :class:`PushCell` loads them
once per process. The collection (:mod:`lfd.tasks.ur10.collection`), ``push-to``
(:mod:`lfd.tasks.ur10.push_to`), the reachability maps and the Gymnasium environment all push in it.
Decisions use its sensing (``vision``, ``tracker``, ``arm``); the truth is read only through
:meth:`PushCell.true_body` / :meth:`PushCell.true_centre`, inside ``cell.scoring()``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from lfd.sim.ur10_scene import OBJECTS
from lfd.validation import check_choice, check_number

if TYPE_CHECKING:
    from lfd.perception.pointcloud import FastRenderer

OBJECT_NAMES = tuple(OBJECTS)  # the study's three and the two new ones (lfd.sim.ur10_scene.OBJECTS)
SURFACE_NAMES = ("wood", "rubber")
DEPTH_CAMERAS = ("depth_cam_1", "depth_cam_2", "depth_cam_3", "depth_cam_4")
IMAGE_CAMERAS = ("ur10_wrist", "side")
CONTROL_DT = 0.01
#: the push IK seeds' wrist changes from the arm's seed pose: (wrist 1 offset, wrist 3 angle) [rad]
PUSH_SEED_WRISTS = ((0.0, 0.0), (0.0, np.pi / 2), (0.8, 0.0), (0.0, -np.pi / 2))


@dataclass(frozen=True)
class PushCellConfig:
    """What the push cell holds and how its cameras see. Image sizes [px], noise [m], drift [mm], [deg].

    Attributes:
        object, surface: the object on the table (:data:`OBJECT_NAMES`) and the table's surface
            (:data:`SURFACE_NAMES`); the other objects are parked.
        seed: seeds the cameras' calibration drift (only used with a drift).
        depth_width, depth_height: the full-resolution depth images (locating, start/end clouds).
        track_width, track_height: the tracker's depth images (tracking during a push).
        depth_noise_m: depth noise std of every depth image.
        drift_mm, drift_deg: the believed camera poses are off the true ones by up to this much.
        image_width, image_height: the colour images recorded from :data:`IMAGE_CAMERAS`.
        obstacles: fixed boxes on the table (:class:`lfd.sim.obstacles.ObstacleBox`; none: the study's scene).
    """

    object: str
    surface: str
    seed: int = 0
    depth_width: int = 320
    depth_height: int = 240
    track_width: int = 160
    track_height: int = 120
    depth_noise_m: float = 0.002
    drift_mm: float = 0.0
    drift_deg: float = 0.0
    image_width: int = 160
    image_height: int = 120
    obstacles: tuple[Any, ...] = ()

    def validate(self) -> PushCellConfig:
        check_choice(self.object, OBJECT_NAMES, "object")
        check_choice(self.surface, SURFACE_NAMES, "surface")
        for name, unit in (("depth_noise_m", "m"), ("drift_mm", "mm"), ("drift_deg", "deg")):
            check_number(getattr(self, name), name, minimum=0, unit=unit)
        for name in ("depth_width", "depth_height", "track_width", "track_height", "image_width", "image_height"):
            check_number(getattr(self, name), name, minimum=16, integer=True, unit="px")
        return self


class PushCell:
    """The loaded UR-10 push cell of one process (build once, run many pushes): the simulated
    ``cell``, the ``arm`` and its ``ik``, the ``home`` joints (6,) [rad], the full-resolution
    ``vision`` and its low-resolution ``tracker`` over :data:`DEPTH_CAMERAS`, the ``images``
    renderer, the object's colour ``threshold`` and ``catalogue`` entry."""

    def __init__(self, config: PushCellConfig) -> None:
        from lfd.perception.color_filter import threshold_for
        from lfd.perception.pointcloud import VisionSystem
        from lfd.robots.arm import Arm
        from lfd.robots.ik import IKSolver
        from lfd.robots.ur10 import UR10
        from lfd.sim import ur10_scene

        self.config = config
        self.scene = ur10_scene
        self.cell = ur10_scene.load_push_cell(config.object, config.obstacles)
        ur10_scene.set_table_surface(self.cell, config.surface)
        ur10_scene.park_objects(self.cell, keep=config.object)
        self._parked = {o: (self.cell.body_pose(o).position.copy(), self.cell.body_pose(o).quat.copy())
                        for o in ur10_scene.OBJECTS if o != config.object and o in self.cell.object_names}
        self.catalogue = ur10_scene.get_object(config.object)
        self.arm = Arm(self.cell, UR10)
        # 0.5 mm / 0.2 deg: waypoint tolerances of the push lines (the default 0.1 mm refused lines
        # whose last waypoint converged to 0.11 mm)
        self.ik = IKSolver(self.cell, UR10, position_tol=5e-4, orientation_tol=np.deg2rad(0.2))
        self.home = self.arm.q  # the keyframe's joints
        self.threshold = threshold_for(config.object)
        self.vision = VisionSystem.for_table(self.cell, DEPTH_CAMERAS, table_z=0.0, half_x=0.98, half_y=0.98,
                                             height_m=self.catalogue.vision_top,
                                             width=config.depth_width, height=config.depth_height,
                                             depth_noise_m=config.depth_noise_m)
        if config.drift_mm > 0 or config.drift_deg > 0:
            self.vision.drift(np.random.default_rng(np.random.SeedSequence(config.seed, spawn_key=(2**31,))),
                              translation_m=config.drift_mm / 1000.0, rotation_deg=config.drift_deg)
        # a lower-resolution copy of the same cameras for tracking at vision_hz during the push
        self.tracker = VisionSystem(self.cell, DEPTH_CAMERAS, self.vision.table_lower, self.vision.table_upper,
                                    0.0, width=config.track_width, height=config.track_height,
                                    depth_noise_m=config.depth_noise_m, cam2world=self.vision.cam2world)
        self._images: FastRenderer | None = None  # made on first use (a trial that records no images has none)
        self.body = self.cell.body_id(config.object)
        self.centre_local = _local_centre(self.cell, self.body)
        # pan angle of the IK seed pose about the arm's vertical axis, for direction-aware seeds
        p0, _ = self.ik.fk(np.asarray(UR10.ik_seed))
        axis = ur10_scene.ARM_AXIS_XY
        self._seed_azimuth = float(np.arctan2(p0[1] - axis[1], p0[0] - axis[0]))

    @property
    def images(self) -> FastRenderer:
        """The colour renderer of :data:`IMAGE_CAMERAS` (a :class:`~lfd.perception.pointcloud.FastRenderer` of
        the configured image size), made on first use."""
        if self._images is None:
            from lfd.perception.pointcloud import FastRenderer

            self._images = FastRenderer(self.cell, self.config.image_width, self.config.image_height)
        return self._images

    # ---------------------------------------------------------------- state helpers
    def true_body(self) -> tuple[np.ndarray, np.ndarray]:
        """Ground-truth body pose of the object: position (3,) [m, world], quaternion (4,). The one
        place the collection and the push loop read the truth: always inside ``cell.scoring()``, for
        scoring and recording only (never for a decision)."""
        with self.cell.scoring():
            pose = self.cell.body_pose(self.config.object)
        return pose.position.copy(), pose.quat.copy()

    def true_centre(self) -> tuple[np.ndarray, np.ndarray]:
        """Ground-truth object centre (3,) [m, world] and quaternion (4,) (see :meth:`true_body`)."""
        from lfd.sim.transforms import quat_to_matrix

        pos, quat = self.true_body()
        return pos + quat_to_matrix(quat) @ self.centre_local, quat

    def place(self, pos: np.ndarray, quat: np.ndarray) -> None:
        """Full reset: arm at home at rest, other objects parked, the object at (pos, quat) at rest."""
        self.cell.reset()
        self.arm.teleport(self.home)
        for o, (p, q) in self._parked.items():
            self.cell.set_object_pose(o, p, quat=q)
        self.cell.set_object_pose(self.config.object, pos, quat=quat)

    def settle(self, seconds: float) -> None:
        n = int(round(seconds / CONTROL_DT))
        sub = max(1, int(round(CONTROL_DT / self.cell.timestep)))
        for _ in range(n):
            self.cell.step(sub)

    def push_seeds(self, target: np.ndarray) -> list[np.ndarray]:
        """IK seeds for a UR-10 push at ``target``: the seed pose turned about the pan joint to face it."""
        return list(self.push_seeds_batch(np.asarray(target, dtype=float)[None])[0])

    def push_seeds_batch(self, targets: np.ndarray) -> np.ndarray:
        """:meth:`push_seeds` of many targets (N, 3) [m, world]: (N, 4, 6) [rad]."""
        t = np.atleast_2d(np.asarray(targets, dtype=float))
        axis = self.scene.ARM_AXIS_XY
        phi = np.arctan2(t[:, 1] - axis[1], t[:, 0] - axis[0])
        pan = (self._seed_azimuth - phi + np.pi) % (2 * np.pi) - np.pi
        seeds = np.tile(np.asarray(self.arm.spec.ik_seed, dtype=float), (len(t), len(PUSH_SEED_WRISTS), 1))
        seeds[:, :, 0] = pan[:, None]
        for j, (dw1, w3) in enumerate(PUSH_SEED_WRISTS):
            seeds[:, j, 3] += dw1
            seeds[:, j, 5] = w3
        return seeds

    def camera_info(self) -> dict[str, dict[str, Any]]:
        """Per depth camera: the believed and the true ``cam2world`` (4, 4) and the intrinsics of the
        start/end clouds (the study recorded the Kinect transforms with every trial)."""
        out = {}
        for cam in DEPTH_CAMERAS:
            true = self.cell.camera_pose(cam)
            k = self.cell.camera_intrinsics(cam, self.config.depth_width, self.config.depth_height)
            out[cam] = {"cam2world_believed": self.vision.cam2world.get(cam, true).tolist(),
                        "cam2world_true": true.tolist(),
                        "intrinsics": [k.width, k.height, k.fx, k.fy, k.cx, k.cy]}
        return out

    def close(self) -> None:
        self.vision.close()
        self.tracker.close()
        if self._images is not None:
            self._images.close()
        self.cell.close()


def _local_centre(cell: Any, body: int) -> np.ndarray:
    """Centre (3,) of the body's geoms' bounding box in the body frame [m] (the 'true' object centre)."""
    from lfd.sim.transforms import quat_to_matrix

    m = cell.model
    corners = []
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    for g in range(m.ngeom):
        if m.geom_bodyid[g] != body:
            continue
        c, h = m.geom_aabb[g][:3], m.geom_aabb[g][3:]
        rot = quat_to_matrix(m.geom_quat[g])
        corners.append((c + signs * h) @ rot.T + m.geom_pos[g])
    pts = np.concatenate(corners)
    return (pts.min(axis=0) + pts.max(axis=0)) / 2.0


__all__ = [
    "CONTROL_DT",
    "DEPTH_CAMERAS",
    "IMAGE_CAMERAS",
    "OBJECT_NAMES",
    "PUSH_SEED_WRISTS",
    "SURFACE_NAMES",
    "PushCell",
    "PushCellConfig",
]
