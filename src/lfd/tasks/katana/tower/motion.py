"""The tower's arm motions: legs through the DS (approach and transport, via an arc round the base for
large turns), straight vertical lines, wrist re-orientation, and the top-down reachability of lines.

Every motion reads the arm's sensing only (joint angles, tool pose through :class:`~lfd.robots.arm.Arm`)
and its kinematics (IK); failures raise :class:`~lfd.tasks.katana.tower.config.BuildFailure`.
World frame [m]; yaws [rad] about +z.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from lfd.control.motion import Observer, follow_joint_path, move_straight, move_to_joints, plan_straight, wait
from lfd.errors import UnreachableError
from lfd.learn.dynamical_system import DynamicalSystem
from lfd.robots.arm import Arm
from lfd.robots.ik import IKSolver
from lfd.robots.katana import base_to_world, finger_joint_positions, solve_top_down, world_to_base
from lfd.sim.cell import Cell
from lfd.tasks.katana.ds.loop import current_yaw
from lfd.tasks.katana.ds.session import run_ds_to
from lfd.tasks.katana.tower.config import FAIL_COLLISION, FAIL_REACH, BuildFailure, BuildLog, TowerConfig

#: ``pace="fixed"`` (the earlier build's round numbers, kept for comparison): joint moves at this fraction.
FIXED_JOINT_SPEED_SCALE = 0.6
#: Fraction of each servo's velocity limit (the Katana's ``ArmSpec.max_velocity``) a timed move uses at its peak.
SERVO_FRACTION = 0.7
#: Straight lines: planned at :data:`LINE_PLAN_SPEED` [m/s] peak tool speed, then re-timed so the fastest joint
#: peaks at :data:`SERVO_FRACTION` of its limit, but at most :data:`LINE_SPEED_MAX` [m/s] and with the
#: minimum-jerk profile's peak acceleration at most :data:`LINE_ACCEL_MAX` [m/s^2] (friction grasps hold).
LINE_PLAN_SPEED = 0.1
LINE_SPEED_MAX = 0.3
LINE_ACCEL_MAX = 1.5
#: Peak acceleration of a minimum-jerk line of length L and peak speed v is this times v^2 / L.
MIN_JERK_ACCEL = 1.6441
#: Servo settling after a line [s] (the next step, a grip or a DS run, holds the arm as well).
LINE_SETTLE_S = 0.1
#: DS legs: the model's speed times :data:`DS_GAIN`, at least :data:`DS_MIN_SPEED` [m/s] (no slow exponential
#: tail), at most the servo-derived speed of the leg (see :class:`PacedDS`); servo settling after the last leg [s].
DS_GAIN = 3.0
DS_MIN_SPEED = 0.06
DS_SETTLE_S = 0.1
#: Lowest servo-derived leg speed [m/s]: below it the chord's joint change is a change of IK branch (a leg from
#: home, or after IK fallbacks), not the servos' bound, and a slower leg only wanders longer among IK failures.
DS_SPEED_FLOOR = 0.1
#: Vertical grasp and place lines: every IK pose on the line keeps the arm's collision geoms this far [m] from the
#: fixed obstacles standing on the table (the pedestal), on the robot's own kinematic model: the servos' tracking
#: error on a line (a pose 1.5 mm into the pedestal touched it by 0.6 mm; lines 2.1 mm off it did not touch).
LINE_CLEARANCE = 0.001


class Tracker(Protocol):
    """What :meth:`TowerMotion.reach` needs of a target tracker: the current target and a look per step."""

    target: np.ndarray

    def look(self) -> np.ndarray | None: ...


class PacedDS:
    """A DS re-paced along its own streamlines: ``f'(x) = a(x) f(x)`` with the scalar ``a(x) > 0`` chosen so
    that the speed is ``clip(gain |f(x)|, v_min, v_max)`` [m/s]. A positive scalar keeps every direction, so a
    Lyapunov function that decreases along ``f`` decreases along ``f'``: same paths, same attractor, still
    stable; the floor ``v_min`` makes the arrival finite-time instead of exponential."""

    def __init__(self, model: DynamicalSystem, gain: float, v_min: float, v_max: float) -> None:
        self.model, self.gain, self.v_min, self.v_max = model, float(gain), float(v_min), float(v_max)
        self.d, self.attractor, self.metadata = model.d, model.attractor, model.metadata

    def velocity_one(self, x: np.ndarray) -> np.ndarray:
        v = self.model.velocity_one(x)
        s = float(np.linalg.norm(v))
        if s < 1e-12:
            return v
        return v * (min(max(self.gain * s, self.v_min), self.v_max) / s)

    def velocity(self, X: Any) -> np.ndarray:
        V = np.asarray(self.model.velocity(X), dtype=float)
        s = np.linalg.norm(V, axis=1, keepdims=True)
        return np.where(s > 1e-12, V * np.clip(self.gain * s, self.v_min, self.v_max) / np.maximum(s, 1e-12), V)


def retime(path: np.ndarray, q0: np.ndarray, control_dt: float, max_velocity: np.ndarray, fraction: float,
           max_factor: float) -> np.ndarray:
    """Re-time a joint path (n, dof) [rad] sampled every ``control_dt`` [s] from ``q0``: the same geometric path
    (and the same normalised profile) sped up or slowed down so its fastest joint peaks at ``fraction`` of
    ``max_velocity`` [rad/s], at most ``max_factor`` times faster than planned."""
    full = np.vstack([q0, path])
    use = float(np.max(np.abs(np.diff(full, axis=0)) / (control_dt * max_velocity)))
    k = min(fraction / max(use, 1e-9), max_factor)
    n = len(path)
    m = max(1, int(np.ceil(n / k)))
    u = np.arange(1, m + 1) * (n / m)
    idx = np.arange(n + 1)
    return np.stack([np.interp(u, idx, full[:, j]) for j in range(full.shape[1])], axis=1)


class TowerMotion:
    """The arm's moves during a build; ``cell`` is used for time, stepping and kinematic frames only."""

    def __init__(self, cell: Cell, arm: Arm, ik: IKSolver, config: TowerConfig, log: BuildLog,
                 observer: Observer | None = None) -> None:
        self.cell, self.arm, self.ik, self.cfg, self.log, self.observer = cell, arm, ik, config, log, observer
        self.paced = config.pace == "servo"
        #: joint-space moves' peak speed, as a fraction of each servo's limit
        self.joint_speed_scale = SERVO_FRACTION if self.paced else FIXED_JOINT_SPEED_SCALE
        self.raised_obstacles = cell.geoms_above(arm.obstacle_geoms, 0.0)

    @property
    def t(self) -> float:
        return self.cell.time

    @staticmethod
    def fail_motion(res: Any, what: str) -> None:
        """Raise the build failure a failed motion result stands for (collision or reach/IK)."""
        if not res.success:
            cls = FAIL_COLLISION if "collision" in res.reason else FAIL_REACH
            raise BuildFailure(cls, f"{what}: {res.reason}")

    def straight(self, z: float, xy: np.ndarray | None = None, speed: float = LINE_SPEED_MAX,
                 what: str = "line", gentle: bool = False) -> None:
        """Straight tool line to height ``z`` (and ``xy``) [m, world], orientation kept: planned by IK, re-timed
        to the servos' limits (:func:`retime`), peak tool speed at most ``speed`` [m/s] and the acceleration
        bound :data:`LINE_ACCEL_MAX`. With ``pace="fixed"``: 0.1 m/s (0.05 if ``gentle``) and 0.2 s settling."""
        p, rot = self.arm.tool_pose()
        target = np.array([*(p[:2] if xy is None else xy), z])
        if not self.paced:
            self.fail_motion(move_straight(self.arm, self.ik, target, rot, speed=0.05 if gentle else 0.1,
                                           settle_time=0.2, observer=self.observer), what)
            return
        plan = plan_straight(self.arm, self.ik, target, rot, speed=LINE_PLAN_SPEED)
        if not plan.success:
            raise BuildFailure(FAIL_REACH, f"{what}: {plan.reason}")
        length = float(np.linalg.norm(target - p))
        v_cap = min(speed, float(np.sqrt(LINE_ACCEL_MAX * max(length, 1e-6) / MIN_JERK_ACCEL)))
        path = retime(plan.q_path, self.arm.command, 0.01, np.asarray(self.arm.max_velocity), SERVO_FRACTION,
                      v_cap / LINE_PLAN_SPEED)
        hits, reason = follow_joint_path(self.arm, path, observer=self.observer)
        if hits:
            raise BuildFailure(FAIL_COLLISION, f"{what}: collision: {reason}")
        wait(self.arm, LINE_SETTLE_S, observer=self.observer)

    def servo_speed(self, start: np.ndarray, target: np.ndarray, yaw: float) -> float:
        """Tool speed [m/s] along the chord ``start`` -> ``target`` [m, world] at which the joint that turns most
        per metre of it runs at :data:`SERVO_FRACTION` of its limit (top-down IK at both ends); at most 0.3."""
        length = float(np.linalg.norm(target - start))
        sol = solve_top_down(self.ik, target, yaw, cell=self.cell, q0=self.arm.q)
        if length < 1e-3 or not sol.success:
            return 0.3
        per_m = np.abs(sol.q - self.arm.q) / (length * np.asarray(self.arm.max_velocity))
        per_m[-1] = 0.0  # the wrist roll turns the yaw, not the path
        return float(np.clip(SERVO_FRACTION / max(float(np.max(per_m)), 1e-9), DS_SPEED_FLOOR, 0.3))

    def via_points(self, start: np.ndarray, target: np.ndarray, max_turn: float = 0.8) -> list[np.ndarray]:
        """Intermediate tool positions [m, world] on an arc about the base axis when ``start`` and ``target``
        lie more than ``max_turn`` [rad] apart in bearing: the straight segment between them would cross
        the region near the base where the gripper cannot point down (and the pedestal). The arc runs
        through the front (bearing 0), as the pan joint's range does."""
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

    def reach(self, model: DynamicalSystem | None, target: np.ndarray, yaw: float, what: str,
              tracker: Tracker | None = None) -> None:
        """Move the tool to ``target`` [m, world], gripper down at ``yaw``: by the DS (floor at the lower
        of the start and target heights; via points on an arc round the base for large turns, passed
        through without stopping) or, without DS, by joint-space moves to top-down IK solutions.

        With a ``tracker`` (e.g. :class:`~lfd.tasks.katana.tower.sensing.TargetTracker`), its ``look()`` runs
        every control step of the DS legs; a target it returns replaces the final target while the arm moves
        (the DS re-converges from where it is: no stop, no re-plan)."""
        start = self.arm.tool_pose()[0]
        legs = [*self.via_points(start, target), np.asarray(target, dtype=float)]
        floor = float(min(start[2], target[2]))
        for i, leg in enumerate(legs):
            last = i == len(legs) - 1
            if last and tracker is not None:
                leg = np.asarray(tracker.target, dtype=float)  # moved during the via legs
            if self.cfg.use_ds and model is not None:
                if tracker is not None:
                    kw_track: dict[str, Any] = {"retarget": self._retarget(tracker, last)}
                else:
                    kw_track = {}
                kw: dict[str, Any] = {} if last else {"stop_tol": 0.01, "rest_speed": 10.0, "settle_s": 0.0}
                kw.update(kw_track)
                field: Any
                v_max, field = 0.3, model  # fixed pace: the model's own speeds, the loop's cap
                if self.paced:
                    v_max = self.servo_speed(self.arm.tool_pose()[0], leg, yaw)
                    field = PacedDS(model, DS_GAIN, DS_MIN_SPEED if last else 0.5 * v_max, v_max)
                    kw["settle_s"] = DS_SETTLE_S if last else 0.0
                tol = 0.005 if last else 0.02
                run = self._ds_leg(field, leg, yaw, floor, v_max, kw, what, i, len(legs))
                if self.paced and not run.converged and run.final_error_m > tol and not run.contact_steps:
                    # a paced leg that did not arrive is finished at the model's own speed (the fixed pace)
                    if last and tracker is not None:
                        leg = np.asarray(tracker.target, dtype=float)
                    run = self._ds_leg(model, leg, yaw, floor, 0.3, {**kw_track, **({} if last else
                                       {"stop_tol": 0.01, "rest_speed": 10.0, "settle_s": 0.0})}, what, i, len(legs))
                if run.contact_steps:
                    raise BuildFailure(FAIL_COLLISION, f"{what}: the arm touched an obstacle during the DS run")
                if not run.converged and run.final_error_m > tol:
                    raise BuildFailure(FAIL_REACH, f"{what}: {run.reason}")
                if last:
                    self.reorient(tracker.target if tracker is not None else leg, yaw, what)
                continue
            sol = solve_top_down(self.ik, leg, yaw, cell=self.cell, q0=self.arm.q)
            if not sol.success:
                raise BuildFailure(FAIL_REACH, f"{what}: {sol.reason}")
            self.fail_motion(move_to_joints(self.arm, sol.q, speed_scale=self.joint_speed_scale,
                                        observer=self.observer), what)

    def _retarget(self, tracker: Tracker, last: bool) -> Any:
        """The DS loop's ``retarget`` callback for a leg: the tracker looks every step; on the last leg a new
        target it returns (world) becomes the leg's target (base frame)."""

        def retarget(_t: float, _tool_base: np.ndarray) -> np.ndarray | None:
            new = tracker.look()
            return world_to_base(self.cell, new) if (new is not None and last) else None

        return retarget

    def _ds_leg(self, field: Any, leg: np.ndarray, yaw: float, floor: float, v_max: float, kw: dict[str, Any],
                what: str, i: int, n: int) -> Any:
        """One DS leg to ``leg`` [m, world] (see :meth:`reach`), logged; returns the run."""
        try:
            run = run_ds_to(self.cell, self.ik, field, leg, yaw, floor_world=floor,
                            max_time=self.cfg.ds_max_time, observer=self.observer, max_speed=v_max, **kw)
        except UnreachableError as exc:
            raise BuildFailure(FAIL_REACH, f"{what}: {exc}") from exc
        self.log.add("ds", self.t, what=what, leg=i, legs=n, target_world=leg, converged=run.converged,
                     duration_s=run.duration_s, final_error_mm=run.final_error_m * 1000,
                     contact_steps=run.contact_steps, ik_failures=run.ik_failures, ik_fallbacks=run.ik_fallbacks,
                     max_speed_m_s=v_max, paced=isinstance(field, PacedDS), retargets=run.extra.get("retargets", 0))
        return run

    def reorient(self, target: np.ndarray, yaw: float, what: str, tilt_tol: float = 0.025,
                 yaw_tol: float = 0.035) -> None:
        """After a DS run whose IK could not hold the top-down pose all the way (the wrist roll ran into its
        limit on a long swing and IK fell back to axis-only or position-only): if the tool is tilted more
        than ``tilt_tol`` [rad] or turned more than ``yaw_tol`` [rad] (modulo pi: the grasp is symmetric)
        from ``yaw``, move in joint space to the exact top-down pose at ``target`` [m, world]."""
        rot = self.arm.tool_pose()[1]
        tilt = float(np.arccos(np.clip(-rot[2, 0], -1.0, 1.0)))
        dyaw = abs((current_yaw(self.arm) - yaw + np.pi / 2) % np.pi - np.pi / 2)
        if tilt <= tilt_tol and dyaw <= yaw_tol:
            return
        sol = solve_top_down(self.ik, target, yaw, cell=self.cell, q0=self.arm.q)
        if not sol.success:
            raise BuildFailure(FAIL_REACH, f"{what}: no top-down pose to turn the wrist to: {sol.reason}")
        self.log.add("reorient", self.t, what=what, tilt_rad=tilt, yaw_error_rad=dyaw)
        self.fail_motion(move_to_joints(self.arm, sol.q, speed_scale=self.joint_speed_scale,
                                        observer=self.observer), what)

    def highest_reachable(self, xy: np.ndarray, z_low: float, z_high: float, yaw: float) -> float:
        """Highest tool height [m] in [z_low, z_high] (1 cm steps) with a top-down pose above ``xy``."""
        for z in np.arange(z_high, z_low - 1e-9, -0.01):
            if solve_top_down(self.ik, np.array([xy[0], xy[1], z]), yaw, cell=self.cell, q0=self.arm.q).success:
                return float(z)
        return float(z_low)

    def rise(self, clear_z: float) -> None:
        """Lift the tool straight up to ``clear_z`` [m, world] (or the highest top-down pose below it)."""
        p = self.arm.tool_pose()[0]
        z = clear_z
        if p[2] < z - 0.005:
            z = self.highest_reachable(p[:2], p[2], z, current_yaw(self.arm))
            if z > p[2] + 0.005:
                self.straight(z, what="lift clear")

    def line_yaw(self, xy: np.ndarray, z_high: float, z_low: float, yaws: list[float],
                 z_min_high: float | None = None, opening: float | None = None) -> tuple[float, float] | None:
        """A tool yaw of ``yaws`` (or that yaw + pi: the same two-finger grasp) with top-down IK solutions at
        both ends of the vertical line above ``xy`` [m, world] from ``z_low`` up to the highest top in
        [``z_min_high``, ``z_high``] (1 cm steps), on one wrist branch, and the arm (fingers ``opening`` [m]
        apart, default fully open) :data:`LINE_CLEARANCE` off the pedestal: (exact yaw [rad, world], top [m])."""
        tops = np.arange(z_high, (z_high if z_min_high is None else z_min_high) - 1e-9, -0.01)
        for top in tops:
            for y in yaws:
                for cand in (y, y + np.pi):
                    if self.line_clear(xy, top, z_low, cand, opening):
                        return float((cand + np.pi) % (2 * np.pi) - np.pi), float(top)
        return None

    def line_clear(self, xy: np.ndarray, z_high: float, z_low: float, yaw: float, opening: float | None = None,
                   step: float = 0.02) -> bool:
        """True if the vertical line above ``xy`` [m, world] from ``z_high`` down to ``z_low`` at tool ``yaw`` [rad]
        has top-down IK solutions every ``step`` [m], each warm-started from the one above and no joint jumping more
        than 0.3 rad between them (one wrist branch all the way), each keeping the arm (fingers ``opening`` [m]
        apart, default fully open) :data:`LINE_CLEARANCE` [m] from the raised fixed obstacles on the robot's
        kinematic model."""
        fingers = finger_joint_positions(self.arm.spec.gripper_open if opening is None else opening)
        zs = np.unique(np.concatenate([np.arange(z_high, z_low, -step), [z_low]]))[::-1]
        q_prev = None
        for z in zs:
            res = solve_top_down(self.ik, np.array([xy[0], xy[1], z]), yaw, cell=self.cell,
                                 q0=self.arm.q if q_prev is None else q_prev, symmetric=False)
            if not res.success or (q_prev is not None and np.max(np.abs(res.q - q_prev)) > 0.3):
                return False
            if self.raised_obstacles and \
                    self.ik.clearance(res.q, self.arm.arm_geoms, self.raised_obstacles,
                                      joints=fingers) < LINE_CLEARANCE:
                return False
            q_prev = res.q
        return True

    def go_home(self, clear_z: float) -> None:
        """Lift clear of ``clear_z`` [m, world], then joint-space to the home posture."""
        self.rise(clear_z)
        self.fail_motion(move_to_joints(self.arm, np.asarray(self.arm.spec.home), speed_scale=self.joint_speed_scale,
                                        observer=self.observer), "home")


__all__ = ["TowerMotion"]
