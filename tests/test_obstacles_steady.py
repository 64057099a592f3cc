"""Pushes near obstacles: joint paths slowed for the servos (against hand values), the push refused when its
line needs fast joints, and the clear first push that lands nearest a plan's next position."""

import numpy as np

from lfd.control.motion import CartesianPlan
from lfd.learn.push_baselines import MeanTravelBaseline
from lfd.tasks.ur10.push_obstacles import SKIP_JOINT_SWEEP, clear_first_push, joint_step, slowed, steady_plan
from lfd.tasks.ur10.push_primitive import PushCommand, PushPlan


def _line(q0: float, q1: float, n: int) -> CartesianPlan:
    q = np.linspace(q0, q1, n)[:, None] * np.ones((1, 6))
    pos = np.column_stack([np.linspace(0.0, 0.15, n), np.zeros(n), np.zeros(n)])
    return CartesianPlan(True, q, pos)


def _plan(push_step: float) -> PushPlan:
    cmd = PushCommand(np.array([0.3, 0.0, 0.03]), 0.0, 0.1)
    return PushPlan(True, cmd, push=_line(0.0, push_step * 10, 11), retreat=_line(0.0, 0.12, 11))


def test_a_path_is_slowed_to_the_joint_step_with_the_same_ends():
    q = np.array([[0.0, 0.0], [0.03, -0.03], [0.06, -0.03]])
    assert joint_step(q) == 0.03
    s = slowed(q, 0.01)
    assert joint_step(s) <= 0.01 + 1e-12
    np.testing.assert_allclose(s[[0, -1]], q[[0, -1]])
    assert len(s) == 7  # two segments of 0.03 at 0.01 per set-point
    np.testing.assert_allclose(s[3], q[1])  # the corner is kept
    assert slowed(q, 0.05) is not None and len(slowed(q, 0.05)) == 3


def test_the_retreat_is_slowed_and_a_fast_push_line_refused():
    plan, why = steady_plan(_plan(0.01), max_push_step=0.014, max_retreat_step=0.006)
    assert why == ""
    assert plan.retreat is not None and joint_step(plan.retreat.q_path) <= 0.006 + 1e-12
    np.testing.assert_allclose(plan.retreat.positions[-1], [0.15, 0.0, 0.0])
    assert len(plan.retreat.positions) == len(plan.retreat.q_path) == 21
    assert steady_plan(_plan(0.02), max_push_step=0.014)[1] == SKIP_JOINT_SWEEP


def test_the_clear_first_push_lands_nearest_the_target_or_is_none():
    model = MeanTravelBaseline(0.10)  # every push moves the object 10 cm along its direction
    thetas = np.linspace(0, 2 * np.pi, 16, endpoint=False)

    def clear(s, th, d):  # the straight push along +x is blocked
        return np.abs(np.angle(np.exp(1j * np.asarray(th)))) > 0.1

    target = np.array([0.1, 0.0])
    th, d = clear_first_push(model, np.zeros(2), target, thetas, [0.1], clear, within=0.05)
    assert abs(abs(th if th < np.pi else th - 2 * np.pi) - 2 * np.pi / 16) < 1e-9  # a neighbour of 0
    assert clear_first_push(model, np.zeros(2), target, thetas, [0.1], clear, within=0.01) is None
