"""The push's poses and straight tool lines solved in closed form on the UR-10 (one shoulder/elbow/wrist
branch per line, every waypoint at once), each joint vector verified by forward kinematics and refined
by mink only when it misses the solver's tolerances. :func:`~lfd.tasks.ur10.push_primitive.plan_push`
uses them by default."""

from __future__ import annotations

import weakref

import numpy as np

from lfd.control.motion import CartesianPlan, line_waypoints, slerp_matrices
from lfd.robots.arm import Arm
from lfd.robots.ik import IKSolver
from lfd.robots.ur10 import BRANCH_WEIGHTS, UR10ClosedForm, wrap_toward
from lfd.sim.transforms import rotation_angle

_CLOSED_FORMS: weakref.WeakKeyDictionary[IKSolver, UR10ClosedForm | None] = weakref.WeakKeyDictionary()


def closed_form_for(ik: IKSolver) -> UR10ClosedForm | None:
    """The UR-10 closed-form IK matching ``ik``'s model (built and checked once per solver), or None."""
    if ik not in _CLOSED_FORMS:
        _CLOSED_FORMS[ik] = UR10ClosedForm.from_ik(ik)
    return _CLOSED_FORMS[ik]


def closed_form_pose(cf: UR10ClosedForm, ik: IKSolver, position: np.ndarray, rotation: np.ndarray,
                      seed: np.ndarray) -> np.ndarray | None:
    """The closed-form solution (6,) [rad] of a tool pose nearest ``seed`` within the joint limits."""
    q_all, valid = cf.ik_batch(position[None], rotation)
    best, best_d = None, np.inf
    for q in q_all[0][valid[0]]:
        q = wrap_toward(q, seed, ik.lower, ik.upper)
        if np.any(q < ik.lower - 1e-9) or np.any(q > ik.upper + 1e-9):
            continue
        d = float(np.sum(BRANCH_WEIGHTS * np.abs(q - seed)))
        if d < best_d:
            best, best_d = q, d
    return best


def verified_pose(ik: IKSolver, q: np.ndarray, position: np.ndarray, rotation: np.ndarray) -> np.ndarray | None:
    """``q`` if its forward kinematics meets ``ik``'s tolerances at the pose, else mink's refinement
    from it (None if that fails too)."""
    pos, rot = ik.fk(q)
    if np.linalg.norm(pos - position) <= ik.position_tol and rotation_angle(rot, rotation) <= ik.orientation_tol:
        return q
    res = ik.solve(position, rotation, q0=q, max_iterations=50, restarts=0)
    return res.q if res.success else None


def closed_form_line(cf: UR10ClosedForm, arm: Arm, ik: IKSolver, target: np.ndarray, rotation: np.ndarray,
                      speed: float, control_dt: float, q_start: np.ndarray) -> CartesianPlan:
    """:func:`lfd.control.motion.plan_straight` (same waypoints, same checks and messages) with every
    waypoint solved in closed form on ``q_start``'s branch instead of by warm-started mink."""
    p0, r0 = ik.fk(q_start)
    turn = rotation_angle(r0, rotation)
    s, positions = line_waypoints(p0, target, turn, speed, control_dt)
    n = len(s)
    rotations = rotation if turn < 1e-6 else slerp_matrices(r0, rotation, s)

    def fail(i: int, why: str) -> CartesianPlan:
        return CartesianPlan(False, q_path[:i], positions, f"straight line not feasible at {s[i] * 100:.0f}% "
                                                          f"of the way: {why}")

    q_path = np.empty((n, arm.spec.dof))
    # the branch of the start: the closed-form column that reproduces q_start
    q_here, ok_here = cf.ik_batch(p0[None], r0)
    d_here = np.abs((q_here[0] - q_start + np.pi) % (2 * np.pi) - np.pi).max(axis=1)
    d_here[~ok_here[0]] = np.inf
    branch = int(np.argmin(d_here))
    q_all, valid = cf.ik_batch(positions, rotations)
    col, ok = q_all[:, branch, :], valid[:, branch]
    bad = np.flatnonzero(~ok)
    n_ok = int(bad[0]) if bad.size else n
    steps = np.diff(np.vstack([q_start[None], col[:n_ok]]), axis=0)
    steps = (steps + np.pi) % (2 * np.pi) - np.pi
    q_path[:n_ok] = q_start + np.cumsum(steps, axis=0)
    max_step = arm.max_velocity * control_dt * 1.5
    jump = np.flatnonzero(np.any(np.abs(steps) > max_step + 1e-9, axis=1))
    limits = np.flatnonzero(np.any((q_path[:n_ok] < ik.lower - 1e-6) | (q_path[:n_ok] > ik.upper + 1e-6), axis=1))
    first = min([n_ok, *jump[:1], *limits[:1]])
    if first < n:
        if first == n_ok:
            return fail(first, f"target unreachable for {arm.spec.name}: "
                               f"no closed-form solution at {np.round(positions[first], 4).tolist()}")
        if jump.size and first == jump[0]:
            return fail(first, "it needs a joint jump (singularity or limit); try a slower speed or another start")
        return fail(first, f"joint limits at {np.round(positions[first], 4).tolist()}")
    # verify by forward kinematics (the closed form's own chain, checked against MuJoCo's when it was built)
    tcp = cf.fk_batch(q_path)
    rot_goal = np.broadcast_to(rotations, (n, 3, 3))
    perr = np.linalg.norm(tcp[:, :3, 3] - positions, axis=1)
    cos = (np.einsum("nij,nij->n", tcp[:, :3, :3], rot_goal) - 1.0) / 2.0
    oerr = np.arccos(np.clip(cos, -1.0, 1.0))
    for i in np.flatnonzero((perr > ik.position_tol) | (oerr > ik.orientation_tol)):
        q = verified_pose(ik, q_path[i], positions[i], rot_goal[i])
        if q is None:
            return fail(int(i), f"target unreachable for {arm.spec.name} at {np.round(positions[i], 4).tolist()}")
        q_path[i] = q
    return CartesianPlan(True, q_path, positions)


__all__ = ["closed_form_for", "closed_form_line", "closed_form_pose", "verified_pose"]
