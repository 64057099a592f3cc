"""The online residual correction of a push model (lfd.learn.push_adaptation)."""

import numpy as np

from lfd.learn.push_adaptation import CorrectedPushModel
from lfd.learn.push_baselines import MeanTravelBaseline
from lfd.plan.push_planner import PlannerConfig, plan_pushes

BASE = MeanTravelBaseline(0.12, per_metre=0.9)  # the end is 12 cm (+0.9 per m of length) along the push


def test_without_residuals_the_base_model_is_unchanged():
    m = CorrectedPushModel(BASE)
    s, th, d = np.random.default_rng(0).uniform(-0.4, 0.4, (20, 2)), np.linspace(0, 6, 20), np.full(20, 0.08)
    np.testing.assert_allclose(m.predict(s, th, d), BASE.predict(s, th, d))
    assert m.uses_distance and m.name == BASE.name


def test_one_residual_corrects_the_same_push_by_the_shrunk_residual_and_nothing_far_away():
    m = CorrectedPushModel(BASE)
    start, theta, d = np.array([0.2, -0.3]), 0.5, 0.08
    pred = BASE.predict(start, theta, d)
    u, n = np.array([np.cos(theta), np.sin(theta)]), np.array([-np.sin(theta), np.cos(theta)])
    observed = pred - 0.02 * u + 0.05 * n  # 2 cm short, 5 cm to the left
    m.residual.add(start, theta, d, pred, observed)
    prior = m.residual.prior
    np.testing.assert_allclose(m.predict(start, theta, d), pred + (observed - pred) / (1 + prior), atol=1e-12)
    # far from the observed push (1 m away, or 90 deg off) the base model is left as it is (to 0.1 mm)
    np.testing.assert_allclose(m.predict(start + [1.0, 0.0], theta, d), BASE.predict(start + [1.0, 0.0], theta, d),
                               atol=1e-4)
    np.testing.assert_allclose(m.predict(start, theta + np.pi / 2, d), BASE.predict(start, theta + np.pi / 2, d),
                               atol=1e-4)
    # two identical observations correct by 2 / (2 + prior)
    m.residual.add(start, theta, d, pred, observed)
    np.testing.assert_allclose(m.predict(start, theta, d), pred + 2 * (observed - pred) / (2 + prior), atol=1e-12)


def test_unseen_end_is_ignored():
    m = CorrectedPushModel(BASE)
    m.residual.add([0.2, 0.2], 0.0, 0.1, [0.3, 0.2], [np.nan, np.nan])
    assert len(m.residual) == 0


def test_the_inverse_planner_plans_with_a_corrected_model_numerically():
    m = CorrectedPushModel(BASE)
    obj, goal = np.array([0.0, -0.4]), np.array([0.3, -0.4])
    pred = BASE.predict(obj, 0.0, 0.1)
    m.residual.add(obj, 0.0, 0.1, pred, pred + [0.0, 0.04])  # pushes along +x from here drift 4 cm left
    cfg = PlannerConfig(distances=(0.04, 0.08, 0.1, 0.12), tolerance=0.01, distance_bounds=(0.04, 0.12))
    for planner in ("inverse", "forward"):
        plan = plan_pushes(planner, m, obj, goal, config=cfg)
        assert plan.success, plan.reason
        end = obj
        for push in plan.pushes:
            end = m.predict(end, push.theta, push.distance)
        assert np.linalg.norm(end - goal) <= 0.01 + 0.02  # within tolerance (+ the inverse planner's 2 cm match)
