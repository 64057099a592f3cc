"""IK and motion primitives on the tiny 3-joint arm, checked against an independent FK."""

import numpy as np
import pytest

from lfd.control.motion import min_jerk, move_straight, move_to_joints, plan_straight
from lfd.errors import UnreachableError
from lfd.robots.arm import Arm
from lfd.robots.ik import IKSolver, top_down_rotation
from lfd.robots.spec import ArmSpec
from lfd.sim.cell import Cell

SPEC = ArmSpec(name="tiny", joints=("j1", "j2", "j3"), actuators=("a1", "a2", "a3"), tool_site="tool",
               base_body="base", home=(0.0, 0.5, -1.0), ik_seed=(0.0, 0.5, -1.0), max_velocity=(1.0, 1.0, 1.0),
               arm_bodies=("l1",), obstacle_bodies=("table",))


def tiny_fk(q):
    """Independent FK of the tiny arm: base at z 0.05, shoulder 0.1 above, links 0.25 and 0.2."""
    q1, q2, q3 = q
    r = 0.25 * np.cos(q2) + 0.2 * np.cos(q2 + q3)
    z = 0.15 + 0.25 * np.sin(q2) + 0.2 * np.sin(q2 + q3)
    return np.array([r * np.cos(q1), r * np.sin(q1), z])


@pytest.fixture
def setup(tiny_arm_xml):
    cell = Cell.from_xml_string(tiny_arm_xml)
    yield cell, Arm(cell, SPEC), IKSolver(cell, SPEC)
    cell.close()


def test_fk_matches_independent_chain(setup):
    _, _, ik = setup
    for q in np.random.default_rng(0).uniform(-1, 1, (20, 3)):
        np.testing.assert_allclose(ik.fk(q)[0], tiny_fk(q), atol=1e-9)


def test_ik_position_targets_verified_by_independent_fk(setup):
    _, _, ik = setup
    rng = np.random.default_rng(1)
    for _ in range(30):
        q = rng.uniform([-2.5, 0.0, -2.0], [2.5, 1.5, -0.2])
        res = ik.solve(tiny_fk(q))
        assert res.success, res.reason
        assert np.linalg.norm(tiny_fk(res.q) - tiny_fk(q)) < 1e-3


def test_unreachable_target_is_reported_with_residual(setup):
    _, _, ik = setup
    res = ik.solve([1.5, 0.0, 0.2])
    assert not res.success
    assert res.position_error_m > 0.5
    assert "unreachable" in res.reason
    with pytest.raises(UnreachableError):
        res.raise_if_failed()


def test_top_down_rotation_points_the_approach_axis_down():
    for yaw in (0.0, 1.0, -2.0):
        r = top_down_rotation(yaw)
        np.testing.assert_allclose(r[:, 0], [0, 0, -1], atol=1e-12)
        assert np.arctan2(r[1, 1], r[0, 1]) == pytest.approx(yaw + np.pi / 2)


def test_min_jerk_profile_boundaries():
    s = np.linspace(0, 1, 101)
    y = min_jerk(s)
    assert y[0] == 0 and y[-1] == 1 and np.all(np.diff(y) >= 0)


def test_move_to_joints_reaches_target_within_speed_limit(setup):
    cell, arm, _ = setup
    speeds = []
    res = move_to_joints(arm, [0.8, 0.9, -1.4], speed_scale=0.5, observer=lambda c: speeds.append(arm.dq))
    assert res.success, res.reason
    np.testing.assert_allclose(arm.q, [0.8, 0.9, -1.4], atol=2e-3)
    assert np.max(np.abs(speeds)) < 0.5 * 1.2  # servo lag may overshoot the profile slightly


def test_move_straight_follows_a_line(setup):
    cell, arm, ik = setup
    move_to_joints(arm, [0.5, 0.7, -1.2])
    p0 = arm.tool_pose()[0]
    goal = p0 + np.array([0.05, 0.0, -0.05])
    trace = []
    res = move_straight(arm, ik, goal, position_only=True, speed=0.05,
                        observer=lambda c: trace.append(arm.tool_pose()[0]))
    assert res.success, res.reason
    assert res.final_error < 2e-3
    trace = np.array(trace)
    direction = (goal - p0) / np.linalg.norm(goal - p0)
    off_line = np.linalg.norm(np.cross(trace - p0, direction), axis=1)
    assert off_line.max() < 3e-3


def test_unplannable_line_is_refused_before_moving(setup):
    cell, arm, ik = setup
    q_before = arm.q
    plan = plan_straight(arm, ik, [1.5, 0, 0.2], position_only=True)
    assert not plan.success and "not feasible" in plan.reason
    res = move_straight(arm, ik, [1.5, 0, 0.2], position_only=True)
    assert not res.success and res.duration_s == 0.0
    np.testing.assert_allclose(arm.q, q_before)


def test_collision_with_table_aborts_the_motion(setup):
    cell, arm, _ = setup
    res = move_to_joints(arm, [0.5, 0.0, -2.4])
    assert not res.success
    assert "collision" in res.reason and "table" in res.reason
