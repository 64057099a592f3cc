"""Motion primitives executed by the arm's position servos in simulation.

Every primitive advances the physics of the arm's cell, feeding servo set-points once per control
period (``control_dt``, default 10 ms), and calls an optional ``observer(cell)`` after each control
step (for recording at 100 Hz or grabbing video frames). Speeds are limited: joint moves by the arm's
``max_velocity`` [rad/s] (scaled), Cartesian moves by a tool speed [m/s]. Contacts between the arm and
its obstacle bodies (table, pedestal, cell frame) abort the motion and are reported.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
import numpy.typing as npt

from lfd.robots.arm import Arm
from lfd.robots.ik import IKSolver
from lfd.sim.cell import Cell
from lfd.sim.transforms import matrix_to_quat, quat_to_matrix, rotation_angle
from lfd.validation import check_array, check_positive

Observer = Callable[[Cell], None]


@dataclass(frozen=True)
class MotionResult:
    """Outcome of a motion primitive.

    Attributes:
        success: reached the goal without collision.
        duration_s: simulated time spent [s].
        final_error: joint error [rad] (joint moves) or tool position error [m] (Cartesian moves).
        collisions: number of control steps with an arm/obstacle contact.
        reason: empty on success, else why it failed or was refused.
    """

    success: bool
    duration_s: float
    final_error: float
    collisions: int = 0
    reason: str = ""


def min_jerk(s: np.ndarray) -> np.ndarray:
    """Minimum-jerk time scaling of normalised time ``s`` in [0, 1] (zero velocity/acceleration at ends)."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


#: Peak speed of the minimum-jerk profile relative to the average speed.
MIN_JERK_PEAK = 1.875


def _substeps(cell: Cell, control_dt: float) -> int:
    return max(1, int(round(control_dt / cell.timestep)))


def _contact_names(arm: Arm, contacts: list[tuple[int, int, float]]) -> str:
    m = arm.cell.model
    g1, g2, depth = contacts[0]
    b1 = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g1])
    b2 = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g2])
    return f"{b1} touched {b2} ({depth * 1000:.1f} mm)"


def follow_joint_path(
    arm: Arm,
    path: np.ndarray,
    *,
    control_dt: float = 0.01,
    observer: Observer | None = None,
    check_collisions: bool = True,
) -> tuple[int, str]:
    """Send each row of ``path`` (n, dof) [rad] as set-points for one control period.

    Returns (number of colliding control steps, reason); stops at the first collision when
    ``check_collisions`` (holding the measured pose).
    """
    cell = arm.cell
    n_sub = _substeps(cell, control_dt)
    for q in path:
        arm.set_command(q)
        cell.step(n_sub)
        if observer is not None:
            observer(cell)
        if check_collisions and arm.obstacle_geoms:
            contacts = arm.arm_contacts()
            if contacts:
                arm.set_command(arm.q)
                return 1, _contact_names(arm, contacts)
    return 0, ""


def wait(arm: Arm, seconds: float, *, control_dt: float = 0.01, observer: Observer | None = None) -> None:
    """Hold the current set-points for ``seconds`` [s] of simulated time."""
    n = int(round(seconds / control_dt))
    follow_joint_path(arm, np.repeat(arm.command[None, :], n, axis=0), control_dt=control_dt,
                      observer=observer, check_collisions=False)


def actuate_gripper(arm: Arm, value: float, seconds: float = 0.5, *, control_dt: float = 0.01,
                    observer: Observer | None = None) -> None:
    """Move the gripper servo to ``value`` and let it act for ``seconds`` [s] while the arm holds."""
    arm.set_gripper(value)
    wait(arm, seconds, control_dt=control_dt, observer=observer)


def move_to_joints(
    arm: Arm,
    q_target: npt.ArrayLike,
    *,
    speed_scale: float = 0.5,
    control_dt: float = 0.01,
    settle_tol: float = 2e-3,
    settle_time: float = 1.0,
    observer: Observer | None = None,
    check_collisions: bool = True,
) -> MotionResult:
    """Move in joint space to ``q_target`` (dof,) [rad] along a minimum-jerk profile.

    Every joint's peak speed stays below ``speed_scale * max_velocity``. After the profile the arm
    gets up to ``settle_time`` [s] to come within ``settle_tol`` [rad] of the target.
    """
    q_target = check_array(q_target, "q_target", (arm.spec.dof,))
    check_positive(speed_scale, "speed_scale")
    if not arm.within_limits(q_target):
        return MotionResult(False, 0.0, float("nan"), 0,
                            f"joint target outside limits: {np.round(q_target, 3).tolist()}")
    t0 = arm.cell.time
    q_start = arm.command
    path = joint_waypoints(arm, q_start, q_target, speed_scale, control_dt)
    collisions, reason = follow_joint_path(arm, path, control_dt=control_dt, observer=observer,
                                           check_collisions=check_collisions)
    if collisions:
        return MotionResult(False, arm.cell.time - t0, float(np.max(np.abs(arm.q - q_target))), collisions,
                            f"collision: {reason}")
    err = float(np.max(np.abs(arm.q - q_target)))
    steps = 0
    while err > settle_tol and steps * control_dt < settle_time:
        follow_joint_path(arm, q_target[None, :], control_dt=control_dt, observer=observer,
                          check_collisions=False)
        err = float(np.max(np.abs(arm.q - q_target)))
        steps += 1
    ok = err <= settle_tol
    return MotionResult(ok, arm.cell.time - t0, err, 0, "" if ok else f"did not settle: error {err:.4f} rad")


def slerp_matrices(rot_a: np.ndarray, rot_b: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Spherical interpolation between two rotations at fractions ``s`` (n,); returns (n, 3, 3)."""
    qa, qb = matrix_to_quat(rot_a), matrix_to_quat(rot_b)
    dot = float(qa @ qb)
    if dot < 0:
        qb, dot = -qb, -dot
    if dot > 0.9995:
        qs = qa[None, :] + s[:, None] * (qb - qa)[None, :]
    else:
        theta = np.arccos(dot)
        qs = (np.sin((1 - s) * theta)[:, None] * qa + np.sin(s * theta)[:, None] * qb) / np.sin(theta)
    return np.stack([quat_to_matrix(q) for q in qs])


@dataclass(frozen=True)
class CartesianPlan:
    """A straight tool line solved by IK: joint set-points (n, dof) [rad] at each control step."""

    success: bool
    q_path: np.ndarray
    positions: np.ndarray
    reason: str = ""


def joint_waypoints(arm: Arm, q_from: np.ndarray, q_to: np.ndarray, speed_scale: float,
                    control_dt: float) -> np.ndarray:
    """The control-step joint set-points (n, dof) [rad] of a minimum-jerk joint move from ``q_from`` to
    ``q_to``, every joint's peak speed at most ``speed_scale`` times its velocity limit; the last is ``q_to``."""
    vmax = arm.max_velocity * speed_scale
    duration = float(np.max(MIN_JERK_PEAK * np.abs(q_to - q_from) / vmax))
    n = max(1, int(np.ceil(duration / control_dt)))
    s = min_jerk(np.arange(1, n + 1) / n)[:, None]
    return q_from + s * (q_to - q_from)


def line_waypoints(p0: np.ndarray, target: np.ndarray, turn: float, speed: float,
                   control_dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The control-step waypoints of a straight tool line from ``p0`` to ``target`` [m] on a minimum-jerk
    profile of peak speed ``speed`` [m/s] (and at most 1 rad/s for a ``turn`` [rad] of the tool): the path
    fractions ``s`` (n,) and positions (n, 3), one per ``control_dt`` [s], the last at the target."""
    length = float(np.linalg.norm(target - p0))
    duration = max(MIN_JERK_PEAK * length / speed, MIN_JERK_PEAK * turn / 1.0, control_dt)
    n = max(1, int(np.ceil(duration / control_dt)))
    s = min_jerk(np.arange(1, n + 1) / n)
    return s, p0 + s[:, None] * (target - p0)


def plan_straight(
    arm: Arm,
    ik: IKSolver,
    position: npt.ArrayLike,
    rotation: npt.ArrayLike | None = None,
    *,
    axis: npt.ArrayLike | None = None,
    speed: float = 0.05,
    control_dt: float = 0.01,
    q_start: npt.ArrayLike | None = None,
    position_only: bool = False,
) -> CartesianPlan:
    """Plan a straight tool line from the current tool pose to ``position`` [m, world].

    Orientation: ``rotation`` (3, 3) slerped from the start, or ``axis`` for the approach axis, or
    (neither) the start orientation kept; ``position_only`` leaves it free. The tool's peak speed
    is ``speed`` [m/s] on a minimum-jerk profile. Every waypoint is solved by IK warm-started from the previous one; the
    plan fails (and nothing moves) if a waypoint is unreachable or the joints would jump faster than
    their velocity limits.
    """
    target = check_array(position, "position", (3,))
    check_positive(speed, "speed")
    q0 = arm.command if q_start is None else check_array(q_start, "q_start", (arm.spec.dof,))
    p0, r0 = ik.fk(q0)
    rot_goal = None if rotation is None else check_array(rotation, "rotation", (3, 3))
    ax = None if axis is None else check_array(axis, "axis", (3,))
    if rot_goal is None and ax is None and not position_only:
        rot_goal = r0
    turn = rotation_angle(r0, rot_goal) if rot_goal is not None else 0.0
    s, positions = line_waypoints(p0, target, turn, speed, control_dt)
    n = len(s)
    rotations = slerp_matrices(r0, rot_goal, s) if rot_goal is not None else None
    q_path = np.empty((n, arm.spec.dof))
    q_prev = q0
    max_step = arm.max_velocity * control_dt * 1.5
    for i in range(n):
        res = ik.solve(positions[i], None if rotations is None else rotations[i], axis=ax, q0=q_prev,
                       max_iterations=50, restarts=0)
        if not res.success:
            return CartesianPlan(False, q_path[:i], positions,
                                 f"straight line not feasible at {s[i] * 100:.0f}% of the way: {res.reason}")
        if np.any(np.abs(res.q - q_prev) > max_step + 1e-9):
            return CartesianPlan(False, q_path[:i], positions,
                                 f"straight line not feasible at {s[i] * 100:.0f}% of the way: it needs a joint jump "
                                 f"(singularity or limit); try a slower speed or another start")
        q_path[i] = res.q
        q_prev = res.q
    return CartesianPlan(True, q_path, positions)


def move_straight(
    arm: Arm,
    ik: IKSolver,
    position: npt.ArrayLike,
    rotation: npt.ArrayLike | None = None,
    *,
    axis: npt.ArrayLike | None = None,
    speed: float = 0.05,
    control_dt: float = 0.01,
    settle_time: float = 0.5,
    observer: Observer | None = None,
    check_collisions: bool = True,
    position_only: bool = False,
) -> MotionResult:
    """Move the tool in a straight line (the practical's MoveStraight); see :func:`plan_straight`.

    Refused before moving when the line cannot be planned. ``final_error`` is the measured tool
    position error [m] after up to ``settle_time`` [s] of settling.
    """
    t0 = arm.cell.time
    plan = plan_straight(arm, ik, position, rotation, axis=axis, speed=speed, control_dt=control_dt,
                         position_only=position_only)
    if not plan.success:
        return MotionResult(False, 0.0, float("nan"), 0, plan.reason)
    collisions, reason = follow_joint_path(arm, plan.q_path, control_dt=control_dt, observer=observer,
                                           check_collisions=check_collisions)
    target = np.asarray(position, dtype=float)
    if collisions:
        err = float(np.linalg.norm(arm.tool_pose()[0] - target))
        return MotionResult(False, arm.cell.time - t0, err, collisions, f"collision: {reason}")
    wait(arm, settle_time, control_dt=control_dt, observer=observer)
    err = float(np.linalg.norm(arm.tool_pose()[0] - target))
    return MotionResult(True, arm.cell.time - t0, err, 0, "")


__all__ = [
    "CartesianPlan",
    "MIN_JERK_PEAK",
    "MotionResult",
    "Observer",
    "actuate_gripper",
    "follow_joint_path",
    "joint_waypoints",
    "line_waypoints",
    "min_jerk",
    "move_straight",
    "move_to_joints",
    "plan_straight",
    "slerp_matrices",
    "wait",
]
