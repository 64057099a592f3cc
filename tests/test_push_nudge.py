"""Nudges (the tool stopping before the object's centre) and the planners' kinematic screen."""

import numpy as np
import pytest

from lfd.errors import InvalidInputError
from lfd.learn.push_effect import DEFAULT_PUSH_DISTANCE, DISTANCE_RANGE_META, MIN_PUSH_DISTANCE
from lfd.learn.push_regression import LinearPushModel, check_inputs
from lfd.tasks.ur10.cycle import CycleSettings, plan_cycle_push, run_cycle
from lfd.tasks.ur10.feasibility import kinematic_feasibility
from lfd.tasks.ur10.push_geometry import push_rotation, push_rotations
from lfd.tasks.ur10.push_primitive import PushCommand, check_push_distance
from lfd.tasks.ur10.push_to import make_push_cell, place_start
from lfd.tasks.ur10.push_to_config import PushToConfig, plan_distances


def test_push_rotations_are_the_push_rotation_of_each_direction():
    th = np.linspace(-4.0, 7.0, 13)
    np.testing.assert_allclose(push_rotations(th), np.stack([push_rotation(t) for t in th]), atol=1e-12)


def test_push_lengths_down_to_the_nudge_limit_are_accepted_and_below_refused():
    cmd = PushCommand(np.array([0.3, 0.2, 0.025]), 0.0, -0.03)
    assert check_push_distance(cmd) == -0.03
    np.testing.assert_allclose(cmd.end, [0.27, 0.2, 0.025])  # the tool stops 3 cm before the centre
    for bad in (MIN_PUSH_DISTANCE - 0.01, float("nan")):
        with pytest.raises(InvalidInputError, match="push length"):
            check_push_distance(PushCommand(cmd.position, 0.0, bad))
    with pytest.raises(InvalidInputError, match="push line"):  # 5 cm behind, 4 cm short: a 1 cm line
        check_push_distance(PushCommand(cmd.position, 0.0, -0.04, approach_offset=0.05))
    s, t, d, _ = check_inputs([0.0, 0.0], 0.0, MIN_PUSH_DISTANCE)
    assert d[0] == MIN_PUSH_DISTANCE
    with pytest.raises(InvalidInputError, match="push lengths"):
        check_inputs([0.0, 0.0], 0.0, MIN_PUSH_DISTANCE - 0.001)


def _model(extra: dict | None, uses_distance: bool = True) -> LinearPushModel:
    rng = np.random.default_rng(0)
    s, th = rng.uniform(-0.4, 0.4, (30, 2)), rng.uniform(-np.pi, np.pi, 30)
    d = rng.uniform(-0.04, 0.12, 30)
    u = np.stack([np.cos(th), np.sin(th)], axis=1)
    m = LinearPushModel.fit("push-frame", s, th, s + (0.05 + 0.8 * d)[:, None] * u, distance=d,
                            uses_distance=uses_distance)
    m.extra = extra or {}
    return m


def test_planning_lengths_stay_inside_the_models_training_range():
    assert plan_distances(_model({DISTANCE_RANGE_META: [-0.05, 0.12]}))[0] == -0.04
    assert min(plan_distances(_model({DISTANCE_RANGE_META: [0.005, 0.12]}))) == 0.005
    assert min(plan_distances(_model({}))) >= 0.0  # no recorded range: no nudges
    assert plan_distances(_model({}, uses_distance=False)) == (DEFAULT_PUSH_DISTANCE,)
    with pytest.raises(InvalidInputError, match="training range"):
        plan_distances(_model({DISTANCE_RANGE_META: [0.5, 0.6]}))


@pytest.fixture(scope="module")
def brick_ctx():
    ctx = make_push_cell(PushToConfig("brick", "wood", (0.3, 0.25)))
    yield ctx
    ctx.close()


def test_the_kinematic_screen_agrees_with_the_motion_planner(brick_ctx):
    """The screen against the real planner (``plan_push`` from the cycle's seeds) on seeded pushes over
    the table, at several lengths; it must never pass a push whose pre-push pose has no IK."""
    rng = np.random.default_rng(7)
    xy = rng.uniform(-0.55, 0.55, (40, 2))
    th = rng.uniform(0.0, 2 * np.pi, 40)
    d = rng.choice([-0.04, 0.02, 0.12], 40)
    screen = kinematic_feasibility(brick_ctx)(xy, th, d)
    plans = [plan_cycle_push(brick_ctx, p, t, dd, CycleSettings()) for p, t, dd in zip(xy, th, d, strict=True)]
    real = np.array([p.success for p in plans])
    assert 0.2 < real.mean() < 0.9  # a sample with both verdicts
    assert np.mean(screen == real) >= 0.9
    assert not any(s for s, p in zip(screen, plans, strict=True) if p.reason == "approach_ik")


def test_the_cached_screen_matches_the_exact_one_and_is_monotone_in_length(brick_ctx):
    rng = np.random.default_rng(8)
    xy = np.round(rng.uniform(-0.55, 0.55, (200, 2)), 2)  # on the cache's 1 cm cells
    th = np.deg2rad(rng.integers(0, 360, 200).astype(float))  # and its 1 deg directions
    exact, cached = kinematic_feasibility(brick_ctx), kinematic_feasibility(brick_ctx, cache_m=0.01)
    for d in (-0.04, 0.05, 0.12):
        dd = np.full(200, d)
        np.testing.assert_array_equal(cached(xy, th, dd), exact(xy, th, dd))
        np.testing.assert_array_equal(cached(xy, th, dd), exact(xy, th, dd))  # from the memo now
    short, long = exact(xy, th, np.full(200, -0.04)), exact(xy, th, np.full(200, 0.12))
    assert np.all(short[long]) and short.sum() > long.sum() > 0  # a line that goes farther goes less far too


def test_a_nudge_moves_the_brick_less_than_a_push_through_its_centre(brick_ctx):
    ctx = brick_ctx
    moved = {}
    for d in (-0.03, 0.05):
        config = PushToConfig("brick", "wood", (0.3, 0.25), start=(-0.2, -0.4), start_yaw=0.0).validate()
        rng = np.random.default_rng(3)
        place_start(ctx, config, rng)
        with ctx.cell.ground_truth_fence():
            det = ctx.vision.locate_now(ctx.threshold, rng)
            c = run_cycle(ctx, det, 0.0, d, rng)
        assert c.executed, c.reason
        moved[d] = float(np.linalg.norm(c.end[:2] - det.position[:2]))
    assert 0.005 < moved[-0.03] < 0.035 < moved[0.05]


def test_the_screen_judges_pushes_up_to_its_sampled_length(brick_ctx):
    rng = np.random.default_rng(9)
    xy, th = rng.uniform(-0.5, 0.5, (100, 2)), rng.uniform(0.0, 2 * np.pi, 100)
    d = np.full(100, 0.15)
    assert not kinematic_feasibility(brick_ctx)(xy, th, d).any()  # beyond the default 12 cm: never passed
    longer = kinematic_feasibility(brick_ctx, ahead=0.2)(xy, th, d)
    assert longer.any() and np.all(kinematic_feasibility(brick_ctx, ahead=0.2)(xy, th, np.full(100, 0.05))[longer])
