"""The predictive spread in push planning: miss probability, expected squared miss, and the plans they change."""

import json
from pathlib import Path

import numpy as np
import pytest

from lfd.plan.push_planner import PlannerConfig, aim_push, plan_forward, plan_inverse
from lfd.plan.push_spread import end_spread, expected_sq_miss, miss_probability

ROOT = Path(__file__).resolve().parents[1]


class SlideLaw:
    """A known push law: the object moves ``d`` [m] along ``theta``; the end's standard deviation is ``sd``
    [m] on both axes for pushes within ``band`` [rad] of ``noisy_theta``, ``0`` otherwise."""

    name = "slide"
    uses_distance = True

    def __init__(self, sd=0.0, noisy_theta=0.0, band=np.deg2rad(5.75)):
        self.sd, self.noisy_theta, self.band = sd, noisy_theta, band

    def predict(self, start_xy, theta, distance=None):
        s = np.atleast_2d(np.asarray(start_xy, dtype=float))
        th = np.broadcast_to(np.asarray(theta, dtype=float), (len(s),))
        d = np.broadcast_to(np.asarray(0.1 if distance is None else distance, dtype=float), (len(s),))
        out = s + d[:, None] * np.stack([np.cos(th), np.sin(th)], axis=1)
        return out[0] if np.ndim(start_xy) == 1 else out

    def predict_std(self, start_xy, theta, distance=None):
        s = np.atleast_2d(np.asarray(start_xy, dtype=float))
        th = np.broadcast_to(np.asarray(theta, dtype=float), (len(s),))
        off = np.abs((th - self.noisy_theta + np.pi) % (2 * np.pi) - np.pi)
        return np.where(off <= self.band, self.sd, 0.0)[:, None] * np.ones((1, 2))


def test_the_miss_probability_is_the_rayleigh_tail_without_bias_and_a_step_without_spread():
    sd, r = 0.02, 0.03
    # zero bias, isotropic: |e| is Rayleigh, P(|e| > r) = exp(-r^2 / (2 sd^2))
    assert miss_probability([[0.1, 0.2]], [0.1, 0.2], [[sd, sd]], r)[0] == pytest.approx(np.exp(-r**2 / (2 * sd**2)))
    assert miss_probability([[0.0, 0.02], [0.0, 0.04]], [0.0, 0.0], np.zeros((2, 2)), r).tolist() == [0.0, 1.0]
    # with bias: against sampling the Gaussian
    rng = np.random.default_rng(0)
    e = np.array([0.02, 0.01]) + sd * rng.standard_normal((40_000, 2))
    assert miss_probability([[0.02, 0.01]], [0.0, 0.0], [[sd, sd]], r)[0] == pytest.approx(
        np.mean(np.linalg.norm(e, axis=1) > r), abs=0.01)


def test_the_expected_squared_miss_is_bias_squared_plus_variance():
    got = expected_sq_miss([[0.03, 0.04], [0.0, 0.0]], [0.0, 0.0], [[0.01, 0.02], [0.0, 0.0]])
    assert got == pytest.approx([0.05**2 + 0.01**2 + 0.02**2, 0.0])
    assert end_spread(SlideLaw(0.0), np.zeros((3, 2)), np.zeros(3), np.full(3, 0.1)).shape == (3, 2)


def _cfg(spread, aim=False):
    return PlannerConfig(distances=(0.05, 0.10), distance_bounds=(0.05, 0.10), tolerance=0.03, aim=aim,
                         spread=spread, length_preference=0.0, max_expansions=2000)


@pytest.mark.parametrize("plan", [plan_forward, plan_inverse])
def test_with_zero_spread_the_plan_is_the_spread_free_plan(plan):
    law = SlideLaw(sd=0.0)
    for goal in ([0.10, 0.0], [0.25, 0.12], [-0.05, 0.22]):
        a = plan(law, [0.0, 0.0], goal, config=_cfg(False, aim=True))
        b = plan(law, [0.0, 0.0], goal, config=_cfg(True, aim=True))
        assert a.success and b.success
        assert [(p.theta, p.distance) for p in a.pushes] == [(p.theta, p.distance) for p in b.pushes]


@pytest.mark.parametrize("plan", [plan_forward, plan_inverse])
def test_with_a_large_spread_on_the_direct_push_the_planner_takes_the_other_one(plan):
    # goal 10 cm along +x: the push along 0 lands on it exactly, the next direction (11.25 deg) 2 cm off,
    # inside the 3 cm tolerance; a 5 cm spread on the direct push makes it miss more often than not
    law = SlideLaw(sd=0.05, noisy_theta=0.0)
    free = plan(law, [0.0, 0.0], [0.10, 0.0], config=_cfg(False))
    aware = plan(law, [0.0, 0.0], [0.10, 0.0], config=_cfg(True))
    assert free.n_pushes == aware.n_pushes == 1
    assert abs(np.angle(np.exp(1j * free.pushes[0].theta))) < 1e-6
    assert abs(np.angle(np.exp(1j * aware.pushes[0].theta))) == pytest.approx(2 * np.pi / 32)


def test_the_aim_avoids_the_noisy_band_only_with_the_spread():
    law = SlideLaw(sd=0.05, noisy_theta=0.0)
    kw = dict(span=np.deg2rad(12.0), distance_bounds=(0.05, 0.10))
    th0, _, miss0 = aim_push(law, [0.0, 0.0], [0.10, 0.0], 0.0, 0.10, **kw)
    th1, _, miss1 = aim_push(law, [0.0, 0.0], [0.10, 0.0], 0.0, 0.10, spread=True, **kw)
    assert miss0 == pytest.approx(0.0, abs=1e-9)
    off = abs(np.angle(np.exp(1j * th1)))
    assert off > law.band and miss1 < 0.03  # outside the noisy band, still aimed at the target


def test_the_linear_model_has_the_least_squares_predictive_spread_and_keeps_it_in_its_file(tmp_path):
    from lfd.io.push_models import load_push_model, save_push_model
    from lfd.learn.push_regression import LinearPushModel, to_push_frame

    rng = np.random.default_rng(3)
    n = 60
    s, th = rng.uniform(-0.3, 0.3, (n, 2)), rng.uniform(-np.pi, np.pi, n)
    u, v = np.stack([np.cos(th), np.sin(th)], 1), np.stack([-np.sin(th), np.cos(th)], 1)
    e = s + (0.1 + 0.01 * rng.standard_normal(n))[:, None] * u + (0.02 * rng.standard_normal(n))[:, None] * v
    m = LinearPushModel.fit("push-frame", s, th, e)
    x = np.column_stack([np.ones(n), np.cos(th), np.sin(th), s])
    res = to_push_frame(s, e, th) - x @ np.linalg.lstsq(x, to_push_frame(s, e, th), rcond=None)[0]
    sigma = np.sqrt((res**2).sum(0) / (n - 5))
    q = np.array([1.0, 1.0, 0.0, 0.0, 0.0])  # theta 0 at (0, 0): push frame = world frame
    lev = q @ np.linalg.inv(x.T @ x) @ q
    assert m.predict_std([0.0, 0.0], 0.0) == pytest.approx(sigma * np.sqrt(1 + lev), rel=1e-6)
    back = load_push_model(save_push_model(tmp_path / "m.h5", m))
    assert back.predict_std([0.0, 0.0], 0.0) == pytest.approx(m.predict_std([0.0, 0.0], 0.0))


def test_the_gp_arrays_predict_as_scikit_learn_does():
    from lfd.learn.push_regressors import SklearnPushModel

    rng = np.random.default_rng(4)
    s, th = rng.uniform(-0.3, 0.3, (25, 2)), rng.uniform(-np.pi, np.pi, 25)
    e = s + 0.1 * np.stack([np.cos(th), np.sin(th)], 1) + 0.01 * rng.standard_normal((25, 2))
    m = SklearnPushModel.fit("gp", "push-frame", s, th, e)
    q, qt = rng.uniform(-0.3, 0.3, (7, 2)), rng.uniform(-np.pi, np.pi, 7)
    x = m.design(q, qt, np.full(7, 0.1))
    mean = np.stack([est.predict(x) for est in m.estimators], 1)
    std = np.stack([est.predict(x, return_std=True)[1] for est in m.estimators], 1)
    assert m._raw(x) == pytest.approx(mean, abs=1e-9) and m._raw_std(x) == pytest.approx(std, abs=1e-9)


def test_the_push_to_model_kinds_follow_the_rule_on_the_held_out_scores():
    from lfd.tasks.ur10.push_model_choice import PUSH_TO_MODEL_KIND, best_plannable_kind

    scores = json.loads((ROOT / "docs" / "results" / "data" / "push_heldout.json").read_text())["pairs"]
    assert {pair: best_plannable_kind(p) for pair, p in scores.items()} == PUSH_TO_MODEL_KIND
