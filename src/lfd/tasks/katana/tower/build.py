"""``lfd build-tower``: find, recognise, pick and stack the Katana's blocks by itself (practical section 4).

1. **Scatter** (:func:`scatter`): the blocks are put at seeded random, non-overlapping, reachable poses
   away from the tower spot. This is the only ground-truth write; everything after it runs inside
   :meth:`~lfd.sim.cell.Cell.ground_truth_fence` and uses the robot's sensing only.
2. **Localise** with the overhead camera through the calibration file
   (:func:`~lfd.perception.block_pose.detect_blocks`: background subtraction, blobs, pixel -> robot).
3. **Recognise** each blob with the wrist camera held above it
   (:func:`~lfd.tasks.katana.recognition.recognize_at`, PCA); the same wrist image gives a fine position
   and the yaw (:func:`~lfd.perception.block_pose.wrist_block_pose`, the block's symmetry applied).
   Unknown objects are reported and left where they are.
4. **Plan** the stacking order (:func:`~lfd.plan.stacking.plan_stack`) from the identities.
5. **Execute** each block: the approach (to a hover point above the block) is run by the SEDS pick
   model and the transport (to a point above the tower) by the SEDS place model, both as ``lfd run-ds``
   runs them (:mod:`lfd.tasks.katana.ds.session`: DS reference through IK to the servos, floor and keep-out);
   the vertical descents and lifts are straight lines; grasps are friction only. The finger gap (a
   joint sensor) tells a missed or slipped grasp, which is re-localised and retried (bounded). After each
   placement the wrist camera looks down at the tower: the top block's position and (from its apparent
   size) its height are checked against the plan; a block knocked off makes the rest re-plan from an
   overhead image.
6. **Report** after ``wait_s`` of simulated waiting (scoring reads the true poses, inside
   :meth:`~lfd.sim.cell.Cell.scoring` only): blocks stacked, tower height, whether it stood (no block
   moved more than 1 cm during the wait), simulated and wall time, the failure class.

Failure classes (:data:`FAILURE_CLASSES`): ``recognition``, ``localisation``, ``grasp``, ``reach/IK``,
``collision``, ``collapse``. Frames: world [m] unless a name says ``_base``; yaws [rad] about +z.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import InvalidInputError, UnreachableError
from lfd.perception.block_pose import (
    COLOUR_HUE_DEG,
    Footprint,
    block_yaw,
    detect_blocks,
    hue_distance,
    wrist_block_pose,
)
from lfd.plan.stacking import STRATEGIES, BlockGeometry, StackPlan, plan_stack
from lfd.sim.katana_scene import (
    BLOCKS,
    TOOL_TO_FINGERTIP,
    TRANSIT_HEIGHT,
    BlockInfo,
    block_info,
    radial_yaw,
    random_block_layout,
    tower_spot_position,
)

FAIL_RECOGNITION = "recognition"
FAIL_LOCALISATION = "localisation"
FAIL_GRASP = "grasp"
FAIL_REACH = "reach/IK"
FAIL_COLLISION = "collision"
FAIL_COLLAPSE = "collapse"
FAILURE_CLASSES = (FAIL_RECOGNITION, FAIL_LOCALISATION, FAIL_GRASP, FAIL_REACH, FAIL_COLLISION, FAIL_COLLAPSE)
UNKNOWN_BLOCK = "block_unknown"
#: Katana finger size (ROBOTS.md): thickness along the closing axis and width across it [m].
FINGER_THICKNESS = 0.0255
FINGER_WIDTH = 0.056
#: Free distance [m] between a scattered block's footprint and the tower spot (and the capture cross):
#: the tower's bottom brick reaches 5.5 cm from the axis, and open fingers need room beside it.
SPOT_CLEARANCE = 0.09

Progress = Callable[[str, int, int], None]


# ------------------------------------------------------------------ configuration
@dataclass(frozen=True)
class TowerConfig:
    """Settings of one tower build (validated by :meth:`validate` before any work).

    Attributes:
        seed: seed of the scatter (and of the ``random`` strategy).
        objects: blocks to scatter (catalogue names, or ``block_unknown`` for an untrained one).
        strategy: stacking strategy, one of :data:`~lfd.plan.stacking.STRATEGIES`.
        calibration, pca, pick_model, place_model: model files (calibration JSON, PCA folder, SEDS HDF5).
        out: output folder; video: record an MP4 from the front camera.
        wait_s: simulated wait before the stability check [s]; moved_tol: "stood" threshold [m].
        max_grasp_tries: attempts per block; max_replans: re-plans after a failed placement check;
        release_clearance: the held block is let go this far [m] above its support (a block that slipped
        a few mm down in the fingers then still lands without the arm pressing on the tower);
        overhead_supersample: overhead render scale.
        use_ds: drive approach and transport by the SEDS models (False: joint-space moves, for tests).
        ds_max_time: give up a DS segment after this long [s].
    """

    seed: int = 0
    objects: tuple[str, ...] = tuple(BLOCKS)
    strategy: str = "height"
    calibration: Path = Path("data/calibration/calibration.json")
    pca: Path = Path("data/pca")
    pick_model: Path = Path("data/models/seds_pick.h5")
    place_model: Path = Path("data/models/seds_place.h5")
    out: Path = Path("data/tower")
    video: bool = False
    wait_s: float = 5.0
    moved_tol: float = 0.01
    max_grasp_tries: int = 2
    max_replans: int = 2
    release_clearance: float = 0.008
    overhead_supersample: int = 2
    use_ds: bool = True
    ds_max_time: float = 15.0
    write_files: bool = True

    def validate(self) -> TowerConfig:
        known = set(BLOCKS) | {UNKNOWN_BLOCK}
        bad = [o for o in self.objects if o not in known]
        if bad:
            raise InvalidInputError(f"unknown objects {bad}. Available objects: {sorted(known)}")
        if not self.objects:
            raise InvalidInputError("--objects: give at least one block")
        if len(set(self.objects)) != len(self.objects):
            raise InvalidInputError(f"--objects lists a block twice: {list(self.objects)}")
        if self.strategy not in STRATEGIES:
            raise InvalidInputError(f"unknown strategy '{self.strategy}'. Available strategies: {list(STRATEGIES)}")
        if self.wait_s < 0 or self.moved_tol <= 0 or self.max_grasp_tries < 1 or self.overhead_supersample < 1:
            raise InvalidInputError("wait_s >= 0, moved_tol > 0, max_grasp_tries >= 1, overhead_supersample >= 1")
        return self


def block_geometry(info: BlockInfo) -> BlockGeometry:
    """The planner's view of a catalogue block: flat top/bottom in-radii and top area."""
    sx, sy, sz = info.size
    if info.shape == "cylinder":
        r = sx / 2.0
        return BlockGeometry(info.name, sz, r, r, float(np.pi * r * r))
    bottom = min(sx, sy) / 2.0
    if info.shape == "prism":
        return BlockGeometry(info.name, sz, 0.0, bottom, 0.0)
    return BlockGeometry(info.name, sz, bottom, bottom, sx * sy)


def yaw_period(info: BlockInfo) -> float:
    """Symmetry period of a block's yaw [rad] (0: any yaw)."""
    if info.rotation_symmetric:
        return 0.0
    return np.pi / 2 if abs(info.size[0] - info.size[1]) < 1e-9 else np.pi


def apparent_size_xy(info: BlockInfo, camera_height: float) -> tuple[float, float]:
    """Extents (x, y) [m] of a block's outline seen straight down from ``camera_height`` [m] above its
    bottom, cast onto the plane of its top: a prism's x extent is its base, seen at the table."""
    sx, sy, sz = info.size
    if info.shape == "prism":
        return sx * (camera_height - sz) / camera_height, sy
    return sx, sy


# ------------------------------------------------------------------ log and result
@dataclass
class BuildLog:
    """Every detection, recognition, grasp, placement and check, as JSON-ready dicts in time order."""

    events: list[dict[str, Any]] = field(default_factory=list)

    def add(self, kind: str, t: float, **info: Any) -> dict[str, Any]:
        ev = {"kind": kind, "t": round(float(t), 3), **info}
        self.events.append(ev)
        return ev


@dataclass(frozen=True)
class TowerResult:
    """Outcome of a build (the figures of ``metrics.json``)."""

    seed: int
    strategy: str
    objects: tuple[str, ...]
    plan: dict[str, Any]
    stacked: int
    planned: int
    height_m: float
    stood: bool
    max_moved_m: float
    sim_time_s: float
    wall_time_s: float
    cpu_time_s: float
    failure: str
    failure_reason: str
    recognised: dict[str, str]
    recognised_correctly: int
    n_detections: int
    grasp_attempts: int
    replans: int
    files: dict[str, str] = field(default_factory=dict)

    @property
    def full(self) -> bool:
        """Every trained object stacked and the tower stood."""
        return self.stood and self.stacked == self.planned and self.planned == sum(
            o != UNKNOWN_BLOCK for o in self.objects)

    def metrics(self) -> dict[str, Any]:
        d = asdict(self)
        d["full_tower"] = self.full
        d["realtime_ratio"] = self.wall_time_s / self.sim_time_s if self.sim_time_s > 0 else float("nan")
        return d


class BuildFailure(Exception):
    """Internal: a step failed with a named class."""

    def __init__(self, cls: str, reason: str) -> None:
        super().__init__(reason)
        self.cls, self.reason = cls, reason


# ------------------------------------------------------------------ scatter (the only truth write)
def scatter(cell, names: tuple[str, ...], seed: int) -> dict[str, tuple[np.ndarray, float]]:  # noqa: ANN001
    """Seeded random resting poses for ``names`` (world [m], yaw [rad]); written into the cell. Drawn in
    catalogue order whatever the order of ``names``, so a seed gives the same layout to every strategy."""
    from lfd.sim.katana_scene import apply_layout

    trained = [n for n in BLOCKS if n in names]
    layout = random_block_layout(np.random.default_rng(seed), cell, trained, spot_clearance=SPOT_CLEARANCE)
    if UNKNOWN_BLOCK in names:  # not in the catalogue: a free reachable spot drawn by the same sampler's rules
        for k in range(50):
            extra = random_block_layout(np.random.default_rng([seed, 1, k]), cell, ["block_cube"],
                                        spot_clearance=SPOT_CLEARANCE)
            pos, yaw = extra["block_cube"]
            if all(np.linalg.norm(pos[:2] - p[:2]) > 0.025 + block_info(n).footprint_radius + 0.02
                   for n, (p, _) in layout.items()):
                layout[UNKNOWN_BLOCK] = (np.array([pos[0], pos[1], 0.0125]), yaw)
                break
        else:
            raise InvalidInputError(f"no free spot for {UNKNOWN_BLOCK} next to {trained} (seed {seed})")
    apply_layout(cell, layout)
    return layout


# ------------------------------------------------------------------ the builder
@dataclass
class Estimate:
    """What the robot believes about one detected object (world frame)."""

    index: int
    label: str
    xy: np.ndarray
    yaw: float
    distance: float = float("nan")
    footprint: dict[str, Any] | None = None


class TowerBuilder:
    """Runs one build on a Katana set-up with loaded models (see the module docstring)."""

    def __init__(self, setup, config: TowerConfig, calibration, recognition, pick_model, place_model,  # noqa: ANN001
                 observer: Callable | None = None, progress: Progress | None = None) -> None:
        self.s = setup
        self.cell, self.arm, self.ik = setup.cell, setup.arm, setup.ik
        self.cfg = config
        self.cal = calibration
        self.rec = recognition
        self.pick_model, self.place_model = pick_model, place_model
        self.observer = observer
        self.progress = progress
        self.log = BuildLog()
        self.spot = tower_spot_position(self.cell)
        self.place_yaw = radial_yaw(self.cell, self.spot)
        self.tower: list[str] = []  # believed tower content, bottom first
        self.tower_top = 0.0
        self.grasp_attempts = 0
        self.replans = 0
        self.background: np.ndarray | None = None
        self.estimates: list[Estimate] = []  # every recognition
        self.first_estimates: list[Estimate] = []  # the first survey's (scored for recognition)
        self._gap_tendon = self.cell._id(__import__("mujoco").mjtObj.mjOBJ_TENDON, "katana_gripper_gap",
                                         "tendon", self.cell.model.ntendon)

    # ---------------------------------------------------------------- sensing
    @property
    def t(self) -> float:
        return self.cell.time

    def finger_gap(self) -> float:
        """Gap between the finger pads [m] (tendon length: the finger joint sensors)."""
        return float(self.cell.data.ten_length[self._gap_tendon])

    def overhead(self) -> np.ndarray:
        from lfd.tasks.katana.setup import OVERHEAD_CAMERA

        w, h = self.cal.image_size
        s = self.cfg.overhead_supersample
        return self.cell.render_rgb(OVERHEAD_CAMERA, w * s, h * s)

    def localise(self, image: np.ndarray) -> list[np.ndarray]:
        """World xy (2,) of every blob of an overhead image."""
        from lfd.robots.katana import base_to_world

        assert self.background is not None
        dets = detect_blocks(image, self.background, self.cal.calibration, supersample=self.cfg.overhead_supersample)
        out = []
        for k, d in enumerate(dets):
            p = base_to_world(self.cell, np.array([*d.footprint.xy, 0.0]))
            out.append(p[:2])
            self.log.add("detection", self.t, index=k, xy_world=p[:2], area_px=d.footprint.area_px,
                         length_m=d.footprint.length, width_m=d.footprint.width)
        return out

    def wrist_footprint(self, image: np.ndarray, camera_pose: np.ndarray, plane_z: float) -> Footprint | None:
        from lfd.tasks.katana.setup import WRIST_CAMERA

        h, w = image.shape[:2]
        return wrist_block_pose(image, camera_pose, self.cell.camera_intrinsics(WRIST_CAMERA, w, h), plane_z)

    def recognise(self, index: int, xy: np.ndarray) -> Estimate:
        """Wrist view above ``xy``: identity (PCA), then fine xy and yaw from the same image."""
        from lfd.tasks.katana.recognition import recognize_at

        view = recognize_at(self.cell, self.arm, self.ik, self.rec, xy, observer=self.observer)
        if not view.ok:  # no view there: the object counts as unknown (logged) and the build goes on
            self.log.add("recognition", self.t, index=index, label="unknown", reason=view.reason)
            est = Estimate(index, "unknown", np.asarray(xy, float), 0.0)
            self.estimates.append(est)
            return est
        est = Estimate(index, view.label, np.asarray(xy, float), 0.0, view.distance)
        if view.label in BLOCKS and view.image is not None and view.camera_pose is not None:
            info = block_info(view.label)
            fp = self.wrist_footprint(view.image, view.camera_pose, info.height)
            if fp is not None:
                cam_h = float(view.camera_pose[2, 3])
                yaw = block_yaw(fp, apparent_size_xy(info, cam_h), info.rotation_symmetric)
                est = Estimate(index, view.label, fp.xy, yaw, view.distance, fp.to_dict())
        self.log.add("recognition", self.t, index=index, label=est.label, distance=est.distance,
                     xy_world=est.xy, yaw=est.yaw, footprint=est.footprint)
        self.estimates.append(est)
        return est

    # ---------------------------------------------------------------- motion
    def _fail_motion(self, res, what: str) -> None:  # noqa: ANN001
        if not res.success:
            cls = FAIL_COLLISION if "collision" in res.reason else FAIL_REACH
            raise BuildFailure(cls, f"{what}: {res.reason}")

    def straight(self, z: float, xy: np.ndarray | None = None, speed: float = 0.1, what: str = "line") -> None:
        from lfd.control.motion import move_straight

        p, rot = self.arm.tool_pose()
        target = np.array([*(p[:2] if xy is None else xy), z])
        res = move_straight(self.arm, self.ik, target, rot, speed=speed, settle_time=0.2, observer=self.observer)
        self._fail_motion(res, what)

    def via_points(self, start: np.ndarray, target: np.ndarray, max_turn: float = 0.8) -> list[np.ndarray]:
        """Intermediate tool positions [m, world] on an arc about the base axis when ``start`` and ``target``
        lie more than ``max_turn`` [rad] apart in bearing: the straight segment between them would cross
        the region near the base where the gripper cannot point down (and the pedestal). The arc runs
        through the front (bearing 0), as the pan joint's range does."""
        from lfd.robots.katana import base_to_world, world_to_base

        a, b = world_to_base(self.cell, start), world_to_base(self.cell, target)
        th0, th1 = np.arctan2(a[1], a[0]), np.arctan2(b[1], b[0])
        turn = float(th1 - th0)  # not wrapped: the pan joint cannot turn through the back (+-pi)
        n = int(np.ceil(abs(turn) / max_turn))
        if n <= 1:
            return []
        r = float(np.clip(max(np.hypot(a[0], a[1]), np.hypot(b[0], b[1])), 0.2, 0.25))
        z = max(a[2], b[2]) if a[2] < b[2] + 0.05 else b[2]  # from high up (home): at the target's height
        out = []
        for k in range(1, n):
            th = th0 + turn * k / n
            out.append(base_to_world(self.cell, np.array([r * np.cos(th), r * np.sin(th), z])))
        return out

    def reach(self, model, target: np.ndarray, yaw: float, what: str) -> None:  # noqa: ANN001
        """Move the tool to ``target`` [m, world], gripper down at ``yaw``: by the DS (floor at the lower
        of the start and target heights; via points on an arc round the base for large turns, passed
        through without stopping) or, without DS, by joint-space moves to top-down IK solutions."""
        from lfd.control.motion import move_to_joints
        from lfd.robots.katana import solve_top_down

        start = self.arm.tool_pose()[0]
        legs = [*self.via_points(start, target), np.asarray(target, dtype=float)]
        floor = float(min(start[2], target[2]))
        for i, leg in enumerate(legs):
            last = i == len(legs) - 1
            if self.cfg.use_ds and model is not None:
                from lfd.tasks.katana.ds.session import run_ds_to

                kw: dict[str, Any] = {} if last else {"stop_tol": 0.01, "rest_speed": 10.0, "settle_s": 0.0}
                try:
                    run = run_ds_to(self.cell, self.ik, model, leg, yaw, floor_world=floor,
                                    max_time=self.cfg.ds_max_time, observer=self.observer, **kw)
                except UnreachableError as exc:
                    raise BuildFailure(FAIL_REACH, f"{what}: {exc}") from exc
                self.log.add("ds", self.t, what=what, leg=i, legs=len(legs), target_world=leg,
                             converged=run.converged, duration_s=run.duration_s,
                             final_error_mm=run.final_error_m * 1000, contact_steps=run.contact_steps,
                             ik_failures=run.ik_failures, ik_fallbacks=run.ik_fallbacks)
                if run.contact_steps:
                    raise BuildFailure(FAIL_COLLISION, f"{what}: the arm touched an obstacle during the DS run")
                if not run.converged and run.final_error_m > (0.005 if last else 0.02):
                    raise BuildFailure(FAIL_REACH, f"{what}: {run.reason}")
                if last:
                    self.reorient(leg, yaw, what)
                continue
            sol = solve_top_down(self.ik, leg, yaw, cell=self.cell, q0=self.arm.q)
            if not sol.success:
                raise BuildFailure(FAIL_REACH, f"{what}: {sol.reason}")
            self._fail_motion(move_to_joints(self.arm, sol.q, speed_scale=0.6, observer=self.observer), what)

    def reorient(self, target: np.ndarray, yaw: float, what: str, tilt_tol: float = 0.025,
                 yaw_tol: float = 0.035) -> None:
        """After a DS run whose IK could not hold the top-down pose all the way (the wrist roll ran into its
        limit on a long swing and IK fell back to axis-only or position-only): if the tool is tilted more
        than ``tilt_tol`` [rad] or turned more than ``yaw_tol`` [rad] (modulo pi: the grasp is symmetric)
        from ``yaw``, move in joint space to the exact top-down pose at ``target`` [m, world]."""
        from lfd.control.motion import move_to_joints
        from lfd.robots.katana import solve_top_down
        from lfd.tasks.katana.ds.loop import current_yaw

        rot = self.arm.tool_pose()[1]
        tilt = float(np.arccos(np.clip(-rot[2, 0], -1.0, 1.0)))
        dyaw = abs((current_yaw(self.arm) - yaw + np.pi / 2) % np.pi - np.pi / 2)
        if tilt <= tilt_tol and dyaw <= yaw_tol:
            return
        sol = solve_top_down(self.ik, target, yaw, cell=self.cell, q0=self.arm.q)
        if not sol.success:
            raise BuildFailure(FAIL_REACH, f"{what}: no top-down pose to turn the wrist to: {sol.reason}")
        self.log.add("reorient", self.t, what=what, tilt_rad=tilt, yaw_error_rad=dyaw)
        self._fail_motion(move_to_joints(self.arm, sol.q, speed_scale=0.6, observer=self.observer), what)

    def highest_reachable(self, xy: np.ndarray, z_low: float, z_high: float, yaw: float) -> float:
        """Highest tool height [m] in [z_low, z_high] (1 cm steps) with a top-down pose above ``xy``."""
        from lfd.robots.katana import solve_top_down

        for z in np.arange(z_high, z_low - 1e-9, -0.01):
            if solve_top_down(self.ik, np.array([xy[0], xy[1], z]), yaw, cell=self.cell, q0=self.arm.q).success:
                return float(z)
        return float(z_low)

    def clear_height(self) -> float:
        """Tool height [m] at which the fingertips clear the believed tower top by 3 cm."""
        return max(TRANSIT_HEIGHT, self.tower_top + TOOL_TO_FINGERTIP + 0.03)

    def rise(self) -> None:
        from lfd.tasks.katana.ds.loop import current_yaw

        p = self.arm.tool_pose()[0]
        z = self.clear_height()
        if p[2] < z - 0.005:
            z = self.highest_reachable(p[:2], p[2], z, current_yaw(self.arm))
            if z > p[2] + 0.005:
                self.straight(z, what="lift clear")

    def line_yaw(self, xy: np.ndarray, z_high: float, z_low: float, yaws: list[float],
                 z_min_high: float | None = None) -> tuple[float, float] | None:
        """A tool yaw of ``yaws`` (or that yaw + pi: the same two-finger grasp) with top-down IK solutions at
        both ends of the vertical line above ``xy`` [m, world] from ``z_low`` up to the highest top in
        [``z_min_high``, ``z_high``] (1 cm steps), on one wrist branch: (exact yaw [rad, world], top [m])."""

        tops = np.arange(z_high, (z_high if z_min_high is None else z_min_high) - 1e-9, -0.01)
        for top in tops:
            for y in yaws:
                for cand in (y, y + np.pi):
                    if self._line_ok(xy, top, z_low, cand):
                        return float((cand + np.pi) % (2 * np.pi) - np.pi), float(top)
        return None

    def _line_ok(self, xy: np.ndarray, z_high: float, z_low: float, yaw: float, step: float = 0.02) -> bool:
        """Top-down IK solutions every ``step`` [m] down the vertical line, each warm-started from the one
        above and no joint jumping more than 0.3 rad between them (one wrist branch all the way)."""
        from lfd.robots.katana import solve_top_down

        zs = np.unique(np.concatenate([np.arange(z_high, z_low, -step), [z_low]]))[::-1]
        q_prev = None
        for z in zs:
            res = solve_top_down(self.ik, np.array([xy[0], xy[1], z]), yaw, cell=self.cell,
                                 q0=self.arm.q if q_prev is None else q_prev, symmetric=False)
            if not res.success or (q_prev is not None and np.max(np.abs(res.q - q_prev)) > 0.3):
                return False
            q_prev = res.q
        return True

    def obstacles(self, est: Estimate) -> list[tuple[np.ndarray, float]]:
        """What the open fingers must not touch near ``est``: the tower (its widest believed block) and
        every other block the robot has seen and not stacked, as (xy [m, world], radius [m]) circles."""
        out = []
        if self.tower:
            out.append((self.spot[:2], max(block_info(n).footprint_radius for n in self.tower)))
        for e in self.estimates:
            if e.label in self.tower or e is est or np.linalg.norm(e.xy - est.xy) < 0.01:
                continue
            r = block_info(e.label).footprint_radius if e.label in BLOCKS else 0.03
            out.append((e.xy, r))
        return out

    @staticmethod
    def finger_clearance(xy: np.ndarray, yaw: float, opening: float,
                         obstacles: list[tuple[np.ndarray, float]]) -> float:
        """Smallest distance [m] between the open fingers' footprint (a rectangle about ``xy``: half
        ``opening`` plus a finger's thickness along the closing axis, half a finger's width across) and
        the obstacle circles; +inf without obstacles."""
        close = np.array([-np.sin(yaw), np.cos(yaw)])
        across = np.array([close[1], -close[0]])
        half = np.array([opening / 2 + FINGER_THICKNESS, FINGER_WIDTH / 2])
        best = np.inf
        for c, r in obstacles:
            d = np.asarray(c) - xy
            local = np.abs(np.array([d @ close, d @ across]))
            gap = float(np.linalg.norm(np.maximum(local - half, 0.0))) - r
            best = min(best, gap)
        return best

    def grasp_line(self, est: Estimate, z_want: float) -> tuple[float, float]:
        """Tool yaw and hover height for a top-down grasp of ``est``: the listed offsets, those whose open
        fingers keep 8 mm from the tower and the other blocks first, then closest to the place yaw (least
        wrist turn during transport); the highest reachable vertical line up to ``z_want`` (at least 6 cm
        above the grasp)."""
        info = block_info(est.label)
        if info.rotation_symmetric:
            cands = [self.place_yaw + k * np.pi / 8 for k in range(8)]
        else:
            cands = [est.yaw + o for o in info.grasp_yaw_offsets]
        obst = self.obstacles(est)
        opening = self.opening(est.label)

        def key(y: float) -> tuple[bool, float]:
            clear = self.finger_clearance(est.xy, y, opening, obst)
            return clear < 0.008, abs((y - self.place_yaw + np.pi / 2) % np.pi - np.pi / 2) - min(clear, 0.0)

        cands.sort(key=key)
        res = self.line_yaw(est.xy, z_want, info.grasp_height, cands, z_min_high=info.grasp_height + 0.06)
        if res is None:
            raise BuildFailure(FAIL_REACH, f"{est.label} at ({est.xy[0]:.3f}, {est.xy[1]:.3f}): no top-down grasp "
                                           "reachable along a vertical descent")
        return res

    def opening(self, name: str) -> float:
        """Finger gap [m] before a grasp: the block's grasp width plus 2.5 cm, at most fully open."""
        return float(min(self.arm.spec.gripper_open, block_info(name).grasp_width + 0.025))

    # ---------------------------------------------------------------- one block
    def pick(self, est: Estimate) -> float:
        """Grasp ``est`` and lift it; returns the lift height [m, world]."""
        from lfd.control.motion import actuate_gripper

        info = block_info(est.label)
        spec = self.arm.spec
        for attempt in range(1, self.cfg.max_grasp_tries + 1):
            self.grasp_attempts += 1
            z_want = max(self.clear_height(), self.tower_top + info.grasp_height + 0.03)
            yaw, z_hover = self.grasp_line(est, z_want)
            self.rise()
            self.arm.set_gripper(self.opening(est.label))
            hover = np.array([est.xy[0], est.xy[1], z_hover])
            self.reach(self.pick_model, hover, yaw, f"approach {est.label}")
            self.straight(info.grasp_height, what=f"descend to {est.label}")
            actuate_gripper(self.arm, spec.gripper_closed, 0.8, observer=self.observer)
            gap_closed = self.finger_gap()
            try:
                self.straight(z_hover, what=f"lift {est.label}")
            except BuildFailure as exc:  # the top of the checked line was marginal from the grasped pose
                if exc.cls != FAIL_REACH:
                    raise
                z_hover -= 0.02
                self.straight(z_hover, what=f"lift {est.label} (2 cm lower)")
            gap = self.finger_gap()
            ok = abs(gap - info.grasp_width) < 0.008 and abs(gap - gap_closed) < 0.004
            self.log.add("grasp", self.t, label=est.label, attempt=attempt, yaw=yaw, xy_world=est.xy,
                         hover_z=z_hover, gap_closed_m=gap_closed, gap_lifted_m=gap,
                         expected_gap_m=info.grasp_width, ok=ok)
            if ok:
                return z_hover
            # missed or slipped: open, look again from above where it was, retry
            actuate_gripper(self.arm, spec.gripper_open, 0.4, observer=self.observer)
            if attempt == self.cfg.max_grasp_tries:
                break
            again = self.recognise(est.index, est.xy)
            if again.label != est.label:
                raise BuildFailure(FAIL_GRASP, f"{est.label}: grasp failed and the block is no longer where it was")
            est.xy, est.yaw = again.xy, again.yaw
        raise BuildFailure(FAIL_GRASP, f"{est.label}: no firm grasp after {self.cfg.max_grasp_tries} attempts "
                                       f"(finger gap {self.finger_gap() * 1000:.1f} mm, expected "
                                       f"{info.grasp_width * 1000:.1f} mm)")

    def place(self, name: str, support_z: float) -> None:
        """Carry the held block over the tower (via a point where the carry height is reachable, if the
        block was lifted lower), lower it onto ``support_z`` [m] and let go."""
        from lfd.control.motion import actuate_gripper
        from lfd.robots.katana import solve_top_down

        info = block_info(name)
        z_carry = max(TRANSIT_HEIGHT, support_z + info.grasp_height + 0.03)
        z_low = support_z + info.grasp_height + self.cfg.release_clearance
        line = self.line_yaw(self.spot[:2], z_carry, z_low, [self.place_yaw])
        if line is None:
            raise BuildFailure(FAIL_REACH, f"{name}: the tower top at {support_z * 1000:.0f} mm cannot be reached "
                                           "top-down")
        yaw = line[0]
        p = self.arm.tool_pose()[0]
        if p[2] < z_carry - 0.005:  # lifted lower than the carry height: rise on the way, before the tower
            for f in np.linspace(0.1, 0.6, 6):
                w = p[:2] + f * (self.spot[:2] - p[:2])
                if solve_top_down(self.ik, np.array([*w, z_carry]), yaw, cell=self.cell).success:
                    self.reach(self.place_model, np.array([*w, z_carry]), yaw, f"transport {name} (rise)")
                    break
            else:
                raise BuildFailure(FAIL_REACH, f"{name}: no reachable point to rise to the carry height "
                                               f"{z_carry * 1000:.0f} mm")
        self.reach(self.place_model, np.array([self.spot[0], self.spot[1], z_carry]), yaw, f"transport {name}")
        self.straight(z_low, speed=0.05, what=f"lower {name}")
        actuate_gripper(self.arm, self.arm.spec.gripper_open, 0.6, observer=self.observer)
        self.tower.append(name)
        self.tower_top = support_z + info.height
        self.rise()

    def verify_top(self, name: str) -> dict[str, Any]:
        """Wrist look down the tower axis: which believed block is on top, and where.

        The top outline is cast onto the plane of the planned top; for each prefix of the believed tower,
        the outline its top block would give there (its known size, scaled by the camera's distance) is
        compared with the measured one, and the best match is the number of blocks still standing.
        ``ok``: all of them stand and the top block is within 12 mm of the tower axis."""
        from lfd.tasks.katana.setup import WRIST_CAMERA

        img = self.cell.render_rgb(WRIST_CAMERA, 640, 480)
        pose = self.cell.camera_pose(WRIST_CAMERA)
        plane = self.tower_top
        fp = self.wrist_footprint(img, pose, plane)
        if fp is None:
            return {"ok": False, "standing": 0, "reason": "no block seen on the tower"}
        cam_z = float(pose[2, 3])
        best_k, best_err = 0, np.inf
        z = 0.0
        for k, n in enumerate(self.tower, 1):
            info = block_info(n)
            z_bottom, z = z, z + info.height
            ax, ay = apparent_size_xy(info, cam_z - z_bottom)
            scale = (cam_z - plane) / max(cam_z - z, 1e-6)
            err = abs(max(ax, ay) * scale - fp.length) + abs(min(ax, ay) * scale - fp.width)
            hue = COLOUR_HUE_DEG.get(info.colour)
            if hue is not None and np.isfinite(fp.hue_deg) and hue_distance(hue, fp.hue_deg) > 35.0:
                continue  # another colour: not this block
            if err < best_err:
                best_k, best_err = k, err
        xy_err = float(np.linalg.norm(fp.xy - self.spot[:2]))
        standing = best_k if best_err < 0.012 else 0
        ok = standing == len(self.tower) and xy_err < 0.012
        return {"ok": ok, "standing": standing, "size_error_m": float(best_err), "xy_error_m": xy_err,
                "footprint": fp.to_dict(), "top_z_planned_m": self.tower_top,
                "reason": "" if ok else (f"{name} not where the plan put it: the top looks like "
                                         f"{self.tower[standing - 1] if standing else 'nothing known'}")}

    # ---------------------------------------------------------------- the whole build
    def survey(self) -> list[Estimate]:
        img = self.overhead()
        xys = self.localise(img)
        if not xys:
            raise BuildFailure(FAIL_LOCALISATION, "no block found in the overhead image")
        ests = [self.recognise(k, xy) for k, xy in enumerate(xys)]
        self.first_estimates = list(ests)
        return ests

    def make_plan(self, ests: list[Estimate], base: list[str]) -> StackPlan:
        by_label: dict[str, Estimate] = {}
        for e in ests:
            if e.label in BLOCKS and (e.label not in by_label or e.distance < by_label[e.label].distance):
                by_label[e.label] = e
        names = [n for n in self.cfg.objects if n in by_label] if self.cfg.strategy == "given" else \
            [e.label for e in ests if e.label in by_label and by_label[e.label] is e]
        geos = [block_geometry(block_info(n)) for n in names]
        rng = np.random.default_rng([self.cfg.seed, 7, self.replans])
        return plan_stack(geos, self.cfg.strategy, rng=rng, base=[block_geometry(block_info(n)) for n in base])

    def run(self) -> tuple[StackPlan, list[Estimate]]:
        ests = self.survey()
        plan = self.make_plan(ests, [])
        self.log.add("plan", self.t, **plan.to_dict())
        first_plan = plan
        by_label = {e.label: e for e in ests if e.label in BLOCKS}
        queue = list(plan.steps)
        done = 0
        total = len(queue)
        while queue:
            step = queue.pop(0)
            if self.progress:
                self.progress(f"stacking {step.name}", done, total)
            self.pick(by_label[step.name])
            self.place(step.name, self.tower_top)
            chk = self.verify_top(step.name)
            self.log.add("placement", self.t, label=step.name, support_z_m=step.support_z, **chk)
            done += 1
            if not chk["ok"]:
                if self.replans >= self.cfg.max_replans:
                    raise BuildFailure(FAIL_COLLAPSE, f"{chk['reason']}; {self.replans} re-plans already")
                self.replans += 1
                keep = self.tower[:chk["standing"]]
                fallen = self.tower[chk["standing"]:]
                self.tower = keep
                self.tower_top = sum(block_info(n).height for n in keep)
                ests = self.resurvey()
                by_label = {e.label: e for e in ests if e.label in BLOCKS}
                rest = [e for e in ests if e.label in BLOCKS and e.label not in keep]
                plan = self.make_plan(rest, keep)
                self.log.add("replan", self.t, tower=list(keep), fallen=fallen,
                             found=[e.label for e in rest], **plan.to_dict())
                queue = list(plan.steps)
                total = done + len(queue)
        if self.progress:
            self.progress("done", total, total)
        return first_plan, ests

    def resurvey(self) -> list[Estimate]:
        """Arm home, overhead image, and a wrist look at every blob away from the tower spot."""
        self.go_home()
        xys = [xy for xy in self.localise(self.overhead()) if np.linalg.norm(xy - self.spot[:2]) > 0.04]
        return [self.recognise(100 * self.replans + k, xy) for k, xy in enumerate(xys)]

    def go_home(self) -> None:
        from lfd.control.motion import move_to_joints

        self.rise()
        self._fail_motion(move_to_joints(self.arm, np.asarray(self.arm.spec.home), speed_scale=0.6,
                                         observer=self.observer), "home")


class StreamingVideo:
    """An observer that writes every ``1 / (fps * control_dt)``-th control step's front-camera frame straight
    into an MP4 (a build is minutes of simulated time: keeping the frames in memory would take gigabytes)."""

    def __init__(self, cell, path: Path, camera: str = "front", width: int = 480, height: int = 360,  # noqa: ANN001
                 fps: float = 20.0, control_dt: float = 0.01) -> None:
        import cv2

        self.cell, self.camera, self.width, self.height, self.path = cell, camera, width, height, Path(path)
        self.every = max(1, int(round(1.0 / (fps * control_dt))))
        self._count = 0
        fourcc = cv2.VideoWriter.fourcc(*"mp4v")
        self._writer: Any = cv2.VideoWriter(str(self.path), fourcc, fps, (width, height))

    def __call__(self, cell) -> None:  # noqa: ANN001
        import cv2

        if self._count % self.every == 0 and self._writer is not None:
            frame = cell.render_rgb(self.camera, self.width, self.height)
            self._writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
        self._count += 1

    def close(self) -> Path:
        if self._writer is not None:
            self._writer.release()
            self._writer = None
        return self.path


# ------------------------------------------------------------------ scoring (truth, after the build)
def _truth(cell, names: list[str]) -> dict[str, np.ndarray]:  # noqa: ANN001
    with cell.scoring():
        return {n: cell.body_pose(n).position.copy() for n in names}


def score_tower(before: dict[str, np.ndarray], after: dict[str, np.ndarray], spot: np.ndarray,
                moved_tol: float = 0.01, radius: float = 0.03) -> dict[str, Any]:
    """Stacked blocks (body within ``radius`` [m] of the tower axis), height [m] (top of the highest),
    stood (none moved more than ``moved_tol`` during the wait), from true positions before/after."""
    in_tower = [n for n, p in after.items() if np.linalg.norm(p[:2] - spot[:2]) < radius and n in BLOCKS]
    height = max((after[n][2] + block_info(n).height / 2 for n in in_tower), default=0.0)
    moved = {n: float(np.linalg.norm(after[n] - before[n])) for n in after}
    return {"stacked": in_tower, "height_m": float(height), "moved_m": moved,
            "max_moved_m": max(moved.values(), default=0.0),
            "stood": bool(in_tower) and all(moved[n] <= moved_tol for n in in_tower)}


def _match_recognition(layout: dict[str, tuple[np.ndarray, float]], ests: list[Estimate]) -> tuple[dict[str, str], int]:
    """Scoring: for every scattered object, the label given to the estimate nearest its true position."""
    out, correct = {}, 0
    for name, (pos, _) in layout.items():
        best = min(ests, key=lambda e: float(np.linalg.norm(e.xy - pos[:2])), default=None)
        lab = "not detected" if best is None or np.linalg.norm(best.xy - pos[:2]) > 0.03 else best.label
        expected = "unknown" if name == UNKNOWN_BLOCK else name
        out[name] = lab
        correct += lab == expected
    return out, correct


# ------------------------------------------------------------------ entry point
def build_tower(config: TowerConfig, *, progress: Progress | None = None, models: dict[str, Any] | None = None,
                fence_probe: Callable | None = None) -> TowerResult:
    """Scatter, localise, recognise, plan, stack, wait, score; write the outputs into ``config.out``.

    ``models`` may hold preloaded ``calibration`` (CalibrationFile), ``recognition``, ``pick``, ``place``.
    ``fence_probe(cell)`` (tests) is called inside the fence once the build starts.
    """
    from lfd.control.motion import move_to_joints, wait
    from lfd.io.calibration_file import load_calibration
    from lfd.learn.seds import SEDSModel
    from lfd.tasks.katana.recognition import load_recognition
    from lfd.tasks.katana.setup import katana_cell

    cfg = config.validate()
    models = dict(models or {})
    cal = models.get("calibration") or load_calibration(cfg.calibration)
    rec = models.get("recognition") or load_recognition(cfg.pca)
    pick = models.get("pick") if "pick" in models else (SEDSModel.load(cfg.pick_model) if cfg.use_ds else None)
    place = models.get("place") if "place" in models else (SEDSModel.load(cfg.place_model) if cfg.use_ds else None)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    setup = katana_cell(with_unknown_block=UNKNOWN_BLOCK in cfg.objects)
    cell = setup.cell
    out = Path(cfg.out)
    rec_video = None
    if cfg.video:
        out.mkdir(parents=True, exist_ok=True)
        rec_video = StreamingVideo(cell, out / "video.mp4")
    builder = TowerBuilder(setup, cfg, cal, rec, pick, place, observer=rec_video, progress=progress)
    builder.background = builder.overhead()  # the empty table, arm home (the practical's bknd)
    layout = scatter(cell, cfg.objects, cfg.seed)
    cell.forward()
    over_before = builder.overhead()
    t0 = cell.time
    failure, reason = "", ""
    plan_dict: dict[str, Any] = {}
    with cell.ground_truth_fence():
        if fence_probe is not None:
            fence_probe(cell)
        try:
            plan, _ = builder.run()
            plan_dict = plan.to_dict()
        except BuildFailure as exc:
            failure, reason = exc.cls, exc.reason
            builder.log.add("failure", cell.time, failure=failure, reason=reason)
        try:
            builder.go_home()
        except BuildFailure:
            move_to_joints(builder.arm, np.asarray(builder.arm.spec.home), speed_scale=0.6, observer=rec_video,
                           check_collisions=False)
        sim_build = cell.time - t0
        names = list(layout)
        before = _truth(cell, names)
        wait(builder.arm, cfg.wait_s, observer=rec_video)
        after = _truth(cell, names)
    score = score_tower(before, after, builder.spot, cfg.moved_tol)
    if not plan_dict and builder.log.events:
        plan_dict = next((e for e in builder.log.events if e["kind"] == "plan"), {})
    planned = len(plan_dict.get("order", []))
    stacked = len(score["stacked"])
    if not failure and (not score["stood"] or stacked < planned):
        failure, reason = FAIL_COLLAPSE, (f"{stacked} of {planned} blocks on the tower after the wait; largest move "
                                          f"{score['max_moved_m'] * 1000:.1f} mm")
    recognised, correct = _match_recognition(layout, builder.first_estimates)
    if not failure and correct < len(layout):
        failure, reason = FAIL_RECOGNITION, f"recognised {recognised}"
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    files: dict[str, str] = {}
    if cfg.write_files:
        from lfd.viz.video import save_png

        out.mkdir(parents=True, exist_ok=True)
        files["overhead_before"] = str(save_png(out / "overhead_before.png", over_before))
        files["overhead_after"] = str(save_png(out / "overhead_after.png", builder.overhead()))
        files["tower_front"] = str(save_png(out / "tower_front.png", cell.render_rgb("front", 640, 480)))
        from lfd.io.metrics import write_metrics

        files["plan"] = str(write_metrics(out / "plan.json", plan_dict))
        files["log"] = str(write_metrics(out / "log.json", {"events": builder.log.events, "layout_truth": {
            n: {"position": p, "yaw": y} for n, (p, y) in layout.items()}}))
        if rec_video is not None:
            files["video"] = str(rec_video.close())
    cell.close()
    res = TowerResult(cfg.seed, cfg.strategy, tuple(cfg.objects), plan_dict, stacked, planned, score["height_m"],
                      score["stood"], score["max_moved_m"], sim_build + cfg.wait_s, wall, cpu, failure, reason,
                      recognised, correct, len([e for e in builder.log.events if e["kind"] == "detection"]),
                      builder.grasp_attempts, builder.replans, files)
    if cfg.write_files:
        from lfd.io.metrics import write_metrics

        files["metrics"] = str(write_metrics(out / "metrics.json", res.metrics()))
    return res


__all__ = [
    "FAILURE_CLASSES",
    "BuildLog",
    "Estimate",
    "TowerBuilder",
    "TowerConfig",
    "TowerResult",
    "apparent_size_xy",
    "block_geometry",
    "build_tower",
    "scatter",
    "score_tower",
    "yaw_period",
]
