"""The study's push primitive (section 3.3.2): approach behind the object, push through it, retreat.

Given the object at (X, Y, Z) [m, world], a direction ``theta`` [rad] and a distance D:

1. **Approach** to the pre-push pose (X - a cos theta, Y - a sin theta, Z) with the study's tool
   orientation (roll pi, pitch pi/4, yaw theta), a = 0.10 m behind the object. The study kept a
   5 cm dome around the object out of the approach planning; here the arm first makes a joint move
   to a point ``safe_height`` above the pre-push point (the sampled tool path of that move is
   checked against the dome and the height raised if it enters it), then descends straight down.
2. **Push**: a straight tool line through the object to (X + D cos theta, Y + D sin theta, Z). A negative
   D (down to :data:`~lfd.learn.push_effect.MIN_PUSH_DISTANCE`) stops the tool before the object's centre:
   a short, corrective push that moves the object by less than its radius.
3. **Retreat**: straight up by ``safe_height``.

Everything is planned before anything moves (:func:`plan_push`, inspectable on its own); a push
whose approach or line cannot be planned is *skipped* with its reason and the arm does not move.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from lfd.control.motion import (
    CartesianPlan,
    MotionResult,
    Observer,
    follow_joint_path,
    joint_waypoints,
    plan_straight,
    wait,
)
from lfd.errors import InvalidInputError
from lfd.learn.push_effect import MIN_PUSH_DISTANCE
from lfd.robots.arm import Arm
from lfd.robots.ik import IKSolver
from lfd.robots.ur10 import UR10ClosedForm
from lfd.tasks.ur10.push_closed_form import closed_form_for, closed_form_line, closed_form_pose, verified_pose
from lfd.tasks.ur10.push_geometry import push_rotation
from lfd.validation import check_array, check_choice

#: Skip reasons (the keys of the "skipped by reason" summary).
SKIP_APPROACH_IK = "approach_ik"
SKIP_APPROACH_DOME = "approach_dome"
SKIP_DESCENT = "descent_line"
SKIP_PUSH_LINE = "push_line"
SKIP_RETREAT = "retreat_line"
SKIP_APPROACH_COLLISION = "approach_collision"
SKIP_NOT_FOUND = "object_not_found"
SKIP_REASONS = (SKIP_APPROACH_IK, SKIP_APPROACH_DOME, SKIP_DESCENT, SKIP_PUSH_LINE, SKIP_RETREAT,
                SKIP_APPROACH_COLLISION, SKIP_NOT_FOUND)
#: Failures of the pre-push pose or the approach: they do not depend on the push length.
LENGTH_INDEPENDENT_SKIPS = (SKIP_APPROACH_IK, SKIP_APPROACH_DOME, SKIP_DESCENT)
#: How :func:`plan_push` solves poses: ``auto`` (closed form when the arm is the UR-10, else
#: iterative), ``closed_form`` (required), ``iterative`` (mink at every waypoint, the earlier method).
IK_METHODS = ("auto", "closed_form", "iterative")
#: shortest push line [m] from the pre-push point (a shorter one does not reach speed before contact)
MIN_PUSH_LINE = 0.02


@dataclass(frozen=True)
class PushCommand:
    """A push as the study commanded it.

    Attributes:
        position: object position (3,) [m, world] (the push height is its z).
        theta: push direction [rad] about the world z axis.
        distance: how far past the object's centre the tool goes [m] (the study: 0.10); negative: the tool
            stops that far before the centre (>= ``MIN_PUSH_DISTANCE``, and the line stays >= 2 cm long).
        approach_offset: pre-push distance behind the object [m] (the study: 0.10).
        safe_height: approach/retreat height above the push line [m].
        dome_radius: radius of the keep-out dome around the object during the approach [m].
        speed: peak tool speed of the push line [m/s].
    """

    position: np.ndarray
    theta: float
    distance: float = 0.10
    approach_offset: float = 0.10
    safe_height: float = 0.15
    dome_radius: float = 0.05
    speed: float = 0.10

    @property
    def direction(self) -> np.ndarray:
        """Unit push direction (3,) in the world xy plane."""
        return np.array([np.cos(self.theta), np.sin(self.theta), 0.0])

    @property
    def start(self) -> np.ndarray:
        """Pre-push tool position (3,) [m, world]."""
        return self.position - self.approach_offset * self.direction

    @property
    def end(self) -> np.ndarray:
        """End of the push line (3,) [m, world]."""
        return self.position + self.distance * self.direction

    @property
    def rotation(self) -> np.ndarray:
        return push_rotation(self.theta)


@dataclass(frozen=True)
class PushPlan:
    """Joint paths of a whole push, solved before moving.

    ``q_above`` is the joint target above the pre-push point; ``descent``, ``push`` and ``retreat``
    are straight tool lines. ``reason`` is one of :data:`SKIP_REASONS` when ``success`` is false,
    with ``detail`` saying more.
    """

    success: bool
    command: PushCommand
    q_above: np.ndarray | None = None
    approach_path: np.ndarray | None = None
    descent: CartesianPlan | None = None
    push: CartesianPlan | None = None
    retreat: CartesianPlan | None = None
    reason: str = ""
    detail: str = ""


@dataclass(frozen=True)
class PushResult:
    """Outcome of :func:`execute_push`.

    Attributes:
        executed: the push line was run (fully or until a collision).
        skipped: nothing was pushed: planning failed, or the approach collided; ``reason`` says why.
        reason: a skip reason from :data:`SKIP_REASONS`, or ``"push_collision"`` if the push line
            was stopped by an arm/obstacle contact, else empty.
        detail: the planner's or motion's own message.
        push_start_time, push_end_time: simulated times [s] of the push line.
        tool_error_m: tool position error at the end of the push line [m] (NaN if not executed).
        push_motion: the push line's :class:`MotionResult`.
    """

    executed: bool
    skipped: bool
    reason: str = ""
    detail: str = ""
    push_start_time: float = float("nan")
    push_end_time: float = float("nan")
    tool_error_m: float = float("nan")
    push_motion: MotionResult | None = None


def _dome_clearance(ik: IKSolver, path: np.ndarray, center: np.ndarray, samples: int = 25) -> float:
    """Smallest distance [m] of the sampled tool path to the dome centre (object position)."""
    idx = np.unique(np.linspace(0, len(path) - 1, min(samples, len(path))).astype(int))
    return float(min(np.linalg.norm(ik.fk(path[i])[0] - center) for i in idx))


def check_push_distance(command: PushCommand) -> float:
    """The command's push length [m] if it is finite, >= :data:`MIN_PUSH_DISTANCE` and leaves a push line of
    at least 2 cm from the pre-push point; else :class:`~lfd.errors.InvalidInputError`."""
    d = float(command.distance)
    if not np.isfinite(d) or d < MIN_PUSH_DISTANCE - 1e-12 or command.approach_offset + d < MIN_PUSH_LINE - 1e-12:
        raise InvalidInputError(f"distance: expected a push length >= {MIN_PUSH_DISTANCE} m past the object's "
                                f"centre with a push line >= {MIN_PUSH_LINE} m from {command.approach_offset} m "
                                f"behind it, got {command.distance}")
    return d


def plan_push(arm: Arm, ik: IKSolver, command: PushCommand, *, q_start: np.ndarray | None = None,
              seeds: list[np.ndarray] | None = None, speed_scale: float = 0.5,
              control_dt: float = 0.01, method: str = "auto") -> PushPlan:
    """Plan the whole push from the arm's joints ``q_start`` (default: its current set-points).

    ``seeds``: IK initial guesses for the point above the pre-push pose, tried in order (default:
    ``q_start`` then the spec's ``ik_seed``); the first one whose approach, descent, push and
    retreat can all be planned wins, otherwise the first failure's reason is returned.

    ``method`` (:data:`IK_METHODS`): for the UR-10 the poses are solved in closed form by default:
    the pre-push pose takes the closed-form solution nearest the seed (weighted joint distance), and
    every straight line stays on that solution's shoulder/elbow/wrist branch, all waypoints of a
    line solved at once; each joint vector is verified by forward kinematics and refined by mink
    only if it misses the solver's tolerances. ``iterative`` solves every waypoint with mink.
    """
    check_push_distance(command)
    check_choice(method, IK_METHODS, "IK method", plural="methods")
    q0 = arm.command if q_start is None else check_array(q_start, "q_start", (arm.spec.dof,))
    candidates = list(seeds) if seeds is not None else [q0, np.asarray(arm.spec.ik_seed, dtype=float)]
    cf = None if method == "iterative" else closed_form_for(ik)
    if method == "closed_form" and cf is None:
        raise ValueError(f"no closed-form IK for arm '{arm.spec.name}'")
    first_fail: PushPlan | None = None
    tried: list[np.ndarray] = []
    for seed in candidates:
        seed = np.asarray(seed, dtype=float)
        if cf is None:
            plan = _plan_from_seed(arm, ik, command, q0, seed, speed_scale, control_dt)
        else:
            low = closed_form_pose(cf, ik, command.start, command.rotation, seed)
            if low is not None and any(np.array_equal(low, q) for q in tried):
                continue  # another seed chose the same solution: it fails the same way
            plan = _plan_closed_form(cf, arm, ik, command, q0, low, speed_scale, control_dt)
            if low is not None:
                tried.append(low)
        if plan.success:
            return plan
        if first_fail is None or (first_fail.reason == SKIP_APPROACH_IK and plan.reason != SKIP_APPROACH_IK):
            first_fail = plan
    assert first_fail is not None
    return first_fail


def _plan_closed_form(cf: UR10ClosedForm, arm: Arm, ik: IKSolver, command: PushCommand, q0: np.ndarray,
                      low_q: np.ndarray | None, speed_scale: float, control_dt: float) -> PushPlan:
    """:func:`_plan_from_seed` with closed-form poses and lines (same steps, checks and reasons)."""
    rot = command.rotation
    low = None if low_q is None else verified_pose(ik, low_q, command.start, rot)
    if low is None:
        return PushPlan(False, command, reason=SKIP_APPROACH_IK,
                        detail=f"target unreachable for {arm.spec.name}: no closed-form solution within the joint "
                               f"limits at {np.round(command.start, 4).tolist()}")
    return _plan_lines(arm, ik, command, q0, low, speed_scale, control_dt,
                       lambda target, speed, q_from: closed_form_line(cf, arm, ik, target, rot, speed, control_dt,
                                                                       q_from))


def _plan_lines(arm: Arm, ik: IKSolver, command: PushCommand, q0: np.ndarray, low_q: np.ndarray,
                speed_scale: float, control_dt: float,
                line: Callable[[np.ndarray, float, np.ndarray], CartesianPlan]) -> PushPlan:
    """Descent (planned upward from the low pose ``low_q``), dome check, push and retreat lines;
    ``line(target, speed, q_from)`` plans one straight tool line at the push orientation."""
    detail = ""
    for extra in (0.0, 0.10, 0.20):  # raise the approach point if the joint move enters the dome
        above = command.start + np.array([0.0, 0.0, command.safe_height + extra])
        up = line(above, 0.15, low_q)
        if not up.success:
            return PushPlan(False, command, reason=SKIP_DESCENT, detail=up.reason)
        q_above = up.q_path[-1]
        path = joint_waypoints(arm, q0, q_above, speed_scale, control_dt)
        clearance = _dome_clearance(ik, path, command.position)
        if clearance > command.dome_radius:
            break
        detail = f"approach passes {clearance * 1000:.0f} mm from the object (dome {command.dome_radius} m)"
    else:
        return PushPlan(False, command, reason=SKIP_APPROACH_DOME, detail=detail)
    down_q = np.vstack([up.q_path[::-1][1:], low_q[None, :]])
    descent = CartesianPlan(True, down_q, up.positions[::-1])
    push = line(command.end, command.speed, low_q)
    if not push.success:
        return PushPlan(False, command, q_above, path, descent, reason=SKIP_PUSH_LINE, detail=push.reason)
    top = command.end + np.array([0.0, 0.0, command.safe_height])
    retreat = line(top, 0.3, push.q_path[-1])
    if not retreat.success:
        return PushPlan(False, command, q_above, path, descent, push, reason=SKIP_RETREAT, detail=retreat.reason)
    return PushPlan(True, command, q_above, path, descent, push, retreat)


def _plan_from_seed(arm: Arm, ik: IKSolver, command: PushCommand, q0: np.ndarray, seed: np.ndarray,
                    speed_scale: float, control_dt: float) -> PushPlan:
    """One planning attempt. The low pre-push pose is the hard one (45 deg tool near the table), so
    it is solved first; the descent is planned upward from it and reversed."""
    rot = command.rotation
    low = ik.solve(command.start, rot, q0=seed, restarts=0)
    if not low.success:
        return PushPlan(False, command, reason=SKIP_APPROACH_IK, detail=low.reason)
    return _plan_lines(arm, ik, command, q0, low.q, speed_scale, control_dt,
                       lambda target, speed, q_from: plan_straight(arm, ik, target, rot, speed=speed,
                                                                   control_dt=control_dt, q_start=q_from))


def execute_push(arm: Arm, plan: PushPlan, *, control_dt: float = 0.01, observer: Observer | None = None,
                 on_phase: Callable[[str], None] | None = None, settle_s: float = 0.3) -> PushResult:
    """Run a successful :class:`PushPlan` on the arm's servos.

    ``on_phase(name)`` is called at the start of each phase: ``"approach"``, ``"push"``,
    ``"retreat"``, ``"done"`` (recording can start at ``"push"``, as the study's rosbags did).
    Contacts between the arm and its obstacles stop the motion: during the approach the push
    counts as skipped (``approach_collision``), during the push it is executed with reason
    ``push_collision``.
    """
    if not plan.success:
        return PushResult(False, True, plan.reason, plan.detail)
    assert plan.approach_path is not None and plan.descent and plan.push and plan.retreat

    def phase(name: str) -> None:
        if on_phase is not None:
            on_phase(name)

    cell = arm.cell
    phase("approach")
    for path in (plan.approach_path, plan.descent.q_path):
        hits, why = follow_joint_path(arm, path, control_dt=control_dt, observer=observer)
        if hits:
            phase("done")
            return PushResult(False, True, SKIP_APPROACH_COLLISION, why)
    wait(arm, settle_s, control_dt=control_dt, observer=observer)
    phase("push")
    t0 = cell.time
    hits, why = follow_joint_path(arm, plan.push.q_path, control_dt=control_dt, observer=observer)
    t1 = cell.time
    err = float(np.linalg.norm(arm.tool_pose()[0] - plan.command.end))
    motion = MotionResult(not hits, t1 - t0, err, hits, f"collision: {why}" if hits else "")
    if hits:
        phase("done")
        return PushResult(True, False, "push_collision", why, t0, t1, err, motion)
    phase("retreat")
    follow_joint_path(arm, plan.retreat.q_path, control_dt=control_dt, observer=observer,
                      check_collisions=False)
    phase("done")
    return PushResult(True, False, "", "", t0, t1, err, motion)


def push(arm: Arm, ik: IKSolver, position: np.ndarray, theta: float, distance: float = 0.10, *,
         observer: Observer | None = None, on_phase: Callable[[str], None] | None = None,
         **command_kwargs: float) -> PushResult:
    """Plan and run the study's push of an object at ``position`` (3,) [m, world] along ``theta``."""
    cmd = PushCommand(check_array(position, "position", (3,)), float(theta), float(distance),
                      **command_kwargs)
    return execute_push(arm, plan_push(arm, ik, cmd), observer=observer, on_phase=on_phase)


__all__ = [
    "IK_METHODS",
    "LENGTH_INDEPENDENT_SKIPS",
    "SKIP_REASONS",
    "PushCommand",
    "PushPlan",
    "PushResult",
    "execute_push",
    "plan_push",
    "push",
]
