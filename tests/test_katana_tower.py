"""The cell is sized for the practical: all five blocks stack into one tower with top-down grasps."""

import numpy as np
import pytest

from lfd.control.motion import actuate_gripper, move_straight, move_to_joints, wait
from lfd.robots.arm import Arm
from lfd.robots.ik import IKSolver
from lfd.robots.katana import KATANA, solve_top_down
from lfd.sim.cell import Cell
from lfd.sim.katana_scene import (
    TOWER_ORDER,
    block_info,
    grasp_tool_height,
    grasp_yaw,
    radial_yaw,
    tower_heights,
    tower_spot_position,
    transit_height,
)


def _ok(result):
    assert result.success, result.reason


@pytest.mark.slow
def test_build_full_tower_top_down():
    cell = Cell.load("katana")
    arm, ik = Arm(cell, KATANA), IKSolver(cell, KATANA)
    spot = tower_spot_position(cell)
    place_yaw = radial_yaw(cell, spot)  # fingers open tangentially, clear of the pedestal
    for name, support in zip(TOWER_ORDER, tower_heights(), strict=True):
        info, block = block_info(name), cell.body_pose(name)
        z_carry = transit_height(name, support)
        sol = solve_top_down(ik, [*block.position[:2], z_carry], grasp_yaw(name, block.yaw), cell=cell, q0=arm.q)
        _ok(sol)
        _ok(move_to_joints(arm, sol.q))
        rot = ik.fk(sol.q)[1]
        _ok(move_straight(arm, ik, [*block.position[:2], grasp_tool_height(name)], rot))
        actuate_gripper(arm, KATANA.gripper_closed, 0.8)
        _ok(move_straight(arm, ik, [*block.position[:2], z_carry], rot))
        sol = solve_top_down(ik, [*spot[:2], z_carry], place_yaw, cell=cell, q0=arm.q)
        _ok(sol)
        _ok(move_to_joints(arm, sol.q))
        rot = ik.fk(sol.q)[1]
        _ok(move_straight(arm, ik, [*spot[:2], support + info.grasp_height + 0.003], rot, speed=0.03))
        actuate_gripper(arm, KATANA.gripper_open, 0.6)
        _ok(move_straight(arm, ik, [*spot[:2], z_carry], rot))
    _ok(move_to_joints(arm, KATANA.home))
    wait(arm, 5.0)
    for name, support in zip(TOWER_ORDER, tower_heights(), strict=True):
        pos = cell.body_pose(name).position
        assert np.linalg.norm(pos[:2] - spot[:2]) < 5e-3, name
        assert abs(pos[2] - support - block_info(name).rest_z) < 3e-3, name
