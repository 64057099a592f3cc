"""A top-down friction grasp by the Katana: lift 10 cm, hold 3 s, the block stays in the fingers."""

import numpy as np
import pytest

from lfd.control.motion import actuate_gripper, move_straight, move_to_joints, wait
from lfd.robots.arm import Arm
from lfd.robots.ik import IKSolver
from lfd.robots.katana import KATANA, solve_top_down
from lfd.sim.cell import Cell
from lfd.sim.katana_scene import BLOCKS, grasp_tool_height, grasp_yaw


@pytest.fixture(scope="module")
def rig():
    cell = Cell.load("katana")
    return cell, Arm(cell, KATANA), IKSolver(cell, KATANA)


def block_in_tool(cell, arm, name):
    """Block position in the tool frame (3,) [m]."""
    tool_pos, tool_rot = arm.tool_pose()
    return tool_rot.T @ (cell.body_pose(name).position - tool_pos)


def grasp_lift_hold(rig, name):
    cell, arm, ik = rig
    cell.reset("home")
    # the MJCF has no weld or mocap: the block can only be held by contact friction
    assert cell.model.neq == 1 and cell.model.nmocap == 0
    block = cell.body_pose(name)
    z_grasp = grasp_tool_height(name)
    above = np.array([block.position[0], block.position[1], z_grasp + 0.06])
    sol = solve_top_down(ik, above, grasp_yaw(name, block.yaw), cell=cell)
    assert sol.success, sol.reason
    assert move_to_joints(arm, sol.q).success
    rot = ik.fk(sol.q)[1]
    assert move_straight(arm, ik, [above[0], above[1], z_grasp], rot).success
    actuate_gripper(arm, KATANA.gripper_closed, 0.8)
    in_hand = block_in_tool(cell, arm, name)
    z0 = cell.body_pose(name).position[2]
    lift = move_straight(arm, ik, [above[0], above[1], z_grasp + 0.10], rot)
    assert lift.success, lift.reason
    wait(arm, 3.0)
    slip = np.linalg.norm(block_in_tool(cell, arm, name) - in_hand)
    rise = cell.body_pose(name).position[2] - z0
    return slip, rise


@pytest.mark.parametrize("name", sorted(BLOCKS))
def test_grasp_lift_hold(rig, name):
    slip, rise = grasp_lift_hold(rig, name)
    assert slip < 1.0e-3, f"{name}: slip {slip * 1000:.2f} mm"  # README: 0.26-0.53 mm; a 1 mm slip is a regression
    assert rise > 0.095  # lifted with the gripper (10 cm), still well above the table
