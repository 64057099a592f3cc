"""An :class:`ArmSpec` bound to a live :class:`~lfd.sim.cell.Cell`: read joints, command servos."""

from __future__ import annotations

import mujoco
import numpy as np
import numpy.typing as npt

from lfd.errors import SceneError
from lfd.robots.spec import ArmSpec
from lfd.sim.base_frame import base2world
from lfd.sim.cell import Cell
from lfd.validation import check_array


class Arm:
    """Index bookkeeping and state access for one arm of a cell.

    Joint vectors ``q`` are ordered as ``spec.joints`` [rad].
    """

    def __init__(self, cell: Cell, spec: ArmSpec) -> None:
        self.cell = cell
        self.spec = spec
        m = cell.model
        jids = [cell.joint_id(j) for j in spec.joints]
        self.qpos_idx = np.array([m.jnt_qposadr[j] for j in jids])
        self.dof_idx = np.array([m.jnt_dofadr[j] for j in jids])
        self.act_idx = np.array([cell.actuator_id(a) for a in spec.actuators])
        if len(self.act_idx) != spec.dof:
            raise SceneError(f"arm '{spec.name}': {spec.dof} joints but {len(self.act_idx)} actuators")
        self.lower = np.array([m.jnt_range[j][0] for j in jids])
        self.upper = np.array([m.jnt_range[j][1] for j in jids])
        self.max_velocity = np.asarray(spec.max_velocity, dtype=float)
        self.tool_site_id = cell.site_id(spec.tool_site)
        self.gripper_id = cell.actuator_id(spec.gripper_actuator) if spec.gripper_actuator else None
        self.arm_geoms = cell.body_geoms(spec.arm_bodies or (spec.base_body,))
        self.obstacle_geoms = cell.body_geoms(spec.obstacle_bodies, subtree=False) if spec.obstacle_bodies \
            else set()

    # ---------------------------------------------------------------- state
    @property
    def q(self) -> np.ndarray:
        """Measured joint angles (dof,) [rad]."""
        return self.cell.data.qpos[self.qpos_idx].copy()

    @property
    def dq(self) -> np.ndarray:
        """Measured joint velocities (dof,) [rad/s]."""
        return self.cell.data.qvel[self.dof_idx].copy()

    @property
    def command(self) -> np.ndarray:
        """Current servo set-points (dof,) [rad]."""
        return self.cell.data.ctrl[self.act_idx].copy()

    def set_command(self, q: npt.ArrayLike) -> None:
        """Send joint set-points (dof,) [rad] to the position servos (clipped to the joint range)."""
        if not (isinstance(q, np.ndarray) and q.dtype == np.float64 and q.shape == (self.spec.dof,)
                and np.isfinite(q).all()):  # the control loop's rows are already valid: checked only otherwise
            q = check_array(q, "q", (self.spec.dof,))
        self.cell.data.ctrl[self.act_idx] = np.minimum(np.maximum(q, self.lower), self.upper)

    def teleport(self, q: npt.ArrayLike) -> None:
        """Set the joints to ``q`` at rest and hold them there (scene set-up and tests only)."""
        q = check_array(q, "q", (self.spec.dof,))
        self.cell.data.qpos[self.qpos_idx] = q
        self.cell.data.qvel[self.dof_idx] = 0.0
        self.set_command(q)
        mujoco.mj_forward(self.cell.model, self.cell.data)

    def tool_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Tool site position (3,) [m] and rotation (3, 3) in the world frame, from the live state."""
        return self.cell.site_pose(self.spec.tool_site)

    def camera_pose(self, camera: str) -> np.ndarray:
        """``cam2world`` (4, 4; OpenCV convention: x right, y down, z forward) of a camera mounted on the arm,
        from the joint readings through the arm's kinematics: a wrist camera's pose is proprioception.

        Raises:
            SceneError: ``camera`` is not carried by the arm (a camera fixed in the room is known only through
                its calibration).
        """
        c = self.cell.camera_id(camera)
        m = self.cell.model
        base = self.cell.body_id(self.spec.base_body)
        body = int(m.cam_bodyid[c])
        while body not in (base, 0):
            body = int(m.body_parentid[body])
        if body != base:
            raise SceneError(f"camera '{camera}' is not mounted on arm '{self.spec.name}'; its pose comes from a "
                             "calibration")
        return self.cell.camera_pose(camera)

    def base2world(self) -> tuple[np.ndarray, np.ndarray]:
        """Position (3,) [m] and rotation (3, 3) of the arm's base frame (its base body) in the world."""
        return base2world(self.cell, self.spec.base_body)

    def forward(self) -> None:
        """Recompute the derived state (poses, forces) of the current joint state: the sensors' refresh."""
        mujoco.mj_forward(self.cell.model, self.cell.data)

    def refresh_kinematics(self) -> None:
        """Recompute poses only from the current joint state (after a step they lag it by one step)."""
        mujoco.mj_kinematics(self.cell.model, self.cell.data)

    def within_limits(self, q: npt.ArrayLike, tol: float = 1e-6) -> bool:
        """True if every joint of ``q`` lies inside its range (+- ``tol`` rad)."""
        q = np.asarray(q, dtype=float)
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))

    # ---------------------------------------------------------------- gripper
    def set_gripper(self, value: float) -> None:
        """Set the gripper servo set-point (actuator units, see the spec's open/closed values)."""
        if self.gripper_id is None:
            raise SceneError(f"arm '{self.spec.name}' has no gripper actuator")
        self.cell.data.ctrl[self.gripper_id] = value

    def open_gripper(self) -> None:
        self.set_gripper(self.spec.gripper_open)

    def close_gripper(self) -> None:
        self.set_gripper(self.spec.gripper_closed)

    def tendon_length(self, name: str) -> float:
        """Length [m] of the tendon ``name`` (e.g. a gripper's finger gap: its joint sensors)."""
        t = self.cell._id(mujoco.mjtObj.mjOBJ_TENDON, name, "tendon", self.cell.model.ntendon)
        return float(self.cell.data.ten_length[t])

    def arm_contacts(self) -> list[tuple[int, int, float]]:
        """Current contacts between the arm and its obstacle bodies (table, frame...)."""
        return self.cell.contacts_between(self.arm_geoms, self.obstacle_geoms)


__all__ = [
    "Arm",
]
