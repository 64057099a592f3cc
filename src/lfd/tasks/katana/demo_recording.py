"""Kinesthetic teaching in simulation: record pick and place demonstrations by back-driving an arm.

One demonstration (the practical's section 3.2.1):

1. the cell is reset and the arm moves (position servos, joint-space minimum-jerk) to an initial
   posture drawn at random around the task's target;
2. its motors go "off" (:func:`~lfd.tasks.katana.teaching_hand.motors_off`: no servo torque; joint damping,
   friction and the MJCF's gravity compensation still act, as on the Katana whose firmware keeps the
   arm floating);
3. the simulated teacher's hand (:class:`~lfd.tasks.katana.teaching_hand.TeacherHand`) pulls the tool along a
   human-like path to the target and holds it there until the arm is at rest;
4. joints, tool position and orientation are recorded at 100 Hz (every control period).

Positions and orientations are recorded in the **arm's base frame** (``frame`` = the base body's
name, e.g. ``katana_base``): what the real Katana reports. Files follow the project's demonstration
schema ``lfd.demos/1`` (root attrs ``lfd_schema``, ``task``, ``frame``, ``units``; groups ``demo_000``...
with ``t``, ``pos``, ``vel``, ``joints``, ``quat`` and the attr ``target``). Each demonstration is
written as soon as it is finished (the whole file is rewritten to a temporary file and renamed, so a
crash never leaves a half-written file); re-running the same command resumes after the last one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from lfd.control.motion import move_to_joints, wait
from lfd.errors import DataFileError, InvalidInputError, MotionError, UnreachableError
from lfd.io.demos import Demo, write_demos
from lfd.robots.arm import Arm
from lfd.robots.ik import IKSolver
from lfd.robots.spec import ArmSpec
from lfd.sim.base_frame import base_to_world
from lfd.sim.cell import Cell
from lfd.sim.transforms import matrix_to_quat
from lfd.tasks.katana.setup import park_blocks
from lfd.tasks.katana.teaching_hand import HandGains, TeacherHand, Tremor, make_hand_path, motors_off
from lfd.validation import check_array, check_choice

TASKS = ("pick", "place")


@dataclass(frozen=True)
class TeachingSetup:
    """Where and how a task is demonstrated. Boxes are in the arm's **base frame** [m].

    Attributes:
        task: ``pick`` or ``place``.
        target_low, target_high: box the target (tool position at the end) is drawn from.
        start_low, start_high: box of the initial tool position, relative to the target (or in the
            base frame if not ``start_relative``).
        min_distance: the initial tool position is at least this far from the target [m].
        park_xy: world (x, y) [m] where the cell's free objects are put, out of the way, before each
            demonstration (scene set-up; in order of ``Cell.object_names``).
        point_down: the initial posture points the approach axis down and the hand's wrist spring
            keeps it so (False for arms that cannot, e.g. the 3-joint test arm).
        gains: the hand's impedance.
        tremor_rms_m: RMS of the hand tremor per axis [m].
        mean_speed: range of the hand's mean speed [m/s].
        hold_min_s, hold_max_s: after the path ends, recording goes on at least ``hold_min_s`` and at
            most ``hold_max_s`` [s], stopping once the tool is slower than ``rest_speed`` [m/s].
        control_dt: recording / control period [s] (100 Hz).
    """

    task: str
    target_low: tuple[float, float, float]
    target_high: tuple[float, float, float]
    start_low: tuple[float, float, float]
    start_high: tuple[float, float, float]
    point_down: bool = True
    gains: HandGains = field(default_factory=HandGains)
    tremor_rms_m: float = 0.0008
    mean_speed: tuple[float, float] = (0.06, 0.10)
    hold_min_s: float = 0.5
    hold_max_s: float = 2.0
    rest_speed: float = 0.003
    control_dt: float = 0.01
    start_relative: bool = True
    min_distance: float = 0.05
    park_xy: tuple[tuple[float, float], ...] = ()


def katana_teaching_setup(task: str) -> TeachingSetup:
    """The Katana's pick and place set-ups, in the Katana base frame (the table top is the plane
    z = -0.12 of that frame: the base sits on a 12 cm pedestal), inside the region where the gripper
    can point straight down (radius about 0.16-0.30 m from the base axis).

    - pick: the grasp point of a block on the table (tool 2-3 cm above the table top); the initial
      posture 8-14 cm higher and up to 8 cm to the side, gripper down.
    - place: from a grasp point on the table to a spot 0-7 cm above the table (on a tower), at least
      8 cm away; the gripper closed as if holding the block.
    """
    # the toy blocks wait at the far edge of the table, out of reach (> 0.55 m from the base)
    park = ((0.33, -0.32), (0.33, -0.16), (0.33, 0.0), (0.33, 0.16), (0.33, 0.32))
    if check_choice(task, TASKS, "task") == "pick":
        return TeachingSetup("pick", target_low=(0.17, -0.10, -0.098), target_high=(0.25, 0.10, -0.09),
                             start_low=(-0.04, -0.08, 0.08), start_high=(0.03, 0.08, 0.14), park_xy=park)
    return TeachingSetup("place", target_low=(0.17, -0.10, -0.095), target_high=(0.25, 0.10, -0.03),
                         start_low=(0.17, -0.12, -0.098), start_high=(0.25, 0.12, -0.09),
                         start_relative=False, min_distance=0.08, park_xy=park)


@dataclass(frozen=True)
class Demonstration:
    """One recorded demonstration, in the arm's base frame.

    Attributes:
        t: time since the motors went off (T,) [s], 100 Hz.
        pos: tool position (T, 3) [m]; vel: its finite-difference velocity (T, 3) [m/s].
        joints: joint angles (T, dof) [rad]; quat: tool orientation (T, 4) (w, x, y, z).
        target: the taught target (3,) [m]; hand: the hand's intended path (T, 3) [m].
        task, frame: task name and frame name.
    """

    t: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    joints: np.ndarray
    quat: np.ndarray
    target: np.ndarray
    hand: np.ndarray
    task: str
    frame: str

    @property
    def final_error_m(self) -> float:
        """Distance of the last recorded tool position from the target [m]."""
        return float(np.linalg.norm(self.pos[-1] - self.target))


# ------------------------------------------------------------------ initial postures
def sample_initial_posture(cell: Cell, spec: ArmSpec, ik: IKSolver, setup: TeachingSetup, rng: np.random.Generator,
                           target_base: npt.ArrayLike | None = None,
                           tries: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A random reachable initial posture drawn as in the demonstrations: the setup's start box (relative
    to the target or absolute), at least ``min_distance`` from the target, gripper down if ``point_down``.

    Without ``target_base`` the target is drawn too (from the setup's target box, before the start, and
    must be reachable the same way: a demonstration); with it the target is fixed [m, base frame] (a DS
    run). ``tries`` draws at most (default 30 with a drawn target, 40 with a fixed one).

    Returns:
        (target (3,) [m, base frame], joints (dof,) [rad]).

    Raises:
        MotionError: no target/posture pair found (drawn target).
        UnreachableError: no posture found for the fixed target.
    """
    fixed = None if target_base is None else check_array(target_base, "target", (3,))
    n_tries = tries if tries is not None else (30 if fixed is None else 40)
    down = np.array([0.0, 0.0, -1.0])
    for _ in range(n_tries):
        target = rng.uniform(setup.target_low, setup.target_high) if fixed is None else fixed
        start = rng.uniform(setup.start_low, setup.start_high)
        if setup.start_relative:
            start = start + target
        if np.linalg.norm(start - target) < setup.min_distance:
            continue
        # a drawn target must be reachable the way the task ends (top-down for pointing arms)
        for p in ((start,) if fixed is not None else (target, start)):
            res = ik.solve(base_to_world(cell, spec.base_body, p), axis=down if setup.point_down else None,
                           restarts=3)
            if not res.success:
                break
        else:
            return target, res.q
    if fixed is not None:
        raise UnreachableError(f"no reachable initial posture found for target {np.round(fixed, 3).tolist()}")
    raise MotionError(f"no reachable initial posture/target found for '{setup.task}' in {n_tries} draws; "
                      "check the set-up's boxes against the arm's reach")


def record_demonstration(cell: Cell, spec: ArmSpec, setup: TeachingSetup, rng: np.random.Generator,
                         ik: IKSolver | None = None) -> Demonstration:
    """Move to a random initial posture, switch the motors off and let the teacher's hand back-drive
    the arm to a random target; returns the 100 Hz recording (base frame)."""
    arm = Arm(cell, spec)
    ik = ik or IKSolver(cell, spec)
    for _attempt in range(5):
        cell.reset()
        park_blocks(cell, at_xy=setup.park_xy)
        target_base, q_start = sample_initial_posture(cell, spec, ik, setup, rng)
        if spec.gripper_actuator:  # pick: open to grasp; place: closed as if holding the block
            arm.set_gripper(spec.gripper_open if setup.task == "pick" else spec.gripper_closed)
        res = move_to_joints(arm, q_start, speed_scale=0.5)
        if res.success:
            break
    else:
        raise MotionError(f"could not reach an initial posture: {res.reason}")
    wait(arm, 0.3)
    target_w = base_to_world(cell, spec.base_body, target_base)
    up = np.array([0.0, 0.0, 1.0])
    b_pos, b_rot = arm.base2world()
    arm.forward()
    p0 = arm.tool_pose()[0]
    path = make_hand_path(p0, target_w, setup.task, rng, mean_speed=setup.mean_speed, up=up)
    tremor = Tremor.random(rng, setup.tremor_rms_m) if setup.tremor_rms_m > 0 else None
    hand = TeacherHand(arm, path, tremor, setup.gains, down=(0.0, 0.0, -1.0) if setup.point_down else None)
    n_sub = max(1, int(round(setup.control_dt / cell.timestep)))
    dt = cell.timestep
    ts, ps, qs, quats, hs = [], [], [], [], []

    def record(t: float) -> None:
        arm.refresh_kinematics()  # poses of the current joints (after a step they lag one step)
        tool_pos, tool_rot = arm.tool_pose()
        ts.append(t)
        ps.append((tool_pos - b_pos) @ b_rot)
        quats.append(matrix_to_quat(b_rot.T @ tool_rot))
        qs.append(arm.q)
        hs.append((path.position(t) - b_pos) @ b_rot)

    with motors_off(arm):
        record(0.0)
        k = 0
        t_end_max = path.duration_s + setup.hold_max_s
        while True:
            for i in range(n_sub):
                hand.step(k * setup.control_dt + i * dt)
            k += 1
            t = k * setup.control_dt
            record(t)
            speed = float(np.linalg.norm(ps[-1] - ps[-2])) / setup.control_dt
            if t >= path.duration_s + setup.hold_min_s and speed < setup.rest_speed:
                break
            if t >= t_end_max:
                break
    t_arr = np.asarray(ts)
    pos = np.asarray(ps)
    vel = np.gradient(pos, t_arr, axis=0)
    return Demonstration(t=t_arr, pos=pos, vel=vel, joints=np.asarray(qs), quat=np.asarray(quats),
                         target=np.asarray(target_base, dtype=float), hand=np.asarray(hs), task=setup.task,
                         frame=spec.base_body)


# ------------------------------------------------------------------ files
def write_demo_file(path: str | Path, demos: list[Demonstration], attrs: dict[str, object] | None = None) -> Path:
    """Write ``demos`` in the ``lfd.demos/1`` schema (:func:`lfd.io.demos.write_demos`, atomically), each
    with its ``hand`` path as an extra dataset."""
    if not demos:
        raise InvalidInputError("no demonstrations to write")
    return write_demos(path, [Demo(d.t, d.pos, d.vel, d.target, joints=d.joints, quat=d.quat) for d in demos],
                       task=demos[0].task, frame=demos[0].frame, attrs=attrs, extra=[{"hand": d.hand} for d in demos])


def read_demo_file(path: str | Path) -> tuple[list[Demonstration], dict[str, object]]:
    """Read a file written by :func:`write_demo_file` (any ``lfd.demos/1`` file; through :func:`lfd.io.demos.read_h5`):
    the demonstrations with their joints, orientations and hand paths, and the file's root attributes."""
    from lfd.io.demos import read_h5

    f = read_h5(path, extra=("hand",), require_target=True)
    task, frame = str(f.attrs.get("task", "")), str(f.attrs.get("frame", ""))
    demos = [Demonstration(t=d.t, pos=d.pos, vel=d.vel,
                           joints=d.joints if d.joints is not None else np.zeros((len(d.t), 0)),
                           quat=d.quat if d.quat is not None else np.tile([1.0, 0, 0, 0], (len(d.t), 1)),
                           target=d.target, hand=e.get("hand", d.pos), task=task, frame=frame)
             for d, e in zip(f.demos, f.extra, strict=True)]
    return demos, f.attrs


@dataclass(frozen=True)
class CollectResult:
    """Outcome of :func:`collect_demos`: the file, every demonstration in it, how many were new."""

    path: Path
    demos: list[Demonstration]
    new: int
    resumed: int


def demo_rng(seed: int, index: int) -> np.random.Generator:
    """The random stream of demonstration ``index``: independent of the others, so a resumed run
    records exactly what an uninterrupted one would."""
    return np.random.default_rng([int(seed), int(index)])


def collect_demos(cell: Cell, spec: ArmSpec, setup: TeachingSetup, n: int, path: str | Path, *, seed: int = 0,
                  overwrite: bool = False,
                  on_demo: Callable[[int, Demonstration], None] | None = None) -> CollectResult:
    """Record ``n`` demonstrations into ``path``, resuming a partial file from an earlier run.

    Raises:
        DataFileError: ``path`` holds demonstrations of another task, arm or seed (use ``overwrite``).
    """
    if n < 1:
        raise InvalidInputError(f"n: expected an integer >= 1, got {n}")
    path = Path(path)
    demos: list[Demonstration] = []
    attrs = {"lfd_seed": int(seed), "arm": spec.name, "generator": "lfd.tasks.teaching (simulated teacher)"}
    if path.exists() and not overwrite:
        old, old_attrs = read_demo_file(path)
        mismatch = [k for k in ("lfd_seed", "arm") if old_attrs.get(k) != attrs[k]]
        if old_attrs.get("task") != setup.task:
            mismatch.append("task")
        if mismatch:
            raise DataFileError(
                f"{path} holds demonstrations with another {', '.join(mismatch)} "
                f"(task={old_attrs.get('task')!r}, seed={old_attrs.get('lfd_seed')!r}, arm={old_attrs.get('arm')!r}; "
                f"this run: task={setup.task!r}, seed={int(seed)}, arm={spec.name!r}); to resume it, rerun with its "
                "settings, else pass --overwrite or another --out")
        demos = old[:n]
    resumed = len(demos)
    ik = IKSolver(cell, spec)
    for i in range(resumed, n):
        demo = record_demonstration(cell, spec, setup, demo_rng(seed, i), ik=ik)
        demos.append(demo)
        write_demo_file(path, demos, attrs)
        if on_demo is not None:
            on_demo(i, demo)
    if resumed >= n and resumed > 0:
        write_demo_file(path, demos, attrs)  # a file asked for fewer demos than it holds is trimmed
    return CollectResult(path, demos, n - resumed, resumed)


__all__ = [
    "TASKS",
    "CollectResult",
    "Demonstration",
    "TeachingSetup",
    "collect_demos",
    "demo_rng",
    "katana_teaching_setup",
    "read_demo_file",
    "record_demonstration",
    "sample_initial_posture",
    "write_demo_file",
]
