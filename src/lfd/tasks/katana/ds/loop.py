"""Execute a learned DS motion (SEDS or LPV-DS) on the arm through IK (the practical's DSTest, 3.2.3).

At every 10 ms control step:

1. the DS gives a velocity at the current reference ``x`` relative to the target,
   ``xdot = f(x - target)`` (the model was trained on positions relative to each demonstration's
   target, so any target works and the DS converges to it);
2. the reference moves by ``xdot * dt`` (speed clipped to ``max_speed``);
3. mink IK (warm-started from the last command) turns the reference into joint set-points with the
   gripper pointing straight down at a fixed yaw (falling back to "axis down" and then to position
   only when a pose cannot be held, e.g. high above the table);
4. the position servos get the set-points for one control period.

The reference is the DS state; it is reset to the measured tool position when the arm lags more
than ``resync_m`` behind (a perturbation), so the DS always "re-plans" from where the arm is. Moving
the target during the motion just changes ``target`` in step 1: nothing is re-planned.

Frames: the DS works in the arm's **base frame** (that of the demonstrations, e.g. ``katana_base``);
IK targets are converted to the world frame. Units: m, s, rad.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError, UnreachableError
from lfd.learn.dynamical_system import DynamicalSystem
from lfd.robots.arm import Arm
from lfd.robots.ik import IKResult, IKSolver, top_down_rotation
from lfd.robots.spec import ArmSpec
from lfd.sim.base_frame import base_to_world
from lfd.sim.cell import Cell
from lfd.sim.transforms import matrix_to_quat
from lfd.tasks.katana.ds.constraints import KeepOut, ReferenceProjection
from lfd.validation import check_array

Observer = Callable[[Cell], None]


@dataclass(frozen=True)
class DSRun:
    """One execution of a DS on the arm; arrays sampled every control step (100 Hz), base frame.

    Attributes:
        t: time since the start (T,) [s].
        pos: measured tool positions (T, 3) [m]; ref: the DS reference (T, 3) [m].
        joints: measured joints (T, dof) [rad]; quat: tool orientation (T, 4) (w, x, y, z).
        target_t: the target in force at each step (T, 3) [m] (changes if the target was moved).
        target: the final target (3,) [m]; frame: frame name.
        converged: the reference reached the target and the arm came to rest within ``max_time``.
        final_error_m: measured tool distance to the final target after settling [m].
        duration_s: time until convergence was declared (or ``max_time``) [s].
        joint_limit_violations: control steps where a measured joint was beyond its range (+1e-3 rad).
        max_limit_excess_rad: largest excess beyond a joint limit [rad] (0 if none).
        contact_steps: control steps with a contact between the arm and its obstacles (table, pedestal).
        ik_fallbacks: steps where the top-down pose could not be held exactly (axis or position only).
        ik_failures: steps where no IK solution was found (the last command was kept).
        resyncs: times the reference was reset to the measured position.
    """

    t: np.ndarray
    pos: np.ndarray
    ref: np.ndarray
    joints: np.ndarray
    quat: np.ndarray
    target_t: np.ndarray
    target: np.ndarray
    frame: str
    converged: bool
    final_error_m: float
    duration_s: float
    joint_limit_violations: int
    max_limit_excess_rad: float
    contact_steps: int
    ik_fallbacks: int
    ik_failures: int
    resyncs: int
    reason: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def metrics(self) -> dict[str, Any]:
        """The figures of ``metrics.json``."""
        return {
            "converged": self.converged, "final_error_mm": self.final_error_m * 1000.0,
            "duration_s": self.duration_s, "joint_limit_violations": self.joint_limit_violations,
            "max_limit_excess_rad": self.max_limit_excess_rad, "arm_table_contact_steps": self.contact_steps,
            "ik_fallback_steps": self.ik_fallbacks, "ik_failure_steps": self.ik_failures,
            "resyncs": self.resyncs, "start": self.pos[0], "target": self.target, "frame": self.frame,
            "reason": self.reason, **self.extra,
        }


def reach_check(cell: Cell, spec: ArmSpec, ik: IKSolver, target_base: npt.ArrayLike, yaw: float) -> IKResult:
    """Top-down IK at ``target_base`` [m, base frame] with tool yaw ``yaw`` [rad, world].

    Raises:
        UnreachableError: no top-down solution (the message says where and why).
    """
    p_base = check_array(target_base, "target", (3,))
    p_world = base_to_world(cell, spec.base_body, p_base)
    res: IKResult | None = None
    if spec.name == "katana":  # closed-form seeds make the Katana's check exact
        from lfd.robots.katana import solve_top_down

        res = solve_top_down(ik, p_world, yaw, cell=cell)
    if res is None or not res.success:
        res = ik.solve(p_world, top_down_rotation(yaw), restarts=4)
    if not res.success:
        raise UnreachableError(
            f"target {np.round(p_base, 4).tolist()} m ({spec.base_body} frame) cannot be reached with the "
            f"gripper pointing down: {res.reason}. Refused before moving.")
    return res


def ds_velocity(model: DynamicalSystem, x: np.ndarray, target: np.ndarray) -> np.ndarray:
    """``f(x - target)`` [m/s] for a model trained on positions relative to the target."""
    return model.velocity_one(x - target + model.attractor)


def simulate_ds(model: DynamicalSystem, x0: npt.ArrayLike, target: npt.ArrayLike, *, dt: float = 0.01,
                max_time: float = 20.0, stop_tol: float = 0.001, max_speed: float = 0.3,
                move_target_at: float | None = None, new_target: npt.ArrayLike | None = None,
                floor_z: float | None = None, keep_out: KeepOut | None = None) -> np.ndarray:
    """The model's own reproduction (forward Euler, same clipping, projection (floor, keep-out) and
    stop rule as :func:`run_ds`): positions (T, 3) [m] from ``x0`` to ``target`` (the "simulation" of
    the practical's exercise 3)."""
    x = check_array(x0, "x0", (3,)).copy()
    tgt = check_array(target, "target", (3,)).copy()
    proj = ReferenceProjection(floor_z, keep_out)
    proj.retarget(x, tgt)
    out = [x.copy()]
    for k in range(1, int(round(max_time / dt)) + 1):
        if move_target_at is not None and new_target is not None and k * dt >= move_target_at \
                and not np.array_equal(tgt, new_target):
            tgt = np.asarray(new_target, dtype=float)
            proj.retarget(x, tgt)
        v = ds_velocity(model, x, tgt)
        s = float(np.linalg.norm(v))
        if s > max_speed:
            v *= max_speed / s
        x = proj(x + dt * v)
        out.append(x.copy())
        if np.linalg.norm(x - tgt) < stop_tol and (move_target_at is None or k * dt >= move_target_at):
            break
    return np.asarray(out)


def _ik_step(ik: IKSolver, p_world: np.ndarray, rot: np.ndarray, q0: np.ndarray) -> tuple[IKResult | None, int]:
    """Pose, then axis-down, then position-only; returns (result or None, 0 exact / 1 fallback)."""
    res = ik.solve(p_world, rot, q0=q0, max_iterations=25, restarts=0)
    if res.success:
        return res, 0
    res = ik.solve(p_world, axis=rot[:, 0], q0=q0, max_iterations=25, restarts=0)
    if res.success:
        return res, 1
    res = ik.solve(p_world, q0=q0, max_iterations=25, restarts=0)
    return (res, 1) if res.position_error_m < 0.002 else (None, 1)


def current_yaw(arm: Arm) -> float:
    """World yaw [rad] of the tool, as :func:`~lfd.robots.ik.top_down_rotation` defines it."""
    rot = arm.tool_pose()[1]
    return float(np.arctan2(rot[1, 2], rot[0, 2]))  # tool z = (cos yaw, sin yaw, 0) when pointing down


class _Recorder:
    """The run's samples and counters, taken after every control step from the arm's sensing only
    (joint angles, tool pose, arm-obstacle contacts) in the base frame."""

    def __init__(self, arm: Arm) -> None:
        self.arm = arm
        self.b_pos, self.b_rot = arm.base2world()
        self.ts: list[float] = []
        self.ps: list[np.ndarray] = []
        self.refs: list[np.ndarray] = []
        self.qs: list[np.ndarray] = []
        self.quats: list[np.ndarray] = []
        self.tg: list[np.ndarray] = []
        self.violations = self.contacts = 0
        self.max_excess = 0.0

    def tool_base(self) -> np.ndarray:
        """Measured tool position (3,) [m, base frame]."""
        return (self.arm.tool_pose()[0] - self.b_pos) @ self.b_rot

    def record(self, t: float, x_ref: np.ndarray, tgt: np.ndarray) -> None:
        arm = self.arm
        arm.refresh_kinematics()
        q = arm.q
        excess = float(max(np.max(arm.lower - q), np.max(q - arm.upper), 0.0))
        self.max_excess = max(self.max_excess, excess)
        self.violations += excess > 1e-3
        self.contacts += bool(arm.arm_contacts()) if arm.obstacle_geoms else 0
        pos, rot = arm.tool_pose()
        self.ts.append(t)
        self.ps.append((pos - self.b_pos) @ self.b_rot)
        self.refs.append(x_ref.copy())
        self.qs.append(q)
        self.quats.append(matrix_to_quat(self.b_rot.T @ rot))
        self.tg.append(tgt.copy())


def _ds_reference_step(model: DynamicalSystem, x_ref: np.ndarray, tgt: np.ndarray, dt: float, max_speed: float,
                       proj: ReferenceProjection) -> np.ndarray:
    """One Euler step of the reference [m, base frame]: DS velocity, clipped to ``max_speed`` [m/s], projected."""
    v = ds_velocity(model, x_ref, tgt)
    s = float(np.linalg.norm(v))
    if s > max_speed:
        v *= max_speed / s
    return proj(x_ref + dt * v)


def _check_run_inputs(model: DynamicalSystem, target: npt.ArrayLike, move_target_at: float | None,
                      new_target: npt.ArrayLike | None) -> tuple[np.ndarray, np.ndarray | None]:
    tgt = check_array(target, "target", (3,)).copy()
    new_tgt = None if new_target is None else check_array(new_target, "new_target", (3,))
    if (move_target_at is None) != (new_tgt is None):
        raise InvalidInputError("move_target_at and new_target go together")
    if model.d != 3:
        raise InvalidInputError(f"the DS must be 3-D (tool position); this one is {model.d}-D")
    return tgt, new_tgt


def run_ds(
    cell: Cell,
    spec: ArmSpec,
    model: DynamicalSystem,
    target: npt.ArrayLike,
    *,
    ik: IKSolver | None = None,
    yaw: float | None = None,
    move_target_at: float | None = None,
    new_target: npt.ArrayLike | None = None,
    control_dt: float = 0.01,
    max_time: float = 20.0,
    stop_tol: float = 0.001,
    rest_speed: float = 0.005,
    settle_s: float = 0.3,
    max_speed: float = 0.3,
    resync_m: float = 0.03,
    floor_z: float | None = None,
    keep_out: KeepOut | None = None,
    check_reach: bool = True,
    observer: Observer | None = None,
    retarget: Callable[[float, np.ndarray], npt.ArrayLike | None] | None = None,
) -> DSRun:
    """Drive the arm from its current state to ``target`` [m, base frame] with the DS ``model``.

    The control loop stays in one function so that its order of events per step (target switch,
    resync, reference step, IK, servo command, physics, record, convergence test) reads top to bottom.

    Args:
        model: any :class:`~lfd.learn.dynamical_system.DynamicalSystem` (SEDS, LPV-DS) of tool positions
            relative to the target, 3-D.
        yaw: tool yaw about the vertical [rad, world]; default: the tool's current yaw.
        move_target_at, new_target: at ``move_target_at`` [s] the target jumps to ``new_target``.
        stop_tol: convergence is declared once the reference is within ``stop_tol`` [m] of the target
            and the tool slower than ``rest_speed`` [m/s]; the DS and the servos then run ``settle_s``
            [s] more before the final error is measured.
        floor_z: lowest reference height [m, base frame] (e.g. 2 cm above the table top, so the fingers
            stay clear of it); a target below it lowers the floor to the target. None = no floor.
        keep_out: region the reference must stay out of (e.g.
            :func:`~lfd.tasks.katana.ds.constraints.katana_keep_out`: where the gripper cannot point down
            or would touch the pedestal). The reference is projected onto the largest-margin half-space
            that holds it and the target, with the region on the other side (see
            :class:`~lfd.tasks.katana.ds.constraints.ReferenceProjection`: the DS still converges); if
            there is none (start or target inside the region), only the floor applies and ``extra`` says so.
        check_reach: refuse (``UnreachableError``) targets with no top-down IK solution, before moving.
        retarget: called every control step with the time [s] and the measured tool position (3,) [m, base
            frame]; a returned position [m, base frame] becomes the target from this step on (the DS keeps
            running from its current reference: no stop, no re-plan), None keeps it. The caller decides how
            often it senses (e.g. a camera look every few steps).

    Raises:
        UnreachableError: a target cannot be reached with the gripper pointing down.
    """
    tgt, new_tgt = _check_run_inputs(model, target, move_target_at, new_target)
    arm = Arm(cell, spec)
    ik = ik or IKSolver(cell, spec)
    arm.forward()
    yaw = current_yaw(arm) if yaw is None else float(yaw)
    rot = top_down_rotation(yaw)
    if check_reach:
        reach_check(cell, spec, ik, tgt, yaw)
        if new_tgt is not None:
            reach_check(cell, spec, ik, new_tgt, yaw)
    rec = _Recorder(arm)
    b_pos, b_rot = rec.b_pos, rec.b_rot
    n_sub = max(1, int(round(control_dt / cell.timestep)))
    x_ref = rec.tool_base()
    proj = ReferenceProjection(floor_z, keep_out)
    proj.retarget(x_ref, tgt)
    q_cmd = arm.q
    fallbacks = failures = resyncs = retargets = 0
    vstep = arm.max_velocity * control_dt
    rec.record(0.0, x_ref, tgt)
    ps = rec.ps
    converged = False
    duration = max_time
    k = 0
    n_max = int(round(max_time / control_dt))
    n_end = n_max + int(round(settle_s / control_dt))
    while k < n_end:
        t = (k + 1) * control_dt
        if new_tgt is not None and move_target_at is not None and t >= move_target_at \
                and not np.array_equal(tgt, new_tgt):
            tgt = new_tgt.copy()
            proj.retarget(x_ref, tgt)
        if retarget is not None:
            moved_to = retarget(t, ps[-1])
            if moved_to is not None and not np.allclose(moved_to, tgt):
                tgt = check_array(moved_to, "retarget", (3,)).copy()
                proj.retarget(x_ref, tgt)
                retargets += 1
                if converged:  # moved after arriving: go on to the new target
                    converged, duration = False, max_time
                    n_end = n_max + int(round(settle_s / control_dt))
        if np.linalg.norm(ps[-1] - x_ref) > resync_m:
            x_ref = ps[-1].copy()
            resyncs += 1
        x_ref = _ds_reference_step(model, x_ref, tgt, control_dt, max_speed, proj)
        res, fb = _ik_step(ik, x_ref @ b_rot.T + b_pos, rot, q_cmd)
        fallbacks += fb
        if res is None:
            failures += 1
        else:
            q_cmd = q_cmd + np.clip(res.q - q_cmd, -vstep, vstep)
        arm.set_command(q_cmd)
        cell.step(n_sub)
        if observer is not None:
            observer(cell)
        k += 1
        rec.record(t, x_ref, tgt)
        speed = float(np.linalg.norm(ps[-1] - ps[-2])) / control_dt
        moved = move_target_at is None or t >= move_target_at
        if (not converged and k <= n_max and moved and np.linalg.norm(x_ref - tgt) < stop_tol
                and speed < rest_speed):
            # converged; the DS keeps running while the servos settle for settle_s
            converged, duration = True, t
            n_end = k + int(round(settle_s / control_dt))
    final_error = float(np.linalg.norm(ps[-1] - tgt))
    reason = "" if converged else f"not converged within {max_time:.1f} s (error {final_error * 1000:.1f} mm)"
    return DSRun(t=np.asarray(rec.ts), pos=np.asarray(ps), ref=np.asarray(rec.refs), joints=np.asarray(rec.qs),
                 quat=np.asarray(rec.quats), target_t=np.asarray(rec.tg), target=tgt, frame=spec.base_body,
                 converged=converged, final_error_m=final_error, duration_s=duration,
                 joint_limit_violations=int(rec.violations), max_limit_excess_rad=rec.max_excess,
                 contact_steps=int(rec.contacts), ik_fallbacks=fallbacks, ik_failures=failures, resyncs=resyncs,
                 reason=reason, extra={"yaw": yaw, "retargets": retargets, **proj.info()})


def tracking_deviation(executed: np.ndarray, simulated: np.ndarray) -> dict[str, float]:
    """Executed vs simulated reproduction: DTW distance per sample [m] and the largest distance of an
    executed point to the simulated path [m]."""
    from lfd.learn.metrics import dtw_distance

    dists = np.min(np.linalg.norm(executed[:, None, :] - simulated[None, ::2, :], axis=2), axis=1)
    return {"dtw_per_sample_m": dtw_distance(executed, simulated) / max(len(executed), len(simulated)),
            "max_path_deviation_m": float(dists.max())}


__all__ = [
    "DSRun",
    "current_yaw",
    "ds_velocity",
    "reach_check",
    "run_ds",
    "simulate_ds",
    "tracking_deviation",
]
