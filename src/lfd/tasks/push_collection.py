"""Autonomous random-push data collection in the UR-10 cell (study section 3.5 + the 5.1.3 improvement).

One trial: the arm starts at home; the vision system finds the object (resetting it automatically
when it is off the table, tipped over or outside the pushable region); a direction is drawn
(uniform, the study's 32 discrete ones, or ``keep_reachable``: only directions whose expected end
point stays inside the region); the push is planned (unplannable directions are redrawn, each
counted by its skip reason); the push runs as one :mod:`lfd.tasks.push_cycle` (shared with
``push-to``): tracked by vision (and ground truth, for scoring) at ``vision_hz``, joints at every
10 ms control step, wrist and side images at ``image_hz``; after the retreat the cameras watch the
object until it is still. Every decision (pushable, tipped over, still, the outcome labels) comes
from vision under the cell's ground-truth fence; an approach that collided and knocked the object
is recorded as what happened (the next trial starts there), not undone.

Determinism and resuming: trial ``i`` draws everything from ``SeedSequence(seed, spawn_key=(i,))``.
Trials come in *episodes* of ``episode_len`` consecutive trials; within an episode each trial
starts where the previous one left the object (its final true pose is stored in the file), and
every episode starts from a fresh random placement. A resumed or parallel run therefore produces
exactly the trials an uninterrupted single-process run would, and ``--workers`` can run episodes in
parallel (``--backend local``: spawned processes; ``ray``: Ray actors, see :mod:`lfd.parallel`; one
cell per worker, kept between episodes) while the parent writes the one file.
"""

from __future__ import annotations

import json
import time
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from lfd.errors import DataFileError, InvalidInputError
from lfd.io.push_dataset import PushDataset, TrialRecord
from lfd.learn.push_effect import MIN_PUSH_DISTANCE
from lfd.parallel import BackendOptions, WorkerPool, WorkerSpec

OBJECT_NAMES = ("ball", "duck", "brick")
SURFACE_NAMES = ("wood", "rubber")
DIRECTION_MODES = ("uniform", "32")
DEPTH_CAMERAS = ("depth_cam_1", "depth_cam_2", "depth_cam_3", "depth_cam_4")
IMAGE_CAMERAS = ("ur10_wrist", "side")
CONTROL_DT = 0.01
#: Longest push length accepted [m] (the tool must stay on the table and in the arm's reach).
MAX_PUSH_DISTANCE = 0.20
#: the push IK seeds' wrist changes from the arm's seed pose: (wrist 1 offset, wrist 3 angle) [rad]
PUSH_SEED_WRISTS = ((0.0, 0.0), (0.0, np.pi / 2), (0.8, 0.0), (0.0, -np.pi / 2))


@dataclass(frozen=True)
class CollectionConfig:
    """Options of one collection (one dataset file). Lengths [m], angles [deg], rates [Hz]."""

    object: str
    surface: str
    n: int
    out: str
    seed: int = 0
    directions: str = "uniform"
    keep_reachable: bool = False
    workers: int = 1
    episode_len: int = 10
    push_distance: float = 0.10
    distance_range: tuple[float, float] | None = None
    push_speed: float = 0.25
    vision_hz: float = 5.0
    image_hz: float = 2.0
    image_width: int = 160
    image_height: int = 120
    depth_width: int = 320
    depth_height: int = 240
    track_width: int = 160
    track_height: int = 120
    depth_noise_m: float = 0.002
    drift_mm: float = 0.0
    drift_deg: float = 0.0
    cloud_voxel_m: float = 0.02
    max_attempts: int = 8
    settle_max_s: float = 4.0

    def validate(self) -> CollectionConfig:
        if self.object not in OBJECT_NAMES:
            raise InvalidInputError(f"unknown object '{self.object}'. Available objects: {list(OBJECT_NAMES)}")
        if self.surface not in SURFACE_NAMES:
            raise InvalidInputError(f"unknown surface '{self.surface}'. Available surfaces: {list(SURFACE_NAMES)}")
        if self.directions not in DIRECTION_MODES:
            raise InvalidInputError(f"unknown direction mode '{self.directions}'. "
                                    f"Available modes: {list(DIRECTION_MODES)}")
        if self.n < 1 or self.workers < 1 or self.episode_len < 1:
            raise InvalidInputError("n, workers and episode_len must be >= 1")
        if self.vision_hz <= 0 or self.image_hz < 0:
            raise InvalidInputError("vision_hz must be > 0 and image_hz >= 0")
        if self.distance_range is not None:
            lo, hi = (float(v) for v in self.distance_range)
            if not MIN_PUSH_DISTANCE <= lo <= hi <= MAX_PUSH_DISTANCE:
                raise InvalidInputError(f"distance range {lo} .. {hi} m: expected {MIN_PUSH_DISTANCE} <= min <= "
                                        f"max <= {MAX_PUSH_DISTANCE} m (negative: the tool stops before the "
                                        "object's centre)")
        return self

    def trial_distance(self, index: int) -> float:
        """Push length [m] of trial ``index``: ``push_distance``, or uniform over ``distance_range``
        from a generator of its own (the trial's other draws stay as without a range)."""
        if self.distance_range is None:
            return float(self.push_distance)
        lo, hi = (float(v) for v in self.distance_range)
        rng = np.random.default_rng(np.random.SeedSequence(int(self.seed), spawn_key=(int(index), 1)))
        return float(rng.uniform(lo, hi))

    def file_attrs(self) -> dict[str, Any]:
        a = asdict(self)
        for k in ("n", "out", "workers"):
            a.pop(k)
        return a


def trial_rng(seed: int, index: int) -> np.random.Generator:
    """The generator of trial ``index``: independent of every other trial and of the worker count."""
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(index),)))


# ---------------------------------------------------------------------------------------------- context
class TrialContext:
    """A loaded cell, arm, IK and vision for one process (build once, run many trials)."""

    def __init__(self, config: CollectionConfig) -> None:
        from lfd.perception.color_filter import threshold_for
        from lfd.perception.pointcloud import FastRenderer, VisionSystem
        from lfd.robots.arm import Arm
        from lfd.robots.ik import IKSolver
        from lfd.robots.ur10 import UR10
        from lfd.sim import ur10_scene
        from lfd.sim.cell import Cell

        self.config = config
        self.scene = ur10_scene
        self.cell = Cell.load("ur10")
        ur10_scene.set_table_surface(self.cell, config.surface)
        ur10_scene.park_objects(self.cell, keep=config.object)
        self._parked = {o: (self.cell.body_pose(o).position.copy(), self.cell.body_pose(o).quat.copy())
                        for o in ur10_scene.OBJECTS if o != config.object}
        self.catalogue = ur10_scene.get_object(config.object)
        self.arm = Arm(self.cell, UR10)
        # 0.5 mm / 0.2 deg: waypoint tolerances of the push lines (the default 0.1 mm refused lines
        # whose last waypoint converged to 0.11 mm)
        self.ik = IKSolver(self.cell, UR10, position_tol=5e-4, orientation_tol=np.deg2rad(0.2))
        self.home = self.cell.data.qpos[self.arm.qpos_idx].copy()
        self.threshold = threshold_for(config.object)
        self.vision = VisionSystem.for_table(self.cell, DEPTH_CAMERAS, table_z=0.0, half_x=0.98, half_y=0.98,
                                             width=config.depth_width, height=config.depth_height,
                                             depth_noise_m=config.depth_noise_m)
        if config.drift_mm > 0 or config.drift_deg > 0:
            self.vision.drift(np.random.default_rng(np.random.SeedSequence(config.seed, spawn_key=(2**31,))),
                              translation_m=config.drift_mm / 1000.0, rotation_deg=config.drift_deg)
        # a lower-resolution copy of the same cameras for tracking at vision_hz during the push
        self.tracker = VisionSystem(self.cell, DEPTH_CAMERAS, self.vision.table_lower, self.vision.table_upper,
                                    0.0, width=config.track_width, height=config.track_height,
                                    depth_noise_m=config.depth_noise_m, cam2world=self.vision.cam2world)
        self.images = FastRenderer(self.cell, config.image_width, config.image_height)
        self.body = self.cell.body_id(config.object)
        self.centre_local = _local_centre(self.cell, self.body)
        # pan angle of the IK seed pose about the arm's vertical axis, for direction-aware seeds
        p0, _ = self.ik.fk(np.asarray(UR10.ik_seed))
        axis = ur10_scene.ARM_AXIS_XY
        self._seed_azimuth = float(np.arctan2(p0[1] - axis[1], p0[0] - axis[0]))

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
        self.images.close()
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


# ---------------------------------------------------------------------------------------------- recording
class _Recorder:
    """Motion observer: joints every control step; images from the push on; at each vision tracking
    sample of the push cycle (:meth:`on_track`) the vision position and, for scoring, the true pose."""

    def __init__(self, ctx: TrialContext, rng: np.random.Generator) -> None:
        self.ctx, self.rng = ctx, rng
        c = ctx.config
        self.image_every = max(1, int(round(1.0 / (c.image_hz * CONTROL_DT)))) if c.image_hz > 0 else 0
        self.t0 = ctx.cell.time
        self.active = False
        self.count = 0
        self.joints: dict[str, list] = {"time": [], "q": [], "dq": [], "tcp": []}
        self.samples: dict[str, list] = {"time": [], "vision_pos": [], "true_pos": [], "true_quat": []}
        self.frames: dict[str, tuple[list[float], list[bytes]]] = {cam: ([], []) for cam in IMAGE_CAMERAS}
        self.push_t0 = float("nan")

    def on_track(self, t: float, det: Any) -> None:
        """A tracking sample ``t`` [s since the push started]: store vision, and truth for scoring."""
        if not self.active:  # the first sample is at the start of the push
            self.active = True
            self.count = 0
            self.push_t0 = self.ctx.cell.time - t
        pos, quat = self.ctx.true_centre()
        self.samples["time"].append(t)
        self.samples["vision_pos"].append(det.position)
        self.samples["true_pos"].append(pos)
        self.samples["true_quat"].append(quat)

    def images(self) -> None:
        t = self.ctx.cell.time - self.push_t0
        for cam in IMAGE_CAMERAS:
            rgb = self.ctx.images.rgb(cam)
            ok, buf = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 85])
            if ok:
                self.frames[cam][0].append(t)
                self.frames[cam][1].append(buf.tobytes())

    def __call__(self, cell: Any) -> None:
        arm = self.ctx.arm
        self.joints["time"].append(cell.time - self.t0)
        self.joints["q"].append(arm.q)
        self.joints["dq"].append(arm.dq)
        self.joints["tcp"].append(arm.tool_pose()[0])
        if not self.active:
            return
        if self.image_every and self.count % self.image_every == 0:
            self.images()
        self.count += 1


# ---------------------------------------------------------------------------------------------- one trial
def choose_direction(rng: np.random.Generator, mode: str, position: np.ndarray, keep_reachable: bool,
                     in_region: Callable[[np.ndarray], bool], travel: float = 0.15) -> float:
    """A push direction [rad]: uniform or one of 32; with ``keep_reachable`` redrawn (up to 64 times)
    until ``position + travel * direction`` stays inside the region, else pointed at the table centre."""
    def draw() -> float:
        if mode == "32":
            return float(rng.integers(32) * 2 * np.pi / 32 - np.pi)
        return float(rng.uniform(-np.pi, np.pi))

    if not keep_reachable:
        return draw()
    for _ in range(64):
        th = draw()
        if in_region(position[:2] + travel * np.array([np.cos(th), np.sin(th)])):
            return th
    return float(np.arctan2(-position[1], -position[0]))


def _pose_json(pos: np.ndarray, quat: np.ndarray) -> list[float]:
    return [float(v) for v in np.concatenate([pos, quat])]


def _cloud_arrays(prefix: str, cloud: Any) -> dict[str, np.ndarray]:
    return {f"{prefix}/points": cloud.points.astype(np.float32), f"{prefix}/colors": cloud.colors.astype(np.uint8)}


def _true_labels(true0: np.ndarray, quat0: np.ndarray, true1: np.ndarray, quat1: np.ndarray, theta: float,
                 executed: bool, collided: bool, rolls: bool) -> dict[str, Any]:
    """The outcome measured on ground truth (for scoring the vision labels; never for a decision)."""
    from lfd.sim.transforms import quat_to_matrix

    d = (true1 - true0)[:2]
    u = np.array([np.cos(theta), np.sin(theta)]) if np.isfinite(theta) else np.zeros(2)
    along = float(d @ u)
    lateral = float(abs(d[0] * u[1] - d[1] * u[0]))
    travelled = float(np.linalg.norm(d))
    r0, r1 = quat_to_matrix(quat0), quat_to_matrix(quat1)
    tilt = float(np.degrees(np.arccos(np.clip(r0[:, 2] @ r1[:, 2], -1, 1))))
    yaw = float(np.degrees(np.arctan2(r1[1, 0], r1[0, 0]) - np.arctan2(r0[1, 0], r0[0, 0])))
    yaw = (yaw + 180.0) % 360.0 - 180.0
    toppled = executed and not rolls and tilt > 45.0
    stuck = executed and (collided or travelled < 0.01)
    slipped = executed and not toppled and not stuck and lateral > 0.02 and \
        np.degrees(np.arctan2(lateral, along)) > 15.0
    success = executed and not (toppled or stuck or slipped) and along > 0.03
    return {"success_true": bool(success), "slipped_true": bool(slipped), "toppled_true": bool(toppled),
            "stuck_true": bool(stuck), "travelled_m": travelled, "along_m": along, "lateral_m": lateral,
            "yaw_change_deg": yaw, "tilt_change_deg": tilt}


def run_trial(ctx: TrialContext, index: int, start: list[float] | None) -> TrialRecord:
    """Run trial ``index`` starting from the object pose ``start`` (7,: body pos + quat, or None
    for a fresh random placement). Returns the complete record; its ``next_pose`` attribute is the
    next trial's start (``end_pose``, or a fresh placement when no push could be planned here).

    Every decision (is the object pushable, which push, when it is still, what happened) is taken
    from vision under the cell's ground-truth fence (:mod:`lfd.tasks.push_cycle`); the true pose is
    read only through :meth:`TrialContext.true_body`, for the record and the ``*_true`` labels.
    """
    from lfd.perception.pointcloud import voxel_downsample
    from lfd.tasks.push_cycle import CycleSettings, plan_cycle_push, run_cycle, toppled_by_vision
    from lfd.tasks.push_primitive import SKIP_NOT_FOUND

    c = ctx.config
    scene = ctx.scene
    obj = ctx.catalogue
    rolls = c.object == "ball"
    rng = trial_rng(c.seed, index)
    wall0 = time.perf_counter()
    resets = 0
    if start is None:
        pos = scene.random_object_position(rng, c.object)
        quat = np.array([np.cos(a := rng.uniform(-np.pi, np.pi) / 2), 0.0, 0.0, np.sin(a)])
        resets += 1
    else:
        pos, quat = np.asarray(start[:3]), np.asarray(start[3:7])
    ctx.place(pos, quat)
    ctx.settle(0.3)
    settings = CycleSettings(push_speed=c.push_speed, vision_hz=c.vision_hz, settle_max_s=c.settle_max_s)

    def in_region(xy: np.ndarray) -> bool:
        return scene.in_pushable_region(xy, margin=0.0)

    def reset() -> None:
        """The study's human intervention, done automatically: the object to a random pushable place."""
        with ctx.cell.scoring():  # the reset itself avoids the parked objects' true positions
            scene.reset_object(ctx.cell, c.object, rng)
        ctx.settle(0.3)

    with ctx.cell.ground_truth_fence():
        # find the object; reset it automatically while vision says it is not pushable
        det = ctx.vision.locate_now(ctx.threshold, rng)
        for _ in range(5):
            upright = not toppled_by_vision(det, obj.height, rolls=rolls)
            if det.found and in_region(det.position) and upright:
                break
            reset()
            resets += 1
            det = ctx.vision.locate_now(ctx.threshold, rng)
        start_body = ctx.true_body()
        true0, quat0 = ctx.true_centre()
        cloud0 = ctx.vision.capture(rng)
        obj0 = ctx.vision.locate(cloud0, ctx.threshold)

        attempts: list[str] = []
        plan = None
        theta = float("nan")
        distance = c.trial_distance(index)
        if det.found:
            for _ in range(c.max_attempts):
                theta = choose_direction(rng, c.directions, det.position, c.keep_reachable, in_region,
                                         travel=distance + 0.05)
                plan = plan_cycle_push(ctx, det.position[:2], theta, distance, settings)
                if plan.success:
                    break
                attempts.append(plan.reason)
        else:
            attempts.append(SKIP_NOT_FOUND)

        rec = _Recorder(ctx, rng)
        cycle = None
        if plan is not None and plan.success:
            cycle = run_cycle(ctx, det, theta, distance, rng, settings=settings, plan=plan, observer=rec,
                              on_track=rec.on_track)
            if cycle.skipped:
                attempts.append(cycle.reason)  # a collided approach: whatever it knocked is recorded as is
        executed = bool(cycle is not None and cycle.executed)
        true1, quat1 = ctx.true_centre()
        end_body = ctx.true_body()
        next_body = end_body
        if cycle is None:
            # no push could be planned from here: the next trial starts from a fresh placement
            reset()
            next_body = ctx.true_body()
            ctx.place(*end_body)
            resets += 1
        cloud1 = ctx.vision.capture(rng)
        obj1 = ctx.vision.locate(cloud1, ctx.threshold)

    # labels from vision (the cycle's), and the same measured on ground truth for scoring
    oc = cycle.outcome if cycle is not None else None
    collided = bool(cycle is not None and cycle.reason == "push_collision")
    truth = _true_labels(true0, quat0, true1, quat1, theta, executed, collided, rolls)
    success = bool(executed and oc is not None and oc.success)
    slipped = bool(executed and oc is not None and oc.slipped)
    toppled = bool(executed and oc is not None and oc.toppled)
    stuck = bool(executed and (oc is None or oc.stuck))
    skipped = not executed
    vis = np.asarray(rec.samples["vision_pos"], dtype=float).reshape(-1, 3)
    tru = np.asarray(rec.samples["true_pos"], dtype=float).reshape(-1, 3)
    errs = np.linalg.norm(vis - tru, axis=1) if len(vis) else np.zeros(0)
    errs = errs[np.isfinite(errs)]
    err_start = float(np.linalg.norm(obj0.position - true0)) if obj0.found else float("nan")
    err_end = float(np.linalg.norm(obj1.position - true1)) if obj1.found else float("nan")

    attrs: dict[str, Any] = {
        "seed_entropy": int(c.seed), "object": c.object, "surface": c.surface,
        "theta": theta, "distance": distance, "push_speed": c.push_speed,
        "push_x": float(det.position[0]) if det.found else float("nan"),
        "push_y": float(det.position[1]) if det.found else float("nan"),
        "push_z": float(obj.push_z),
        "executed": executed, "success": success, "slipped": slipped, "toppled": toppled, "stuck": stuck,
        "labels_from": "vision",
        "knocked": bool(cycle is not None and cycle.skipped),
        "still": bool(cycle.still) if cycle is not None else True,
        "settle_s": float(cycle.settle_s) if cycle is not None else 0.0,
        "visible_top_m": float(oc.visible_top_m) if oc is not None else float("nan"),
        "skipped": skipped, "skip_reason": (attempts[-1] if attempts else "") if skipped else "",
        "skipped_attempts": attempts, "push_reason": cycle.reason if cycle is not None else "",
        "resets": resets,
        "start_pos_true": true0.tolist(), "end_pos_true": true1.tolist(),
        "start_pos_vision": obj0.position.tolist(), "end_pos_vision": obj1.position.tolist(),
        **truth,
        "vision_err_start_mm": err_start * 1000, "vision_err_end_mm": err_end * 1000,
        "vision_err_median_mm": float(np.median(errs) * 1000) if errs.size else float("nan"),
        "start_pose": _pose_json(*start_body), "end_pose": _pose_json(*end_body),
        "next_pose": _pose_json(*next_body),
        "wall_s": time.perf_counter() - wall0, "episode": index // c.episode_len,
        "cameras": ctx.camera_info(),
    }
    arrays: dict[str, np.ndarray] = {
        "time": np.asarray(rec.samples["time"], dtype=np.float64),
        "vision_pos": vis, "true_pos": tru,
        "true_quat": np.asarray(rec.samples["true_quat"], dtype=float).reshape(-1, 4),
        "joints/time": np.asarray(rec.joints["time"], dtype=np.float64),
        "joints/q": np.asarray(rec.joints["q"], dtype=float).reshape(-1, 6),
        "joints/dq": np.asarray(rec.joints["dq"], dtype=float).reshape(-1, 6),
        "joints/tcp": np.asarray(rec.joints["tcp"], dtype=float).reshape(-1, 3),
    }
    arrays.update(_cloud_arrays("cloud_start", voxel_downsample(cloud0, c.cloud_voxel_m)))
    arrays.update(_cloud_arrays("cloud_end", voxel_downsample(cloud1, c.cloud_voxel_m)))
    arrays.update(_cloud_arrays("object_start", obj0.points))
    arrays.update(_cloud_arrays("object_end", obj1.points))
    images = {cam: (np.asarray(t), frames) for cam, (t, frames) in rec.frames.items()}
    return TrialRecord(index, attrs, arrays, images)


def _next_start(attrs: dict[str, Any]) -> list[float]:
    """Where the trial after one with ``attrs`` starts (``next_pose``; older files: ``end_pose``)."""
    v = attrs.get("next_pose", attrs["end_pose"])
    return json.loads(v) if isinstance(v, str) else list(v)

# ---------------------------------------------------------------------------------------------- scheduling
@dataclass(frozen=True)
class EpisodeTask:
    """Trials ``indices`` (consecutive, in one episode) to run, the first starting from ``start``."""

    episode: int
    indices: tuple[int, ...]
    start: list[float] | None


def pending_tasks(n: int, episode_len: int, done: dict[int, dict[str, Any]]) -> list[EpisodeTask]:
    """The episodes with missing trials among ``0..n-1``, given the attributes of the done trials."""
    tasks = []
    for e in range((n + episode_len - 1) // episode_len):
        idx = range(e * episode_len, min((e + 1) * episode_len, n))
        missing = [i for i in idx if i not in done]
        if not missing:
            continue
        first = missing[0]
        prev = first - 1
        start = None
        if first > idx[0] and prev in done:
            start = _next_start(done[prev])
        tasks.append(EpisodeTask(e, tuple(missing), start))
    return tasks


def run_episode(ctx: TrialContext, task: EpisodeTask, emit: Callable[[TrialRecord], None]) -> None:
    """Run an episode's missing trials in order, handing each finished record to ``emit``."""
    for rec in episode_records(ctx, task):
        emit(rec)


def episode_records(ctx: TrialContext, task: EpisodeTask) -> Iterator[TrialRecord]:
    """An episode's missing trials run in order, each record yielded as soon as it is finished."""
    start = task.start
    prev = None
    for i in task.indices:
        if prev is not None and i != prev + 1:
            start = None  # a gap (should not happen): start afresh
        rec = run_trial(ctx, i, start)
        yield rec
        start = _next_start(rec.attrs)
        prev = i


# the collection as a lfd.parallel worker: a TrialContext kept alive between episodes
def _worker_setup(config: CollectionConfig) -> TrialContext:
    return TrialContext(config)


def _worker_close(ctx: TrialContext) -> None:
    ctx.close()


def _rest_of_episode(task: EpisodeTask, received: int, last: TrialRecord) -> EpisodeTask | None:
    """What is left of ``task`` after its first ``received`` trials (the last one ``last``) were
    written: the remaining trials, starting where ``last`` left the object (as a resumed run)."""
    rest = task.indices[received:]
    return EpisodeTask(task.episode, rest, _next_start(last.attrs)) if rest else None


def collection_worker(config: CollectionConfig) -> WorkerSpec:
    """The collection's worker for :class:`lfd.parallel.WorkerPool`: one :class:`TrialContext` per
    worker, an :class:`EpisodeTask` per task, a :class:`TrialRecord` per finished trial."""
    return WorkerSpec(setup=_worker_setup, work=episode_records, arg=config, teardown=_worker_close,
                      resume=_rest_of_episode)


@dataclass
class CollectionSummary:
    """What a collection did. ``trials`` counts the whole file; ``new_trials`` this run."""

    path: Path
    trials: int
    new_trials: int
    executed: int
    skipped: dict[str, int]
    resets: int
    wall_s: float
    trials_per_min: float
    vision_median_err_mm: float
    vision_start_median_err_mm: float
    outcomes: dict[str, int] = field(default_factory=dict)

    def metrics(self) -> dict[str, Any]:
        d = asdict(self)
        d["path"] = str(self.path)
        return d


def summarize(dataset: PushDataset, new_trials: int, wall_s: float) -> CollectionSummary:
    """Summary of a dataset file (skips by reason include the redrawn directions)."""
    attrs = dataset.trial_attrs()
    skipped: Counter[str] = Counter()
    outcomes: Counter[str] = Counter()
    errs, errs0 = [], []
    resets = 0
    executed = 0
    for a in attrs.values():
        for r in json.loads(a.get("skipped_attempts", "[]")):
            skipped[r] += 1
        resets += int(a.get("resets", 0))
        executed += bool(a.get("executed"))
        for flag in ("success", "slipped", "toppled", "stuck", "skipped"):
            outcomes[flag] += bool(a.get(flag))
        if np.isfinite(a.get("vision_err_median_mm", np.nan)):
            errs.append(a["vision_err_median_mm"])
        if np.isfinite(a.get("vision_err_start_mm", np.nan)):
            errs0.append(a["vision_err_start_mm"])
    tpm = new_trials / (wall_s / 60.0) if wall_s > 0 and new_trials else 0.0
    return CollectionSummary(dataset.path, len(attrs), new_trials, executed, dict(skipped), resets, wall_s, tpm,
                             float(np.median(errs)) if errs else float("nan"),
                             float(np.median(errs0)) if errs0 else float("nan"), dict(outcomes))


def _comparable(value: Any) -> Any:
    """A recorded option in a form that compares equal across JSON round trips (numbers as float lists)."""
    if value is None or isinstance(value, str | bool):
        return value
    try:
        return np.atleast_1d(np.asarray(value, dtype=float)).tolist()
    except (TypeError, ValueError):
        return value


def check_resume_options(ds: PushDataset, config: CollectionConfig) -> None:
    """Refuse to resume a file collected with other trial settings (push length, directions, speed,
    vision and image rates, noise, drift, episode length, ...): its trials would mix two designs.
    Settings the file does not record (older files) are not compared, except the push length, whose
    old default was 10 cm."""
    raw = ds.attrs.get("collection", "{}")
    try:
        stored = json.loads(raw) if isinstance(raw, str) and raw else {}
    except ValueError:
        raise DataFileError(f"{ds.path}: its 'collection' attribute is not valid JSON") from None
    stored.setdefault("distance_range", None)
    stored.setdefault("push_distance", 0.10)
    for key, new in config.file_attrs().items():
        if key in stored and _comparable(stored[key]) != _comparable(new):
            raise DataFileError(f"{ds.path} was collected with {key}={stored[key]!r}, not {new!r}; "
                                "resume it with the same setting or choose another --out")


def collect_pushes(config: CollectionConfig, *, progress: Callable[[int, int], None] | None = None,
                   backend: str = "local", ray_address: str | None = None) -> CollectionSummary:
    """Collect ``config.n`` trials into ``config.out`` (resuming what is there); see the module doc.

    ``progress(done, total)`` is called after every written trial. ``backend``: ``local`` (processes
    on this machine, ``config.workers`` of them) or ``ray`` (as many Ray actors, on ``ray_address`` /
    ``$RAY_ADDRESS`` or a local Ray); the trials are the same either way, and this process writes them.
    """
    config.validate()
    options = BackendOptions(backend, config.workers, ray_address).validate()
    wall0 = time.perf_counter()
    ds = PushDataset.open(config.out, create={"object": config.object, "surface": config.surface,
                                               "seed": config.seed, "collection": config.file_attrs()})
    check_resume_options(ds, config)
    done = ds.trial_attrs()
    tasks = pending_tasks(config.n, config.episode_len, done)
    total = config.n
    count = len([i for i in done if i < config.n])
    new = 0
    if progress:
        progress(count, total)

    def emit(rec: TrialRecord) -> None:
        nonlocal count, new
        ds.write_trial(rec)
        count += 1
        new += 1
        if progress:
            progress(count, total)

    if tasks:
        _run_parallel(config, tasks, emit, options)
    return summarize(ds, new, time.perf_counter() - wall0)


def _run_parallel(config: CollectionConfig, tasks: list[EpisodeTask], emit: Callable[[TrialRecord], None],
                  options: BackendOptions) -> None:
    """Run ``tasks`` on the chosen backend (local with 1 worker: in this process), handing every trial
    record to ``emit`` in this process as it arrives (a lost worker's episode is rerun from its
    first unwritten trial)."""
    with WorkerPool(collection_worker(config), options) as pool:
        for _, rec in pool.imap(tasks):
            emit(rec)


__all__ = [
    "DEPTH_CAMERAS",
    "DIRECTION_MODES",
    "IMAGE_CAMERAS",
    "OBJECT_NAMES",
    "SURFACE_NAMES",
    "CollectionConfig",
    "CollectionSummary",
    "EpisodeTask",
    "TrialContext",
    "MAX_PUSH_DISTANCE",
    "check_resume_options",
    "choose_direction",
    "collect_pushes",
    "collection_worker",
    "episode_records",
    "pending_tasks",
    "run_episode",
    "run_trial",
    "summarize",
    "trial_rng",
]
