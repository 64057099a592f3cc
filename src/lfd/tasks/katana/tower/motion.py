"""The tower's arm motions: legs through the DS (approach and transport, via an arc round the base for
large turns), straight vertical lines, wrist re-orientation, and the top-down reachability of lines.

Every motion reads the arm's sensing only (joint angles, tool pose through :class:`~lfd.robots.arm.Arm`)
and its kinematics (IK); failures raise :class:`~lfd.tasks.katana.tower.config.BuildFailure`.
World frame [m]; yaws [rad] about +z.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd.control.motion import Observer, move_straight, move_to_joints
from lfd.errors import UnreachableError
from lfd.learn.dynamical_system import DynamicalSystem
from lfd.robots.arm import Arm
from lfd.robots.ik import IKSolver
from lfd.robots.katana import base_to_world, solve_top_down, world_to_base
from lfd.sim.cell import Cell
from lfd.tasks.katana.ds.loop import current_yaw
from lfd.tasks.katana.ds.session import run_ds_to
from lfd.tasks.katana.tower.config import FAIL_COLLISION, FAIL_REACH, BuildFailure, BuildLog, TowerConfig


class TowerMotion:
    """The arm's moves during a build; ``cell`` is used for time, stepping and kinematic frames only."""

    def __init__(self, cell: Cell, arm: Arm, ik: IKSolver, config: TowerConfig, log: BuildLog,
                 observer: Observer | None = None) -> None:
        self.cell, self.arm, self.ik, self.cfg, self.log, self.observer = cell, arm, ik, config, log, observer

    @property
    def t(self) -> float:
        return self.cell.time

    @staticmethod
    def fail_motion(res: Any, what: str) -> None:
        """Raise the build failure a failed motion result stands for (collision or reach/IK)."""
        if not res.success:
            cls = FAIL_COLLISION if "collision" in res.reason else FAIL_REACH
            raise BuildFailure(cls, f"{what}: {res.reason}")

    def straight(self, z: float, xy: np.ndarray | None = None, speed: float = 0.1, what: str = "line") -> None:
        p, rot = self.arm.tool_pose()
        target = np.array([*(p[:2] if xy is None else xy), z])
        res = move_straight(self.arm, self.ik, target, rot, speed=speed, settle_time=0.2, observer=self.observer)
        self.fail_motion(res, what)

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

    def reach(self, model: DynamicalSystem | None, target: np.ndarray, yaw: float, what: str) -> None:
        """Move the tool to ``target`` [m, world], gripper down at ``yaw``: by the DS (floor at the lower
        of the start and target heights; via points on an arc round the base for large turns, passed
        through without stopping) or, without DS, by joint-space moves to top-down IK solutions."""
        start = self.arm.tool_pose()[0]
        legs = [*self.via_points(start, target), np.asarray(target, dtype=float)]
        floor = float(min(start[2], target[2]))
        for i, leg in enumerate(legs):
            last = i == len(legs) - 1
            if self.cfg.use_ds and model is not None:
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
            self.fail_motion(move_to_joints(self.arm, sol.q, speed_scale=0.6, observer=self.observer), what)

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
        self.fail_motion(move_to_joints(self.arm, sol.q, speed_scale=0.6, observer=self.observer), what)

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
        zs = np.unique(np.concatenate([np.arange(z_high, z_low, -step), [z_low]]))[::-1]
        q_prev = None
        for z in zs:
            res = solve_top_down(self.ik, np.array([xy[0], xy[1], z]), yaw, cell=self.cell,
                                 q0=self.arm.q if q_prev is None else q_prev, symmetric=False)
            if not res.success or (q_prev is not None and np.max(np.abs(res.q - q_prev)) > 0.3):
                return False
            q_prev = res.q
        return True

    def go_home(self, clear_z: float) -> None:
        """Lift clear of ``clear_z`` [m, world], then joint-space to the home posture."""
        self.rise(clear_z)
        self.fail_motion(move_to_joints(self.arm, np.asarray(self.arm.spec.home), speed_scale=0.6,
                                        observer=self.observer), "home")


__all__ = ["TowerMotion"]
