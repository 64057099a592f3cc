"""Execute a learned SEDS motion on the arm through IK (the practical's DSTest, section 3.2.3).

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
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError, UnreachableError
from lfd.learn.seds import SEDSModel
from lfd.robots.arm import Arm
from lfd.robots.ik import IKResult, IKSolver, top_down_rotation
from lfd.robots.spec import ArmSpec
from lfd.sim.cell import Cell
from lfd.sim.transforms import matrix_to_quat
from lfd.tasks.teaching import TeachingSetup, base2world, to_world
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


# ------------------------------------------------------------------ reachability
def reach_check(cell: Cell, spec: ArmSpec, ik: IKSolver, target_base: npt.ArrayLike, yaw: float) -> IKResult:
    """Top-down IK at ``target_base`` [m, base frame] with tool yaw ``yaw`` [rad, world].

    Raises:
        UnreachableError: no top-down solution (the message says where and why).
    """
    p_base = check_array(target_base, "target", (3,))
    p_world = to_world(cell, spec, p_base)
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


# ------------------------------------------------------------------ the DS alone
def ds_velocity(model: SEDSModel, x: np.ndarray, target: np.ndarray) -> np.ndarray:
    """``f(x - target)`` [m/s] for a model trained on positions relative to the target."""
    return model.velocity_one(x - target + model.attractor)


def simulate_ds(model: SEDSModel, x0: npt.ArrayLike, target: npt.ArrayLike, *, dt: float = 0.01,
                max_time: float = 20.0, stop_tol: float = 0.001, max_speed: float = 0.3,
                move_target_at: float | None = None, new_target: npt.ArrayLike | None = None,
                floor_z: float | None = None) -> np.ndarray:
    """The model's own reproduction (forward Euler, same clipping, floor and stop rule as
    :func:`run_ds`): positions (T, 3) [m] from ``x0`` to ``target`` (the "simulation" of the
    practical's exercise 3)."""
    x = check_array(x0, "x0", (3,)).copy()
    tgt = check_array(target, "target", (3,)).copy()
    out = [x.copy()]
    for k in range(1, int(round(max_time / dt)) + 1):
        if move_target_at is not None and new_target is not None and k * dt >= move_target_at:
            tgt = np.asarray(new_target, dtype=float)
        v = ds_velocity(model, x, tgt)
        s = float(np.linalg.norm(v))
        if s > max_speed:
            v *= max_speed / s
        x = _floor(x + dt * v, floor_z, tgt)
        out.append(x.copy())
        if np.linalg.norm(x - tgt) < stop_tol and (move_target_at is None or k * dt >= move_target_at):
            break
    return np.asarray(out)


def _floor(x: np.ndarray, floor_z: float | None, target: np.ndarray) -> np.ndarray:
    """Project the reference onto the half-space above ``min(floor_z, target z)``. The half-space is
    convex and contains the target, so the projection never increases the distance to the target:
    SEDS's Lyapunov function |x - target|^2 still decreases and the DS still converges."""
    if floor_z is None:
        return x
    z_min = min(float(floor_z), float(target[2]))
    if x[2] < z_min:
        x = x.copy()
        x[2] = z_min
    return x


# ------------------------------------------------------------------ execution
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


def run_ds(
    cell: Cell,
    spec: ArmSpec,
    model: SEDSModel,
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
    check_reach: bool = True,
    observer: Observer | None = None,
) -> DSRun:
    """Drive the arm from its current state to ``target`` [m, base frame] with the DS ``model``.

    Args:
        yaw: tool yaw about the vertical [rad, world]; default: the tool's current yaw.
        move_target_at, new_target: at ``move_target_at`` [s] the target jumps to ``new_target``.
        stop_tol: convergence is declared once the reference is within ``stop_tol`` [m] of the target
            and the tool slower than ``rest_speed`` [m/s]; the DS and the servos then run ``settle_s``
            [s] more before the final error is measured.
        floor_z: lowest reference height [m, base frame] (e.g. 2 cm above the table top, so the fingers
            stay clear of it); a target below it lowers the floor to the target. None = no floor.
        check_reach: refuse (``UnreachableError``) targets with no top-down IK solution, before moving.

    Raises:
        UnreachableError: a target cannot be reached with the gripper pointing down.
    """
    tgt = check_array(target, "target", (3,)).copy()
    new_tgt = None if new_target is None else check_array(new_target, "new_target", (3,))
    if (move_target_at is None) != (new_tgt is None):
        raise InvalidInputError("move_target_at and new_target go together")
    if model.d != 3:
        raise InvalidInputError(f"the DS must be 3-D (tool position); this one is {model.d}-D")
    arm = Arm(cell, spec)
    ik = ik or IKSolver(cell, spec)
    m, d = cell.model, cell.data
    mujoco.mj_forward(m, d)
    yaw = current_yaw(arm) if yaw is None else float(yaw)
    rot = top_down_rotation(yaw)
    if check_reach:
        reach_check(cell, spec, ik, tgt, yaw)
        if new_tgt is not None:
            reach_check(cell, spec, ik, new_tgt, yaw)
    b_pos, b_rot = base2world(cell, spec)
    site = arm.tool_site_id
    n_sub = max(1, int(round(control_dt / cell.timestep)))

    def tool_base() -> np.ndarray:
        return (d.site_xpos[site] - b_pos) @ b_rot

    x_ref = tool_base()
    q_cmd = arm.q
    ts, ps, refs, qs, quats, tg = [], [], [], [], [], []
    violations = contacts = fallbacks = failures = resyncs = 0
    max_excess = 0.0
    vstep = arm.max_velocity * control_dt

    def record(t: float) -> None:
        nonlocal violations, max_excess, contacts
        mujoco.mj_kinematics(m, d)
        q = arm.q
        excess = float(max(np.max(arm.lower - q), np.max(q - arm.upper), 0.0))
        max_excess = max(max_excess, excess)
        violations += excess > 1e-3
        contacts += bool(arm.arm_contacts()) if arm.obstacle_geoms else 0
        ts.append(t)
        ps.append(tool_base())
        refs.append(x_ref.copy())
        qs.append(q)
        quats.append(matrix_to_quat(b_rot.T @ d.site_xmat[site].reshape(3, 3)))
        tg.append(tgt.copy())

    record(0.0)
    converged = False
    duration = max_time
    k = 0
    n_max = int(round(max_time / control_dt))
    n_end = n_max + int(round(settle_s / control_dt))
    while k < n_end:
        t = (k + 1) * control_dt
        if new_tgt is not None and move_target_at is not None and t >= move_target_at:
            tgt = new_tgt.copy()
        if np.linalg.norm(ps[-1] - x_ref) > resync_m:
            x_ref = ps[-1].copy()
            resyncs += 1
        v = ds_velocity(model, x_ref, tgt)
        s = float(np.linalg.norm(v))
        if s > max_speed:
            v *= max_speed / s
        x_ref = _floor(x_ref + control_dt * v, floor_z, tgt)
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
        record(t)
        speed = float(np.linalg.norm(ps[-1] - ps[-2])) / control_dt
        moved = move_target_at is None or t >= move_target_at
        if (not converged and k <= n_max and moved and np.linalg.norm(x_ref - tgt) < stop_tol
                and speed < rest_speed):
            # converged; the DS keeps running while the servos settle for settle_s
            converged, duration = True, t
            n_end = k + int(round(settle_s / control_dt))
    final_error = float(np.linalg.norm(ps[-1] - tgt))
    reason = "" if converged else f"not converged within {max_time:.1f} s (error {final_error * 1000:.1f} mm)"
    return DSRun(t=np.asarray(ts), pos=np.asarray(ps), ref=np.asarray(refs), joints=np.asarray(qs),
                 quat=np.asarray(quats), target_t=np.asarray(tg), target=tgt, frame=spec.base_body,
                 converged=converged, final_error_m=final_error, duration_s=duration,
                 joint_limit_violations=int(violations), max_limit_excess_rad=max_excess,
                 contact_steps=int(contacts), ik_fallbacks=fallbacks, ik_failures=failures, resyncs=resyncs,
                 reason=reason, extra={"yaw": yaw, "floor_z": floor_z})


# ------------------------------------------------------------------ initial postures
def table_floor(cell: Cell, spec: ArmSpec, clearance: float = 0.02, table_z_world: float = 0.0) -> float:
    """Base-frame height ``clearance`` [m] above a table top at world height ``table_z_world``."""
    return float(to_base_z(cell, spec, table_z_world) + clearance)


def to_base_z(cell: Cell, spec: ArmSpec, z_world: float) -> float:
    b_pos, b_rot = base2world(cell, spec)
    return float(((np.array([b_pos[0], b_pos[1], z_world]) - b_pos) @ b_rot)[2])


def initial_posture(cell: Cell, spec: ArmSpec, ik: IKSolver, setup: TeachingSetup, target_base: npt.ArrayLike,
                    rng: np.random.Generator, tries: int = 40) -> np.ndarray:
    """A random initial posture for a motion to ``target_base`` drawn as in the demonstrations
    (the setup's start box, relative to the target or absolute), gripper pointing down; joints (dof,)."""
    tgt = check_array(target_base, "target", (3,))
    down = np.array([0.0, 0.0, -1.0])
    for _ in range(tries):
        start = rng.uniform(setup.start_low, setup.start_high)
        if setup.start_relative:
            start = start + tgt
        if np.linalg.norm(start - tgt) < setup.min_distance:
            continue
        res = ik.solve(to_world(cell, spec, start), axis=down if setup.point_down else None, restarts=3)
        if res.success:
            return res.q
    raise UnreachableError(f"no reachable initial posture found for target {np.round(tgt, 3).tolist()}")


# ------------------------------------------------------------------ outputs
def save_run_h5(run: DSRun, path: str | Path, task: str = "") -> Path:
    """The executed trajectory as an ``lfd.demos/1`` file (one group ``demo_000``; extra datasets
    ``ref`` (the DS reference) and ``target_t`` (target in force))."""
    import h5py

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with h5py.File(path, "w") as f:
        f.attrs["lfd_schema"] = "lfd.demos/1"
        f.attrs["task"] = task
        f.attrs["frame"] = run.frame
        f.attrs["units"] = "m"
        f.attrs["generator"] = "lfd run-ds (executed trajectory)"
        g = f.create_group("demo_000")
        g.create_dataset("t", data=run.t)
        g.create_dataset("pos", data=run.pos)
        g.create_dataset("vel", data=np.gradient(run.pos, run.t, axis=0))
        g.create_dataset("joints", data=run.joints)
        g.create_dataset("quat", data=run.quat)
        g.create_dataset("ref", data=run.ref)
        g.create_dataset("target_t", data=run.target_t)
        g.attrs["target"] = run.target
    return path


def plot_run(run: DSRun, demos_rel: list[np.ndarray], simulated: np.ndarray, path: str | Path,
             title: str = "") -> Path:
    """PNG comparing the executed trajectory with the demonstrations (shifted to this run's target)
    and the model's own simulated reproduction: 3-D and per axis against time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig = plt.figure(figsize=(13, 5.5))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    axes = [fig.add_subplot(3, 2, 2 * i + 2) for i in range(3)]
    tgt0 = run.target_t[0]
    for i, rel in enumerate(demos_rel):
        p = rel + tgt0
        ax3.plot(*p.T, color="0.6", lw=0.8, label="demonstrations (at this target)" if i == 0 else None)
        tt = np.arange(len(p)) * 0.01
        for k, ax in enumerate(axes):
            ax.plot(tt, p[:, k], color="0.6", lw=0.8)
    ts = np.arange(len(simulated)) * 0.01
    ax3.plot(*simulated.T, color="tab:blue", ls="--", label="DS simulation")
    ax3.plot(*run.pos.T, color="tab:red", label="executed (measured tool)")
    ax3.scatter(*run.target, color="k", marker="x", s=40, label="target")
    if not np.allclose(run.target_t[0], run.target):
        ax3.scatter(*run.target_t[0], color="0.3", marker="+", s=40, label="first target")
    for k, ax in enumerate(axes):
        ax.plot(ts, simulated[:, k], color="tab:blue", ls="--")
        ax.plot(run.t, run.pos[:, k], color="tab:red")
        ax.plot(run.t, run.target_t[:, k], color="k", lw=0.6, ls=":")
        ax.set_ylabel(f"{'xyz'[k]} [m]")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.set_title(title or f"DS execution ({run.frame} frame): final error {run.final_error_m * 1000:.2f} mm")
    ax3.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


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
    "initial_posture",
    "plot_run",
    "reach_check",
    "run_ds",
    "save_run_h5",
    "simulate_ds",
    "table_floor",
    "tracking_deviation",
]
