"""One real push in the UR-10 cell: the study's pre-push pose, then a straight line through the brick."""

import numpy as np
import pytest

from lfd.control.motion import move_straight, move_to_joints, wait
from lfd.robots.arm import Arm
from lfd.robots.ur10 import UR10, UR10IKSolver
from lfd.sim.cell import Cell
from lfd.sim.ur10_scene import OBJECTS, object_on_table, park_objects, set_table_surface
from lfd.tasks.ur10.push_geometry import push_pose


def _push(name: str, surface: str, xy: tuple[float, float], theta: float, speed: float) -> np.ndarray:
    cell = Cell.load("ur10")
    arm, ik = Arm(cell, UR10), UR10IKSolver(cell)
    set_table_surface(cell, surface)
    park_objects(cell, keep=name)
    obj = OBJECTS[name]
    cell.set_object_pose(name, [xy[0], xy[1], obj.rest_z], 0.0)
    z = obj.push_z
    d = np.array([np.cos(theta), np.sin(theta)])
    pre, rot = push_pose(*(np.asarray(xy) - 0.1 * d), z, theta)
    above = ik.solve(pre + [0.0, 0.0, 0.1], rot).raise_if_failed()
    assert move_to_joints(arm, above.q).success
    assert move_straight(arm, ik, pre, rot, speed=0.2).success
    start = cell.body_pose(name).position.copy()
    res = move_straight(arm, ik, np.r_[np.asarray(xy) + 0.1 * d, z], rot, speed=speed)
    assert res.success, res.reason
    assert move_straight(arm, ik, np.r_[np.asarray(xy) + 0.1 * d, z + 0.15], rot, speed=0.2).success
    wait(arm, 1.0)
    assert object_on_table(cell, name)
    return cell.body_pose(name).position - start


def test_push_brick_moves_in_push_direction() -> None:
    theta = 2.0
    moved = _push("brick", "wood", (0.3, 0.35), theta, speed=0.1)
    dist = np.linalg.norm(moved[:2])
    heading = np.arctan2(moved[1], moved[0])
    assert 0.07 < dist < 0.2
    assert abs((heading - theta + np.pi) % (2 * np.pi) - np.pi) < np.deg2rad(30)


@pytest.mark.slow
def test_push_ball_rolls_farther_on_wood() -> None:
    wood = np.linalg.norm(_push("ball", "wood", (0.3, 0.35), 2.0, speed=0.2)[:2])
    rubber = np.linalg.norm(_push("ball", "rubber", (0.3, 0.35), 2.0, speed=0.2)[:2])
    assert wood > rubber > 0.1
