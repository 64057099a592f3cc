"""Learning by doing: the prior-weighted update of a linear push model, and push-to's experience file."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from lfd.errors import DataFileError, InvalidInputError
from lfd.io.push_dataset import PushDataset, stack_pushes
from lfd.learn.push_learning import PRIOR_SAMPLES, PushLearner, prior_pushes, travel_prior
from lfd.learn.push_regression import LinearPushModel, targets

RANGE = (0.02, 0.12)


def world_pushes(n: int, seed: int = 0, noise: float = 0.0):
    """Pushes of a made-up world: the object travels 0.8 d + 1 cm along the push and 0.1 d to its left."""
    rng = np.random.default_rng(seed)
    s, t, d = rng.uniform(-0.4, 0.4, (n, 2)), rng.uniform(-np.pi, np.pi, n), rng.uniform(*RANGE, n)
    along, side = 0.8 * d + 0.01, 0.1 * d
    u, v = np.column_stack([np.cos(t), np.sin(t)]), np.column_stack([-np.sin(t), np.cos(t)])
    e = s + along[:, None] * u + side[:, None] * v + rng.normal(0, noise, (n, 2))
    return s, t, d, e


def test_the_travel_prior_moves_the_object_the_commanded_length_along_the_push():
    prior = travel_prior(RANGE)
    s, t, d, _ = world_pushes(50, seed=1)
    expected = s + d[:, None] * np.column_stack([np.cos(t), np.sin(t)])
    np.testing.assert_allclose(prior.predict(s, t, d), expected, atol=1e-9)


def test_with_no_pushes_the_learned_model_is_the_prior():
    prior = travel_prior(RANGE)
    assert PushLearner(prior).model() is prior


def test_the_update_is_least_squares_over_the_pushes_and_strength_pushes_predicted_by_the_prior():
    prior = travel_prior(RANGE)
    learner = PushLearner(prior, strength=7.0)
    s, t, d, e = world_pushes(12, seed=2, noise=0.003)
    learner.add(s[:5], t[:5], d[:5], e[:5])
    learner.add(s[5:], t[5:], d[5:], e[5:])  # two batches = one
    # independent: a weighted lstsq with the prior's own pushes (weight 7 / PRIOR_SAMPLES each) as extra rows
    ps, pt, pd = prior_pushes(RANGE)
    x = np.vstack([prior.design(s, t, d), prior.design(ps, pt, pd) * np.sqrt(7.0 / PRIOR_SAMPLES)])
    pe = prior.predict(ps, pt, pd)
    y = np.vstack([targets("push-frame", s, e, t), targets("push-frame", ps, pe, pt) * np.sqrt(7.0 / PRIOR_SAMPLES)])
    coef, *_ = np.linalg.lstsq(x, y, rcond=None)
    np.testing.assert_allclose(learner.model().coef, coef, atol=1e-9)
    assert learner.model().extra["learned_pushes"] == 12


def test_learning_from_pushes_converges_to_the_world_and_forgets_the_wrong_prior():
    prior = travel_prior(RANGE)
    ts, tt, td, te = world_pushes(200, seed=9)
    errors = []
    learner = PushLearner(prior, strength=10.0)
    s, t, d, e = world_pushes(400, seed=3, noise=0.002)
    for lo, hi in ((0, 0), (0, 5), (5, 40), (40, 400)):
        if hi > lo:
            learner.add(s[lo:hi], t[lo:hi], d[lo:hi], e[lo:hi])
        errors.append(float(np.sqrt(np.mean(np.sum((learner.model().predict(ts, tt, td) - te) ** 2, axis=1)))))
    assert errors == sorted(errors, reverse=True) and errors[0] > 0.005 and errors[-1] < 0.0015
    fitted = LinearPushModel.fit("push-frame", s, t, e, distance=d, uses_distance=True)
    np.testing.assert_allclose(learner.model().predict(ts, tt, td), fitted.predict(ts, tt, td), atol=5e-4)


def test_bad_input_to_the_learner_is_refused_with_the_reason():
    prior = travel_prior(RANGE)
    with pytest.raises(InvalidInputError, match="expected a number of pushes > 0"):
        PushLearner(prior, strength=0.0)
    s, t, d, e = world_pushes(3)
    uni = LinearPushModel.fit("push-frame", s, t, e, distance=d, uses_distance=True, objects=["ball"] * 3,
                              surfaces=["wood"] * 3)
    with pytest.raises(InvalidInputError, match="one-object linear push model"):
        PushLearner(uni)
    e[1, 0] = np.nan
    with pytest.raises(InvalidInputError, match="NaN or inf"):
        PushLearner(prior).add(s, t, d, e)
    with pytest.raises(InvalidInputError, match="expected shape"):
        PushLearner(prior).add(s, t, d, e[:2])


def fake_cycle(start, theta, distance, end, toppled=False):
    """The fields of a CycleResult that the experience file records."""
    oc = SimpleNamespace(success=True, slipped=False, toppled=toppled, stuck=False)
    return SimpleNamespace(start=np.r_[start, 0.05], end=np.r_[end, 0.05], theta=theta, distance=distance,
                           outcome=oc, executed=True, still=True, settle_s=0.4, reason="pushed",
                           track_time=np.array([0.0, 0.5]), track_pos=np.zeros((2, 3)))


def test_the_experience_file_is_a_push_dataset_that_grows_and_is_learned_from_on_reopening(tmp_path, monkeypatch):
    from lfd.tasks.ur10 import push_experience as pe

    monkeypatch.setattr(pe, "asdict", vars)  # the fake outcome is no dataclass
    path = tmp_path / "learned.h5"
    exp = pe.PushExperience(path, "brick", "wood", travel_prior(RANGE))
    s, t, d, e = world_pushes(4, seed=5)
    for k in range(4):
        exp.record(fake_cycle(s[k], t[k], d[k], e[k], toppled=k == 3), np.r_[s[k], 0], np.r_[e[k], 0],
                   goal=(0.3, 0.2), seed=0)
    assert exp.learner.n == 3  # the toppled push is recorded, not learned from
    arrays = stack_pushes(path)
    np.testing.assert_allclose(arrays.end_xy, e[:3])
    assert arrays.counts["toppled"] == 1
    again = pe.PushExperience(path, "brick", "wood", travel_prior(RANGE))
    assert again.prior_pushes == 3
    np.testing.assert_allclose(again.model().coef, exp.model().coef)
    header = json.loads(PushDataset.open(path).attrs["collection"])
    assert header == {"source": "push-to"}


def test_an_experience_file_of_another_object_is_refused_before_anything_moves(tmp_path):
    from lfd.tasks.ur10.push_experience import PushExperience

    PushExperience(tmp_path / "d.h5", "duck", "rubber", travel_prior(RANGE))
    with pytest.raises(DataFileError, match="object='duck', not 'brick'"):
        PushExperience(tmp_path / "d.h5", "brick", "rubber", travel_prior(RANGE))


def test_campaign_goals_keep_their_distance_and_the_curve_summarises_by_halves(tmp_path):
    from lfd.tasks.ur10.learning_campaign import LearnPushingConfig, draw_goal, write_curve
    from lfd.tasks.ur10.push_geometry import in_region
    from lfd.viz.push_learning_plots import plot_learning_curve

    rng = np.random.default_rng(0)
    seen = np.array([0.3, -0.2, 0.05])
    goals = np.array([draw_goal(rng, "duck", seen, 0.2) for _ in range(50)])
    assert np.all(np.linalg.norm(goals - seen[:2], axis=1) >= 0.2) and np.all(in_region(goals, 0.05 - 1e-9))
    rows = [{"goal_index": k, "goal": [0, 0], "experience_before": 5 * k, "experience_after": 5 * k + 5,
             "stop_reason": "reached" if k >= 2 else "max_pushes", "reached_true": k >= 2, "pushes": 5,
             "direct_line": 4} for k in range(4)]
    doc = write_curve(tmp_path / "c.json", LearnPushingConfig("duck", "rubber", goals=4), rows, resets=1)
    s = doc["summary"]
    assert (s["first_half_reached"], s["second_half_reached"], s["ratio_to_direct"]) == (0.0, 1.0, 1.25)
    assert json.loads((tmp_path / "c.json").read_text())["summary"]["pushes_learned"] == 20
    assert plot_learning_curve(doc, tmp_path / "c.png").stat().st_size > 1000


def test_learn_pushing_refuses_bad_options_before_anything_moves(tmp_path):
    from typer.testing import CliRunner

    from lfd.cli import app

    r = CliRunner().invoke(app, ["learn-pushing", "--object", "duck", "--surface", "rubber", "--goals", "0",
                                 "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "--goals 0: expected at least 1 goal" in r.output, r.output
    r = CliRunner().invoke(app, ["learn-pushing", "--object", "duck", "--surface", "rubber", "--model",
                                 str(tmp_path / "none.h5"), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "none.h5" in r.output and not (tmp_path / "o" / "experience.h5").exists()


def test_without_update_the_experience_records_and_learns_but_plans_with_the_prior(tmp_path, monkeypatch):
    from lfd.tasks.ur10 import push_experience as pe

    monkeypatch.setattr(pe, "asdict", vars)
    prior = travel_prior(RANGE)
    exp = pe.PushExperience(tmp_path / "x.h5", "ball", "wood", prior, update=False)
    s, t, d, e = world_pushes(2, seed=4)
    for k in range(2):
        exp.record(fake_cycle(s[k], t[k], d[k], e[k]), s[k], e[k], goal=(0.3, 0.2), seed=0)
    assert exp.model() is prior and exp.learner.n == 2 and len(PushDataset.open(tmp_path / "x.h5")) == 2


def test_collect_pushes_refuses_to_resume_into_an_experience_file(tmp_path):
    from typer.testing import CliRunner

    from lfd.cli import app
    from lfd.tasks.ur10.push_experience import PushExperience

    PushExperience(tmp_path / "exp.h5", "ball", "wood", travel_prior(RANGE))
    r = CliRunner().invoke(app, ["collect", "pushes", "--object", "ball", "--surface", "wood", "--n", "2",
                                 "--out", str(tmp_path / "exp.h5")])
    assert r.exit_code == 2 and "holds the pushes push-to made (--learn), not a collection" in r.output, r.output


def test_a_learned_model_file_keeps_what_it_learned_and_its_length_range(tmp_path):
    from lfd.io.push_models import load_push_model, save_push_model
    from lfd.learn.push_effect import DISTANCE_RANGE_META

    learner = PushLearner(travel_prior(RANGE))
    s, t, d, e = world_pushes(6, seed=8)
    learner.add(s, t, d, e)
    m = learner.model()
    back = load_push_model(save_push_model(tmp_path / "m.h5", m, meta=m.extra))
    np.testing.assert_allclose(back.predict(s, t, d), m.predict(s, t, d))
    assert back.extra["learned_pushes"] == 6 and back.extra[DISTANCE_RANGE_META] == list(RANGE)
