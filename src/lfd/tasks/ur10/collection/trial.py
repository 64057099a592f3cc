"""One trial of the push collection: place or find the object, draw and plan a push, run it, record it.

The steps of :func:`run_trial`, in order (the trial's generator is drawn in this order, always):
:func:`place_object` (a fresh placement, or where the previous trial left the object),
:func:`find_pushable` (vision; the object is reset automatically while it is not pushable),
:func:`choose_push` (directions drawn until one can be planned), the push cycle with a
:class:`_Recorder` watching, :func:`after_push` (a fresh placement when nothing could be pushed,
the end clouds), and :func:`trial_record` (vision labels, ground-truth labels for scoring, arrays).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from lfd.io.push_dataset import TrialRecord
from lfd.tasks.ur10.cell import CONTROL_DT, IMAGE_CAMERAS, PushCell
from lfd.tasks.ur10.collection.config import MAX_PUSH_DISTANCE, CollectionConfig, trial_rng
from lfd.tasks.ur10.collection.obstacles import (
    AIM_MIN_LENGTH,
    AIM_NEAR,
    SKIP_OBSTACLE,
    TrialObstacles,
    contact_counter,
    true_labels,
)
from lfd.tasks.ur10.cycle import CycleResult, CycleSettings, plan_cycle_push, run_cycle, toppled_by_vision
from lfd.tasks.ur10.push_primitive import SKIP_NOT_FOUND, PushPlan


class _Recorder:
    """Motion observer: joints every control step; images from the push on; at each vision tracking
    sample of the push cycle (:meth:`on_track`) the vision position and, for scoring, the true pose.
    With ``record="end"`` it records none of these (the cycle then runs without it)."""

    def __init__(self, ctx: PushCell, config: CollectionConfig, rng: np.random.Generator) -> None:
        self.ctx, self.rng = ctx, rng
        c = config
        self.full = c.record == "full"
        self.image_every = max(1, int(round(1.0 / (c.image_hz * CONTROL_DT)))) if c.image_hz > 0 and self.full \
            else 0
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
        with self.ctx.cell.scoring():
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


@dataclass
class _Trial:
    """What one trial saw and did, filled in step by step (positions [m, world], poses (7,))."""

    record: str = "full"
    resets: int = 0
    attempts: list[str] = field(default_factory=list)
    det: Any = None
    start_body: tuple[np.ndarray, np.ndarray] | None = None
    true0: np.ndarray | None = None
    quat0: np.ndarray | None = None
    cloud0: Any = None
    obj0: Any = None
    theta: float = float("nan")
    distance: float = float("nan")
    plan: PushPlan | None = None
    cycle: CycleResult | None = None
    rec: _Recorder | None = None
    true1: np.ndarray | None = None
    quat1: np.ndarray | None = None
    end_body: tuple[np.ndarray, np.ndarray] | None = None
    next_body: tuple[np.ndarray, np.ndarray] | None = None
    cloud1: Any = None
    obj1: Any = None
    obstacles: TrialObstacles | None = None  # what the trial knows of the obstacles (None: there are none)
    aim: bool = False  # pushes aimed at the sensed boxes (``--directions obstacles``)
    aimed: bool = False  # the push chosen was aimed at one
    counter: Any = None  # the obstacle contacts of the push (ground truth, scoring only)
    obstacle_truth: dict[str, Any] = field(default_factory=dict)


def _placement_ok(trial: _Trial) -> Callable[[np.ndarray], bool] | None:
    """Where a placement may go: clear of the sensed obstacles (None: anywhere, without obstacles)."""
    if trial.obstacles is None:
        return None
    return trial.obstacles.placement_ok(AIM_NEAR if trial.aim else None)


def _reset_object(ctx: PushCell, rng: np.random.Generator, trial: _Trial) -> None:
    """The study's human intervention, done automatically: the object to a random pushable place (clear of
    the sensed obstacles)."""
    with ctx.cell.scoring():  # the reset itself avoids the parked objects' true positions
        ctx.scene.reset_object(ctx.cell, ctx.config.object, rng, accept=_placement_ok(trial))
    ctx.settle(0.3)


def _in_region(ctx: PushCell) -> Callable[[np.ndarray], bool]:
    def in_region(xy: np.ndarray) -> bool:
        return bool(ctx.scene.in_pushable_region(xy, margin=0.0))
    return in_region


def _observe(ctx: PushCell, rng: np.random.Generator, record: str) -> tuple[Any, Any]:
    """The scene cloud (None when the trial records no scene clouds) and the object found in it: with
    ``record="end"`` by :meth:`~lfd.perception.pointcloud.VisionSystem.locate_now`, the same detection
    from the same draws of ``rng`` without building the scene cloud."""
    if record == "end":
        return None, ctx.vision.locate_now(ctx.threshold, rng)
    cloud = ctx.vision.capture(rng)
    return cloud, ctx.vision.locate(cloud, ctx.threshold)


def place_object(ctx: PushCell, rng: np.random.Generator, start: list[float] | None, trial: _Trial) -> None:
    """Put the arm at home and the object at ``start`` (7,: body pos + quat) or, if None, at a fresh
    random placement (a reset), and let it settle."""
    if start is None:
        pos = ctx.scene.random_object_position(rng, ctx.config.object, accept=_placement_ok(trial))
        quat = np.array([np.cos(a := rng.uniform(-np.pi, np.pi) / 2), 0.0, 0.0, np.sin(a)])
        trial.resets += 1
    else:
        pos, quat = np.asarray(start[:3]), np.asarray(start[3:7])
    ctx.place(pos, quat)
    ctx.settle(0.3)


def find_pushable(ctx: PushCell, rng: np.random.Generator, trial: _Trial) -> None:
    """Locate the object by vision, resetting it (up to 5 times) while it is not found, outside the
    pushable region or tipped over; then the start cloud and, for the record, the true start pose."""
    obj = ctx.catalogue
    rolls = ctx.config.object == "ball"
    in_region = _in_region(ctx)
    det = ctx.vision.locate_now(ctx.threshold, rng)
    for _ in range(5):
        upright = not toppled_by_vision(det, obj.height, rolls=rolls)
        if det.found and in_region(det.position) and upright:
            break
        _reset_object(ctx, rng, trial)
        trial.resets += 1
        det = ctx.vision.locate_now(ctx.threshold, rng)
    trial.det = det
    with ctx.cell.scoring():  # the true start, for the record
        trial.start_body = ctx.true_body()
        trial.true0, trial.quat0 = ctx.true_centre()
    trial.cloud0, trial.obj0 = _observe(ctx, rng, trial.record)


def choose_push(ctx: PushCell, config: CollectionConfig, rng: np.random.Generator, trial: _Trial,
                settings: CycleSettings) -> None:
    """Draw directions (up to ``max_attempts`` planned) until the push at the vision position can be planned;
    every unplannable one is counted by its skip reason. Among obstacles a direction whose tool line comes near
    a sensed one is refused before planning (``obstacle``; up to four times ``max_attempts`` draws), and a
    planned push whose line needs fast joints after it (``joint_sweep``). With ``directions="obstacles"`` each
    draw is aimed at a sensed box (:meth:`~lfd.tasks.ur10.collection.obstacles.TrialObstacles.aim`: its length
    drives the object into the box, the gripper keeps clear), or, when there is no such push, a uniform
    direction of the trial's own length under the tests above."""
    det = trial.det
    if not det.found:
        trial.attempts.append(SKIP_NOT_FOUND)
        return
    obst = trial.obstacles
    planned = 0
    own_distance = trial.distance
    lengths = config.distance_range or (AIM_MIN_LENGTH, MAX_PUSH_DISTANCE)
    for _ in range(config.max_attempts * (4 if obst is not None else 1)):
        if planned >= config.max_attempts:
            break
        aimed = obst.aim(rng, det.position[:2], trial.obj0.points.points, lengths) \
            if obst is not None and trial.aim and trial.obj0.found else None
        trial.aimed = aimed is not None
        if aimed is not None:
            trial.theta, trial.distance = aimed
        else:
            trial.distance = own_distance
            trial.theta = choose_direction(rng, config.directions, det.position, config.keep_reachable,
                                           _in_region(ctx), travel=trial.distance + 0.05)
        if obst is not None and aimed is None and not obst.arm_clear(det.position[:2], trial.theta, trial.distance):
            trial.attempts.append(SKIP_OBSTACLE)
            continue
        planned += 1
        trial.plan = plan_cycle_push(ctx, det.position[:2], trial.theta, trial.distance, settings)
        if trial.plan.success and obst is not None:
            trial.plan, why = obst.steady(trial.plan)
            if why:
                trial.attempts.append(why)
                trial.plan = None
                continue
        if trial.plan.success:
            break
        trial.attempts.append(trial.plan.reason)


def push_and_watch(ctx: PushCell, config: CollectionConfig, rng: np.random.Generator, trial: _Trial,
                   settings: CycleSettings) -> None:
    """Run the planned push as one push cycle with the recorder watching (a collided approach is
    recorded as what happened: whatever it knocked stays where it is)."""
    trial.rec = rec = _Recorder(ctx, config, rng)
    if trial.plan is not None and trial.plan.success:
        observer: Callable[[Any], None] | None = rec if rec.full else None
        if trial.obstacles is not None:  # counts contacts with the boxes (ground truth, scoring only)
            observer = trial.counter = contact_counter(ctx, observer)
        trial.cycle = run_cycle(ctx, trial.det, trial.theta, trial.distance, rng, settings=settings,
                                plan=trial.plan, observer=observer,
                                on_track=rec.on_track if rec.full else None)
        if trial.cycle.skipped:
            trial.attempts.append(trial.cycle.reason)


def after_push(ctx: PushCell, rng: np.random.Generator, trial: _Trial) -> None:
    """The true end pose (for the record), the next trial's start (a fresh placement when no push
    could be planned here) and the end cloud."""
    with ctx.cell.scoring():  # the true end, for the record
        trial.true1, trial.quat1 = ctx.true_centre()
        trial.end_body = ctx.true_body()
    if trial.obstacles is not None:  # against a box, by ground truth (scoring only)
        trial.obstacle_truth = true_labels(ctx, trial.counter)
    trial.next_body = trial.end_body
    if trial.cycle is None:
        _reset_object(ctx, rng, trial)
        with ctx.cell.scoring():
            trial.next_body = ctx.true_body()
        ctx.place(*trial.end_body)
        trial.resets += 1
    trial.cloud1, trial.obj1 = _observe(ctx, rng, trial.record)


def run_trial(ctx: PushCell, config: CollectionConfig, index: int, start: list[float] | None,
              obstacles: TrialObstacles | None = None) -> TrialRecord:
    """Run trial ``index`` of ``config`` in the push cell ``ctx``, starting from the object pose
    ``start`` (7,: body pos + quat, or None for a fresh random placement). Returns the complete
    record; its ``next_pose`` attribute is the next trial's start (``end_pose``, or a fresh placement
    when no push could be planned here). ``obstacles``: the cell's table survey
    (:class:`~lfd.tasks.ur10.collection.obstacles.TrialObstacles`; surveyed here when the collection has
    obstacles and none is given).

    Every decision (is the object pushable, which push, when it is still, what happened) is taken
    from vision under the cell's ground-truth fence (:mod:`lfd.tasks.ur10.cycle`); the true pose is
    read only through :meth:`~lfd.tasks.ur10.cell.PushCell.true_body`, for the record and the
    ``*_true`` labels.
    """
    if config.obstacles and obstacles is None:
        obstacles = TrialObstacles.survey(ctx, config.seed)
    rng = trial_rng(config.seed, index)
    wall0 = time.perf_counter()
    trial = _Trial(record=config.record, obstacles=obstacles if config.obstacles else None,
                   aim=config.directions == "obstacles")
    place_object(ctx, rng, start, trial)
    settings = CycleSettings(push_speed=config.push_speed, vision_hz=config.vision_hz,
                             settle_max_s=config.settle_max_s, defer_tracking=config.record == "end")
    with ctx.cell.ground_truth_fence():
        find_pushable(ctx, rng, trial)
        trial.distance = config.trial_distance(index)
        choose_push(ctx, config, rng, trial, settings)
        push_and_watch(ctx, config, rng, trial, settings)
        after_push(ctx, rng, trial)
    return trial_record(ctx, config, index, trial, time.perf_counter() - wall0)


def trial_record(ctx: PushCell, config: CollectionConfig, index: int, trial: _Trial, wall_s: float
                 ) -> TrialRecord:
    """The dataset record of a finished trial: labels from vision (the cycle's) and the same measured
    on ground truth for scoring, the tracking, joint and cloud arrays, the images. Long: it is one
    table of the file's per-trial attributes, kept in one place so the schema reads top to bottom."""
    c, obj, cycle, det = config, ctx.catalogue, trial.cycle, trial.det
    obj0, obj1, rec = trial.obj0, trial.obj1, trial.rec
    assert rec is not None and trial.true0 is not None and trial.true1 is not None
    assert trial.quat0 is not None and trial.quat1 is not None
    assert trial.start_body is not None and trial.end_body is not None and trial.next_body is not None
    true0, true1, theta = trial.true0, trial.true1, trial.theta
    rolls = c.object == "ball"
    executed = bool(cycle is not None and cycle.executed)
    oc = cycle.outcome if cycle is not None else None
    collided = bool(cycle is not None and cycle.reason == "push_collision")
    truth = _true_labels(true0, trial.quat0, true1, trial.quat1, theta, executed, collided, rolls)
    success = bool(executed and oc is not None and oc.success)
    slipped = bool(executed and oc is not None and oc.slipped)
    toppled = bool(executed and oc is not None and oc.toppled)
    stuck = bool(executed and (oc is None or oc.stuck))
    skipped = not executed
    attempts = trial.attempts
    vis = np.asarray(rec.samples["vision_pos"], dtype=float).reshape(-1, 3)
    tru = np.asarray(rec.samples["true_pos"], dtype=float).reshape(-1, 3)
    errs = np.linalg.norm(vis - tru, axis=1) if len(vis) else np.zeros(0)
    errs = errs[np.isfinite(errs)]
    err_start = float(np.linalg.norm(obj0.position - true0)) if obj0.found else float("nan")
    err_end = float(np.linalg.norm(obj1.position - true1)) if obj1.found else float("nan")
    with ctx.cell.scoring():  # the true camera poses beside the believed ones, for the record
        cameras = ctx.camera_info()

    attrs: dict[str, Any] = {
        "seed_entropy": int(c.seed), "object": c.object, "surface": c.surface,
        "theta": theta, "distance": trial.distance, "push_speed": c.push_speed,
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
        "resets": trial.resets,
        "start_pos_true": true0.tolist(), "end_pos_true": true1.tolist(),
        "start_pos_vision": obj0.position.tolist(), "end_pos_vision": obj1.position.tolist(),
        **truth,
        "vision_err_start_mm": err_start * 1000, "vision_err_end_mm": err_end * 1000,
        "vision_err_median_mm": float(np.median(errs) * 1000) if errs.size else float("nan"),
        "start_pose": _pose_json(*trial.start_body), "end_pose": _pose_json(*trial.end_body),
        "next_pose": _pose_json(*trial.next_body),
        "wall_s": wall_s, "episode": index // c.episode_len,
        "cameras": cameras,
    }
    if trial.obstacles is not None:  # the sensed boxes, the vision labels and (scoring only) the true ones
        attrs.update(trial.obstacles.labels(obj1))
        attrs["aimed_at_obstacle"] = bool(trial.aimed and executed)
        attrs.update(trial.obstacle_truth)
    arrays = _trial_arrays(rec, trial, vis, tru, c.cloud_voxel_m, scene_clouds=c.record == "full")
    images = {cam: (np.asarray(t), frames) for cam, (t, frames) in rec.frames.items()}
    return TrialRecord(index, attrs, arrays, images)


def _trial_arrays(rec: _Recorder, trial: _Trial, vis: np.ndarray, tru: np.ndarray, voxel_m: float, *,
                  scene_clouds: bool = True) -> dict[str, np.ndarray]:
    """The record's arrays: tracking samples (vision ``vis`` and true ``tru`` (T, 3) [m, world]), joints,
    the start/end clouds (voxel-downsampled to ``voxel_m`` [m]; empty unless ``scene_clouds``) and the
    object's points."""
    from lfd.perception.pointcloud import PointCloud, voxel_downsample

    obj0, obj1 = trial.obj0, trial.obj1
    arrays: dict[str, np.ndarray] = {
        "time": np.asarray(rec.samples["time"], dtype=np.float64),
        "vision_pos": vis, "true_pos": tru,
        "true_quat": np.asarray(rec.samples["true_quat"], dtype=float).reshape(-1, 4),
        "joints/time": np.asarray(rec.joints["time"], dtype=np.float64),
        "joints/q": np.asarray(rec.joints["q"], dtype=float).reshape(-1, 6),
        "joints/dq": np.asarray(rec.joints["dq"], dtype=float).reshape(-1, 6),
        "joints/tcp": np.asarray(rec.joints["tcp"], dtype=float).reshape(-1, 3),
    }
    for key, cloud in (("cloud_start", trial.cloud0), ("cloud_end", trial.cloud1)):
        arrays.update(_cloud_arrays(key, voxel_downsample(cloud, voxel_m) if scene_clouds else PointCloud.empty()))
    arrays.update(_cloud_arrays("object_start", obj0.points))
    arrays.update(_cloud_arrays("object_end", obj1.points))
    return arrays


__all__ = ["choose_direction", "run_trial"]
