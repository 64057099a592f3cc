"""The Katana 6M180 of the tabletop cell: its :class:`ArmSpec`, base-frame helpers and top-down IK.

Frames:

- **world**: the cell's frame, z up, the table top is z = 0.
- **base** (robot frame, the ROS ``base_link``): the bottom plane of the Katana's base housing, body
  ``katana_base``. The practical's calibration maps camera pixels to this frame; use
  :func:`world_to_base` / :func:`base_to_world` (or :func:`base_pose`) to convert.

The chain (every joint about its local z; ``docs/reference/robots.md``, ``katana_description``)::

    J1  (0, 0, 0.2015)              J2  rpy (pi/2, 0, 0)     J3  (0.19, 0, 0)
    J4  (0.139, 0, 0) rpy (pi,0,0)  J5  (0.1523, 0, 0) rpy (pi/2, 0, -pi/2)
    tool (0, 0, -0.1505) rpy (0, pi/2, 0) from J5; tool +x is the approach axis.

With the approach axis pointing straight down, J2-J4 form a planar arm whose wrist point (J4) sits
``WRIST_TO_TOOL`` = 0.3028 m above the tool, J4 = J2 + J3 + pi/2 keeps the tool vertical, and J5 turns
the tool about the vertical: the tool's yaw is ``J1 + J5 + const``. :func:`top_down_candidates`
solves this in closed form; :func:`solve_top_down` uses those as seeds for the mink solver and keeps
only solutions verified by forward kinematics. A two-finger grasp is symmetric under yaw + pi, which
:func:`solve_top_down` exploits (``symmetric=True``) to stay inside the J5 range.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError
from lfd.robots.ik import IKResult, IKSolver, top_down_rotation
from lfd.robots.spec import ArmSpec
from lfd.sim.cell import Cell
from lfd.sim.katana_kinematics import (  # noqa: F401  (re-exported: the Katana's frames and kinematics)
    BASE_BODY,
    BASE_TO_J2,
    FOREARM,
    J4_TO_J5,
    J5_TO_TOOL,
    JOINT_LOWER,
    JOINT_UPPER,
    UPPER_ARM,
    WRIST_TO_TOOL,
    _wrap,
    base_pose,
    base_to_world,
    fk_base,
    tool_yaw,
    top_down_candidates,
    world_to_base,
)
from lfd.sim.transforms import invert_transform, make_transform, transform_points
from lfd.validation import check_array

#: Gripper command (gap between the pads [m]) when open / closed.
GRIPPER_OPEN = 0.095
GRIPPER_CLOSED = 0.0
#: The two finger slides; each opens from the centre line by half the finger gap (the gripper tendon sums them).
FINGER_JOINTS = ("katana_finger_left_joint", "katana_finger_right_joint")


def finger_joint_positions(gap: float) -> dict[str, float]:
    """Finger slide positions [m] for a finger gap of ``gap`` [m] (e.g. :data:`GRIPPER_OPEN`)."""
    return {j: 0.5 * float(gap) for j in FINGER_JOINTS}

#: Arm posture at the ``home`` keyframe: upright, leaning back behind the base, out of the overhead camera's way.
HOME_Q = (0.0, 2.0, -0.4, 0.0, 0.0)
#: A typical top-down grasp posture 0.22 m in front of the base, 0.1 m below the base plane.
IK_SEED_Q = (0.0, 0.6826, -1.7041, 0.5493, 0.0)

KATANA = ArmSpec(
    name="katana",
    joints=("katana_j1", "katana_j2", "katana_j3", "katana_j4", "katana_j5"),
    actuators=("katana_a1", "katana_a2", "katana_a3", "katana_a4", "katana_a5"),
    tool_site="katana_tool",
    base_body=BASE_BODY,
    home=HOME_Q,
    ik_seed=IK_SEED_Q,
    max_velocity=(2.21, 1.19, 1.19, 2.21, 2.21),
    gripper_actuator="katana_gripper",
    gripper_open=GRIPPER_OPEN,
    gripper_closed=GRIPPER_CLOSED,
    arm_bodies=("katana_link1",),
    obstacle_bodies=("table", "pedestal"),
    extra={"pedestal_height": 0.12, "finger_speed": 0.72},
)


def solve_top_down(
    ik: IKSolver,
    position: npt.ArrayLike,
    yaw: float,
    *,
    cell: Cell | None = None,
    frame: str = "world",
    q0: npt.ArrayLike | None = None,
    symmetric: bool = True,
) -> IKResult:
    """Top-down IK for the Katana: tool at ``position`` [m], approach axis pointing down, turned
    ``yaw`` [rad] about the vertical (``top_down_rotation(yaw)``).

    Args:
        ik: an :class:`IKSolver` built for :data:`KATANA` on the cell.
        position: target tool position (3,) in ``frame``.
        yaw: tool yaw in ``frame`` [rad]; the fingers open along ``(-sin yaw, cos yaw, 0)``.
        cell: needed to read the base pose (world frame targets). ``None`` assumes the cell's base
            pose is the one of the shipped model, read from the IK solver's own model.
        frame: ``"world"`` or ``"base"`` (Katana base frame).
        q0: preferred joints (5,) [rad] (e.g. the current ones): the closest candidate is tried first.
        symmetric: also accept ``yaw + pi`` (same two-finger grasp) when it suits J5 better.

    Returns:
        The :class:`IKResult` of the mink refinement of the best closed-form candidate, verified by
        forward kinematics; if no candidate exists, the generic solver's unreachable result.
    """
    if frame not in ("world", "base"):
        raise InvalidInputError(f"frame must be 'world' or 'base', got '{frame}'")
    pos = check_array(position, "position", (3,))
    if cell is not None:
        b2w = base_pose(cell)
    else:
        import mujoco

        d = mujoco.MjData(ik.model)
        mujoco.mj_kinematics(ik.model, d)
        bid = mujoco.mj_name2id(ik.model, mujoco.mjtObj.mjOBJ_BODY, KATANA.base_body)
        b2w = make_transform(d.xmat[bid].reshape(3, 3), d.xpos[bid])
    base_yaw = float(np.arctan2(b2w[1, 0], b2w[0, 0]))
    if frame == "world":
        pos_world, yaw_world = pos, float(yaw)
        pos_base = transform_points(invert_transform(b2w), pos[None])[0]
        yaw_base = yaw_world - base_yaw
    else:
        pos_base, yaw_base = pos, float(yaw)
        pos_world = transform_points(b2w, pos[None])[0]
        yaw_world = yaw_base + base_yaw
    cands = top_down_candidates(pos_base, yaw_base, symmetric=symmetric)
    ref = np.asarray(KATANA.ik_seed if q0 is None else check_array(q0, "q0", (5,)))
    bearing = float(np.arctan2(pos_base[1], pos_base[0]))

    def preference(c: np.ndarray) -> tuple[bool, float]:
        # Reaching forward (pan toward the target) before over the top backwards: from the backward
        # branch a vertical line down soon runs into the J2/J4 limits. Then the cheapest move from ref.
        backward = bool(np.cos(c[0] - bearing) < 0.0) and np.hypot(pos_base[0], pos_base[1]) > 1e-6
        return backward, float(np.sum(np.abs(c - ref) / np.asarray(KATANA.max_velocity)))

    cands.sort(key=preference)
    first: IKResult | None = None
    for cand in cands:
        cyaw = yaw_world + _wrap(tool_yaw(fk_base(cand)[:3, :3]) - yaw_base)  # yaw or yaw + pi
        res = ik.solve(pos_world, top_down_rotation(cyaw), q0=cand, restarts=0, max_iterations=30)
        if res.success:
            return res
        first = first or res
    if first is not None:
        return first
    return ik.solve(pos_world, top_down_rotation(yaw_world), restarts=1, max_iterations=100)


__all__ = [
    "FINGER_JOINTS",
    "BASE_TO_J2",
    "FOREARM",
    "GRIPPER_CLOSED",
    "finger_joint_positions",
    "GRIPPER_OPEN",
    "HOME_Q",
    "IK_SEED_Q",
    "J4_TO_J5",
    "J5_TO_TOOL",
    "JOINT_LOWER",
    "JOINT_UPPER",
    "KATANA",
    "UPPER_ARM",
    "WRIST_TO_TOOL",
    "base_pose",
    "base_to_world",
    "fk_base",
    "solve_top_down",
    "tool_yaw",
    "top_down_candidates",
    "world_to_base",
]
