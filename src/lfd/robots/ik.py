"""Inverse kinematics through mink, on a kinematic copy of the cell (objects fixed in place).

Targets are tool-site poses in the **world frame** [m, rad]. The tool's +x axis is its approach
axis (see :class:`~lfd.robots.spec.ArmSpec`). Three kinds of target:

- full pose: position + rotation matrix (6-D; the UR-10's push poses, the Katana's top-down grasp
  with a yaw, which is consistent with its 5 joints),
- position + approach axis (5-D),
- position only (3-D).

A target is *solved* only when the independent forward-kinematics recompute is within tolerance;
otherwise the result says ``success=False`` with the residual and the reason. Nothing is raised for
an unreachable target unless the caller asks (:meth:`IKResult.raise_if_failed`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import mink
import mujoco
import numpy as np
import numpy.typing as npt

from lfd.errors import SceneError, UnreachableError
from lfd.robots.spec import ArmSpec
from lfd.sim.cell import Cell
from lfd.sim.transforms import rot_y, rot_z, rotation_angle
from lfd.validation import check_array


@dataclass(frozen=True)
class IKResult:
    """Outcome of one IK solve.

    Attributes:
        success: both errors within tolerance and the joints within their limits.
        q: best joint vector found (dof,) [rad], ordered as ``ArmSpec.joints``.
        position_error_m: distance between the FK tool position and the target [m].
        orientation_error_rad: error of the constrained orientation [rad] (0 if unconstrained).
        iterations: solver iterations used (all restarts).
        reason: empty on success, else why it failed.
    """

    success: bool
    q: np.ndarray
    position_error_m: float
    orientation_error_rad: float
    iterations: int
    reason: str = ""

    def raise_if_failed(self) -> IKResult:
        """Return self, or raise :class:`UnreachableError` with the residual."""
        if not self.success:
            raise UnreachableError(self.reason)
        return self


def top_down_rotation(yaw: float) -> np.ndarray:
    """Tool rotation (world frame) pointing the approach axis (+x) straight down, turned by ``yaw``
    [rad] about the vertical: ``Rz(yaw) @ Ry(pi/2)`` (roll 0, pitch pi/2, yaw in RPY terms)."""
    return rot_z(yaw) @ rot_y(np.pi / 2.0)


def kinematic_model(cell: Cell) -> mujoco.MjModel:
    """The cell's model with every free joint removed: objects become fixed, the arm keeps its joints."""
    spec = cell.spec()
    for joint in list(spec.joints):
        if joint.type == mujoco.mjtJoint.mjJNT_FREE:
            spec.delete(joint)
    for key in list(spec.keys):  # keyframes would no longer match the smaller qpos
        spec.delete(key)
    return spec.compile()


class IKSolver:
    """Damped least-squares IK (mink + daqp) for one arm of a cell. Build once, solve many times."""

    def __init__(
        self,
        cell: Cell,
        spec: ArmSpec,
        *,
        position_tol: float = 1e-4,
        orientation_tol: float = np.deg2rad(0.1),
        max_iterations: int = 200,
        restarts: int = 4,
        seed: int = 0,
    ) -> None:
        self.spec = spec
        self.model = kinematic_model(cell)
        self.configuration = mink.Configuration(self.model)
        self.position_tol = position_tol
        self.orientation_tol = orientation_tol
        self.max_iterations = max_iterations
        self.restarts = restarts
        self._rng_seed = seed
        jids = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in spec.joints]
        self.qpos_idx = np.array([self.model.jnt_qposadr[j] for j in jids])
        self.lower = np.array([self.model.jnt_range[j][0] for j in jids])
        self.upper = np.array([self.model.jnt_range[j][1] for j in jids])
        self.site_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, spec.tool_site)
        self._q_full = self.model.qpos0.copy()
        self._frame_task = mink.FrameTask(spec.tool_site, "site", position_cost=1.0, orientation_cost=1.0,
                                          lm_damping=1e-6)
        self._axis_task = mink.AxisAlignTask(spec.tool_site, "site", axis=(1.0, 0.0, 0.0), cost=1.0,
                                             lm_damping=1e-6)
        self._posture_task = mink.PostureTask(self.model, cost=spec.posture_cost)
        self._limits = [mink.ConfigurationLimit(self.model)]
        self._fk_data = mujoco.MjData(self.model)

    # ---------------------------------------------------------------- forward kinematics
    def fk(self, q: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Tool-site position (3,) [m] and rotation (3, 3), world frame, for arm joints ``q`` [rad]."""
        q = check_array(q, "q", (self.spec.dof,))
        self._fk_data.qpos[:] = self._q_full
        self._fk_data.qpos[self.qpos_idx] = q
        mujoco.mj_kinematics(self.model, self._fk_data)
        return (self._fk_data.site_xpos[self.site_id].copy(),
                self._fk_data.site_xmat[self.site_id].reshape(3, 3).copy())

    def clearance(self, q: npt.ArrayLike, geoms_a: Iterable[int], geoms_b: Iterable[int], *,
                  joints: Mapping[str, float] | None = None, distmax: float = 0.05) -> float:
        """Smallest distance [m] between any geom of ``geoms_a`` and any of ``geoms_b`` (ids of the cell's
        model: the kinematic model keeps its geoms) with the arm at joints ``q`` [rad], other joints named in
        ``joints`` (e.g. the finger slides [m]) at their given positions and the rest at the model's reference,
        fixed objects where the model puts them. At most ``distmax`` (farther pairs are not measured);
        negative: penetration."""
        q = check_array(q, "q", (self.spec.dof,))
        self._fk_data.qpos[:] = self._q_full
        self._fk_data.qpos[self.qpos_idx] = q
        for name, value in (joints or {}).items():
            jid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise SceneError(f"joint '{name}' is not in the model of arm '{self.spec.name}'")
            self._fk_data.qpos[self.model.jnt_qposadr[jid]] = value
        mujoco.mj_kinematics(self.model, self._fk_data)
        best = distmax
        for a in geoms_a:
            for b in geoms_b:
                best = min(best, float(mujoco.mj_geomDistance(self.model, self._fk_data, a, b, distmax, None)))
        return best

    def _errors(self, q: np.ndarray, position: np.ndarray, rotation: np.ndarray | None,
                axis: np.ndarray | None) -> tuple[float, float]:
        pos, rot = self.fk(q)
        perr = float(np.linalg.norm(pos - position))
        if rotation is not None:
            oerr = rotation_angle(rot, rotation)
        elif axis is not None:
            oerr = float(np.arccos(np.clip(rot[:, 0] @ axis, -1.0, 1.0)))
        else:
            oerr = 0.0
        return perr, oerr

    # ---------------------------------------------------------------- solving
    def solve(
        self,
        position: npt.ArrayLike,
        rotation: npt.ArrayLike | None = None,
        *,
        axis: npt.ArrayLike | None = None,
        q0: npt.ArrayLike | None = None,
        max_iterations: int | None = None,
        restarts: int | None = None,
    ) -> IKResult:
        """Solve for a tool pose in the world frame.

        Args:
            position: target tool position (3,) [m].
            rotation: target tool rotation (3, 3); full 6-D target.
            axis: instead of ``rotation``, a world direction (3,) for the approach axis (+x).
            q0: initial guess (dof,) [rad]; defaults to the spec's ``ik_seed``. Warm-starting from the
                current joints gives smooth Cartesian paths.
            max_iterations: per attempt (default from the constructor).
            restarts: extra attempts from random configurations if the first fails.
        """
        position = check_array(position, "position", (3,))
        rot = None if rotation is None else check_array(rotation, "rotation", (3, 3))
        ax = None if axis is None else check_array(axis, "axis", (3,))
        if ax is not None:
            ax = ax / np.linalg.norm(ax)
        seed_q = np.asarray(self.spec.ik_seed if q0 is None else check_array(q0, "q0", (self.spec.dof,)))
        iters_max = self.max_iterations if max_iterations is None else max_iterations
        n_restarts = self.restarts if restarts is None else restarts

        if rot is not None:
            self._frame_task.set_position_cost(1.0)
            self._frame_task.set_orientation_cost(1.0)
            self._frame_task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(rot),
                                                                                position))
            tasks: list = [self._frame_task]
        else:
            self._frame_task.set_position_cost(1.0)
            self._frame_task.set_orientation_cost(0.0)
            self._frame_task.set_target(mink.SE3.from_translation(position))
            tasks = [self._frame_task]
            if ax is not None:
                self._axis_task.set_target(ax)
                tasks.append(self._axis_task)

        rng = np.random.default_rng(self._rng_seed)
        total_iters = 0
        best: tuple[float, np.ndarray, float, float] | None = None
        starts = [np.clip(seed_q, self.lower, self.upper)]
        for _ in range(n_restarts):
            starts.append(rng.uniform(self.lower, self.upper))
        for start in starts:
            q, iters = self._iterate(start, tasks, position, rot, ax, iters_max)
            total_iters += iters
            perr, oerr = self._errors(q, position, rot, ax)
            score = perr + 0.1 * oerr
            if best is None or score < best[0]:
                best = (score, q, perr, oerr)
            if perr <= self.position_tol and oerr <= self.orientation_tol:
                break
        assert best is not None
        _, q, perr, oerr = best
        ok_limits = bool(np.all(q >= self.lower - 1e-6) and np.all(q <= self.upper + 1e-6))
        success = perr <= self.position_tol and oerr <= self.orientation_tol and ok_limits
        reason = "" if success else (
            f"target unreachable for {self.spec.name}: residual {perr * 1000:.2f} mm, "
            f"{np.rad2deg(oerr):.2f} deg at {np.round(position, 4).tolist()}"
            + ("" if ok_limits else " (joint limits)"))
        return IKResult(success, q, perr, oerr, total_iters, reason)

    def solve_top_down(self, position: npt.ArrayLike, yaw: float, **kwargs: object) -> IKResult:
        """Tool at ``position`` [m, world], approach axis straight down, turned ``yaw`` [rad]."""
        return self.solve(position, top_down_rotation(yaw), **kwargs)  # type: ignore[arg-type]

    def _iterate(self, start: np.ndarray, tasks: list, position: np.ndarray, rot: np.ndarray | None,
                 ax: np.ndarray | None, max_iterations: int) -> tuple[np.ndarray, int]:
        q_full = self._q_full.copy()
        q_full[self.qpos_idx] = start
        self.configuration.update(q_full)
        self._posture_task.set_target(q_full)
        use_posture = True
        for it in range(1, max_iterations + 1):
            active = tasks + [self._posture_task] if use_posture else tasks
            vel = mink.solve_ik(self.configuration, active, 1.0, solver="daqp", damping=1e-9,
                                limits=self._limits)
            self.configuration.integrate_inplace(vel, 1.0)
            q = self.configuration.q[self.qpos_idx]
            perr, oerr = self._errors(q, position, rot, ax)
            if perr <= self.position_tol and oerr <= self.orientation_tol:
                return q.copy(), it
            if use_posture and perr < 1e-2:
                use_posture = False  # posture only guides the start; it would bias the converged pose
            if np.linalg.norm(vel) < 1e-9:
                break
        return self.configuration.q[self.qpos_idx].copy(), it


__all__ = [
    "IKResult",
    "IKSolver",
    "kinematic_model",
    "top_down_rotation",
]
