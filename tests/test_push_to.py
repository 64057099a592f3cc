"""Closed-loop push-to: a model trained on a known law plans exactly; the loop is fenced from ground truth;
unreachable goals are refused before anything moves; a short real closed-loop run in the UR-10 cell."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from lfd.errors import GroundTruthAccessError, UnreachableError
from lfd.learn.push_baselines import MeanTravelBaseline
from lfd.learn.push_regression import LinearPushModel
from lfd.plan.push_planner import PlannerConfig
from lfd.tasks.ur10.push_to import make_push_cell, place_start, run_push_to
from lfd.tasks.ur10.push_to_config import PushToConfig
from lfd.tasks.ur10.replanning import direct_line_count, pushes_taken_near


def _law(start, theta, distance):
    """A known linear push law in the push frame: along = 0.9 d + 0.04, side = 0.01 + 0.02 x0."""
    u = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    n = np.stack([-np.sin(theta), np.cos(theta)], axis=1)
    along = 0.9 * distance + 0.04
    side = 0.01 + 0.02 * start[:, 0]
    return start + along[:, None] * u + side[:, None] * n


@pytest.mark.parametrize("planner", ["inverse", "forward"])
def test_model_trained_on_a_known_law_reaches_the_goal_in_the_predicted_pushes(planner):
    from lfd.plan.push_planner import plan_pushes

    rng = np.random.default_rng(0)
    s = rng.uniform(-0.5, 0.5, (400, 2))
    th = rng.uniform(-np.pi, np.pi, 400)
    d = rng.uniform(0.04, 0.12, 400)
    model = LinearPushModel.fit("push-frame", s, th, _law(s, th, d), distance=d, uses_distance=True)
    cfg = PlannerConfig(distances=(0.04, 0.06, 0.08, 0.10, 0.12), distance_bounds=(0.04, 0.12), tolerance=0.01,
                        match=0.01)
    for obj, goal in (([-0.35, -0.2], [0.3, 0.1]), ([0.4, -0.3], [0.35, -0.2]), ([-0.1, 0.45], [-0.4, -0.1])):
        plan = plan_pushes(planner, model, obj, goal, config=cfg)
        assert plan.success, plan.reason
        pos = np.array(obj, dtype=float)
        for p in plan.pushes:  # execute on the true law
            pos = _law(pos[None], np.array([p.theta]), np.array([p.distance]))[0]
        assert np.linalg.norm(pos - goal) <= 0.01 + 0.01 + 1e-6
        # the fewest pushes: never fewer than the longest push allows
        reach = 0.9 * 0.12 + 0.04 + 0.02
        assert plan.n_pushes >= np.ceil((np.linalg.norm(np.subtract(goal, obj)) - 0.02) / reach)


def test_direct_line_count_rounds_up():
    assert direct_line_count(0.30, 0.15) == 2
    assert direct_line_count(0.31, 0.15) == 3
    assert direct_line_count(0.01, 0.15) == 1


def test_goal_outside_the_region_is_refused_by_the_cli():
    from lfd.cli import app

    res = CliRunner().invoke(app, ["push-to", "0.9", "0.0", "--object", "brick", "--surface", "wood"])
    assert res.exit_code == 2 and "outside the pushable region" in res.output
    res = CliRunner().invoke(app, ["push-to", "0.3", "0.0", "--object", "brick", "--surface", "wood",
                                   "--planner", "sideways"])
    assert res.exit_code == 2 and "Available planners" in res.output


@pytest.fixture(scope="module")
def brick_cell():
    ctx = make_push_cell(PushToConfig("brick", "wood", (0.3, 0.25)))
    yield ctx
    ctx.close()


# the brick on wood travels about 13.6 cm per 10 cm push and 0.9 cm more per cm of push length (a line
# fitted to the 0.5-12 cm pushes of data/push_planning/pushes*/brick_wood: 4.6 cm + 0.9 x length)
MODEL = MeanTravelBaseline(0.136, per_metre=0.9)


def test_unreachable_goal_is_refused_before_anything_moves(brick_cell):
    ctx = brick_cell
    config = PushToConfig("brick", "wood", (0.3, 0.25), start=(-0.2, -0.35), start_yaw=0.0).validate()
    place_start(ctx, config, np.random.default_rng(0))
    q0 = ctx.arm.q.copy()
    with ctx.cell.scoring():
        p0 = ctx.true_centre()[0]
    with pytest.raises(UnreachableError, match="refused before moving"):
        run_push_to(ctx, MODEL, config, np.random.default_rng(0),
                    feasible=lambda s, t, d: s[:, 1] < -0.3)  # no push may start above y = -0.3
    np.testing.assert_allclose(ctx.arm.q, q0, atol=1e-9)
    np.testing.assert_allclose(ctx.true_centre()[0], p0, atol=1e-9)


def test_a_decision_reading_the_truth_raises(brick_cell, monkeypatch):
    ctx = brick_cell
    config = PushToConfig("brick", "wood", (0.3, 0.25), start=(-0.2, -0.35), start_yaw=0.0).validate()
    place_start(ctx, config, np.random.default_rng(0))

    def cheat(threshold, rng=None):  # "vision" that looks up the true pose
        ctx.cell.body_pose("brick")

    monkeypatch.setattr(ctx.vision, "locate_now", cheat)
    with pytest.raises(GroundTruthAccessError):
        run_push_to(ctx, MODEL, config, np.random.default_rng(0))


def test_short_closed_loop_run_reaches_the_goal(brick_cell, tmp_path):
    from lfd.tasks.ur10.push_to import write_outputs

    ctx = brick_cell
    config = PushToConfig("brick", "wood", (0.05, -0.4), start=(-0.2, -0.4), start_yaw=0.0, max_pushes=4,
                          seed=2).validate()
    rng = np.random.default_rng(2)
    place_start(ctx, config, rng)
    res = run_push_to(ctx, MODEL, config, rng)
    assert res.stop_reason == "reached", res.metrics()
    assert res.reached_vision and res.final_err_true_m < 0.03 + 0.01  # vision and truth agree within 1 cm
    assert 1 <= res.pushes <= 4 and res.direct_line == 2 and res.first_plan_pushes == 2
    assert len(res.steps) == res.pushes and all(s.still for s in res.steps)
    files = write_outputs(res, tmp_path)
    m = json.loads(files["metrics"].read_text())
    for key in ("pushes", "direct_line", "first_plan_pushes", "final_err_vision_m", "final_err_true_m"):
        assert key in m
    assert files["figure"].stat().st_size > 10_000


def test_margin_feasibility_keeps_planned_positions_off_the_rim_and_the_arm():
    from lfd.plan.push_planner import plan_pushes
    from lfd.sim import ur10_scene
    from lfd.tasks.ur10.feasibility import make_feasibility, with_margin
    from lfd.tasks.ur10.push_geometry import in_region_margins

    base = make_feasibility()
    here = np.array([0.0, -0.56])  # 4 cm inside the rim: allowed as the object's own position only
    feas = with_margin(base, here, 0.05, arm_margin=0.10)
    pts = np.array([here, [0.035, -0.554], [0.0, -0.50], [0.33, 0.06], [0.36, 0.06], [0.0, 0.45]])
    ok = feas(pts, np.zeros(len(pts)), np.full(len(pts), 0.1))
    # the object itself; 3.5 cm from it and 4.5 cm inside the rim: no; 10 cm inside: yes; 33 cm and 36 cm
    # from the arm's axis (disc 25 cm + 10 cm margin): no / yes; 39 cm from the axis, 15 cm inside the rim: yes
    assert ok.tolist() == [True, False, True, False, True, True]
    assert in_region_margins(np.array([[0.0, -0.5]]), 0.1, 0.0).tolist() == [True]
    assert in_region_margins(np.array([[0.0, -0.5]]), 0.11, 0.0).tolist() == [False]
    # a plan around the arm: every position after the object's keeps the margins
    rng = np.random.default_rng(0)
    s = rng.uniform(-0.5, 0.5, (400, 2))
    th = rng.uniform(-np.pi, np.pi, 400)
    d = rng.uniform(0.04, 0.12, 400)
    model = LinearPushModel.fit("push-frame", s, th, _law(s, th, d), distance=d, uses_distance=True)
    cfg = PlannerConfig(distances=(0.04, 0.08, 0.12), distance_bounds=(0.04, 0.12))
    obj, goal = np.array([0.35, 0.25]), np.array([-0.35, 0.25])
    for planner in ("inverse", "forward"):
        plan = plan_pushes(planner, model, obj, goal, config=cfg,
                           feasible=with_margin(base, obj, 0.05, arm_margin=0.10))
        assert plan.success and plan.n_pushes >= 2
        mid = plan.path[1:-1]
        r_arm = np.linalg.norm(mid - ur10_scene.ARM_AXIS_XY, axis=1)
        assert np.all(r_arm >= ur10_scene.MIN_ARM_DISTANCE + 0.10 - 1e-9)
        assert np.all(np.linalg.norm(mid, axis=1) <= ur10_scene.PUSHABLE_RADIUS - 0.05 + 1e-9)


def test_pushes_taken_near_a_revisited_position_are_the_ones_to_avoid():
    history = [(np.array([0.10, -0.40]), (0.0, 0.05)), (np.array([0.30, -0.40]), (3.14, 0.05)),
               (np.array([0.11, -0.41]), (1.57, 0.02))]
    assert pushes_taken_near(history, [0.105, -0.405], 0.03) == [(0.0, 0.05), (1.57, 0.02)]
    assert pushes_taken_near(history, [0.20, -0.40], 0.03) == []  # nowhere near: nothing excluded
    assert pushes_taken_near(history, [0.10, -0.40], 0.0) == []  # radius 0: the rule is off
    with pytest.raises(Exception, match="revisit_radius"):
        PushToConfig("brick", "wood", (0.1, -0.4), revisit_radius=-0.01).validate()
