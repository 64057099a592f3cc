"""The study's push in the UR-10 cell: planned before moving, checked against the DH kinematics."""

import numpy as np
import pytest

from lfd.robots.ur10 import ur10_tcp_world
from lfd.sim.transforms import rotation_angle
from lfd.tasks.ur10.cell import PushCell, PushCellConfig
from lfd.tasks.ur10.push_geometry import push_rotation
from lfd.tasks.ur10.push_primitive import PushCommand, execute_push, plan_push


@pytest.fixture(scope="module")
def ctx():
    c = PushCell(PushCellConfig("brick", "wood"))
    yield c
    c.close()


def test_push_plan_follows_the_study_geometry_and_moves_the_brick(ctx):
    pos = np.array([0.3, -0.25, ctx.catalogue.push_z])
    ctx.place(np.array([0.3, -0.25, ctx.catalogue.rest_z]), np.array([1.0, 0, 0, 0]))
    ctx.settle(0.2)
    theta = 0.6
    cmd = PushCommand(pos, theta)
    plan = plan_push(ctx.arm, ctx.ik, cmd, q_start=ctx.home, seeds=ctx.push_seeds(cmd.start))
    assert plan.success, plan.detail
    # independent truth: the UR-10 DH table, not MuJoCo
    start, end = ur10_tcp_world(plan.descent.q_path[-1]), ur10_tcp_world(plan.push.q_path[-1])
    np.testing.assert_allclose(start[:3, 3], pos - 0.1 * np.array([np.cos(theta), np.sin(theta), 0]), atol=2e-3)
    np.testing.assert_allclose(end[:3, 3], pos + 0.1 * np.array([np.cos(theta), np.sin(theta), 0]), atol=2e-3)
    assert rotation_angle(end[:3, :3], push_rotation(theta)) < np.deg2rad(1)
    line = plan.push.positions
    assert np.ptp(line[:, 2]) < 1e-3  # horizontal push line
    above = ur10_tcp_world(plan.q_above)[:3, 3]
    assert above[2] > pos[2] + 0.14
    p0 = ctx.true_centre()[0]
    res = execute_push(ctx.arm, plan)
    assert res.executed and not res.skipped and res.tool_error_m < 0.01
    ctx.settle(0.5)
    d = (ctx.true_centre()[0] - p0)[:2]
    assert d @ np.array([np.cos(theta), np.sin(theta)]) > 0.05


def test_unreachable_push_is_skipped_without_moving(ctx):
    ctx.place(np.array([0.3, -0.25, ctx.catalogue.rest_z]), np.array([1.0, 0, 0, 0]))
    q = ctx.arm.q
    cmd = PushCommand(np.array([0.9, 0.9, 0.03]), 0.8)
    plan = plan_push(ctx.arm, ctx.ik, cmd, q_start=ctx.home, seeds=ctx.push_seeds(cmd.start))
    assert not plan.success and plan.reason == "approach_ik"
    res = execute_push(ctx.arm, plan)
    assert res.skipped and res.reason == "approach_ik"
    np.testing.assert_array_equal(ctx.arm.q, q)
