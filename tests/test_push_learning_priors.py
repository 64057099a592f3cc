"""Priors for an object no model has seen: its measured shape, the shape prior, the object's own first pushes."""

from __future__ import annotations

import importlib
from pathlib import Path

import numpy as np
import pytest

from lfd.errors import DataFileError, InvalidInputError
from lfd.learn.push_learning import PushLearner, travel_prior
from lfd.learn.push_priors import ShapePrior, leave_one_object_out
from lfd.learn.push_regression import LinearPushModel
from lfd.perception.object_shape import measure_shape, median_shape

RANGE = (0.02, 0.12)


def box_points(length: float, width: float, height: float, yaw: float, n: int = 3000, seed: int = 0) -> np.ndarray:
    """Points (n, 3) on the top and sides of a box standing on the table, turned by ``yaw`` about z."""
    rng = np.random.default_rng(seed)
    u = rng.uniform(-0.5, 0.5, (n, 3)) * [length, width, height] + [0, 0, height / 2]
    face = rng.integers(0, 3, n)  # top, a long side, a short side
    u[face == 0, 2] = height
    u[face == 1, 1] = np.sign(u[face == 1, 1]) * width / 2
    u[face == 2, 0] = np.sign(u[face == 2, 0]) * length / 2
    c, s = np.cos(yaw), np.sin(yaw)
    return np.column_stack([c * u[:, 0] - s * u[:, 1] + 0.3, s * u[:, 0] + c * u[:, 1] - 0.2, u[:, 2]])


def test_a_box_s_shape_is_measured_whatever_its_yaw():
    for yaw in (0.0, 0.7, 2.0):
        sh = measure_shape(box_points(0.14, 0.08, 0.04, yaw, seed=int(yaw * 10)))
        np.testing.assert_allclose([sh.length, sh.width, sh.height], [0.14, 0.08, 0.04], rtol=0.05)
        assert sh.aspect == pytest.approx(1.75, rel=0.08) and sh.footprint == pytest.approx(0.11, rel=0.05)
    med = median_shape([measure_shape(box_points(0.1, 0.05, 0.05, 0.3, seed=k)) for k in range(3)])
    assert med.length == pytest.approx(0.1, rel=0.05)
    with pytest.raises(InvalidInputError, match="need 20"):
        measure_shape(np.zeros((5, 3)))


def shaped_world(footprint: float, n: int, seed: int):
    """Pushes of a made-up world where the object's travel grows with its footprint: along = d + 0.5 footprint."""
    rng = np.random.default_rng(seed)
    s, t, d = rng.uniform(-0.4, 0.4, (n, 2)), rng.uniform(-np.pi, np.pi, n), rng.uniform(*RANGE, n)
    along = d + 0.5 * footprint
    e = s + along[:, None] * np.column_stack([np.cos(t), np.sin(t)])
    return s, t, d, e


def fit_on(footprints, ridge):
    rows = [shaped_world(fp, 60, k) for k, fp in enumerate(footprints)]
    s, t, d, e = (np.vstack([r[i] for r in rows]) if i in (0, 3) else np.concatenate([r[i] for r in rows])
                  for i in range(4))
    shape = np.repeat([[fp, 0.05, 1.0 + fp] for fp in footprints], 60, axis=0)
    names = np.repeat([f"o{k}" for k in range(len(footprints))], 60)
    return (s, t, d, e, shape, names), ShapePrior.fit(s, t, d, e, shape, names, ridge=ridge)


def test_the_shape_prior_maps_other_objects_pushes_to_a_new_shape_and_pooling_cannot():
    _, prior = fit_on([0.06, 0.08, 0.10], ridge=1e-6)
    s, t, d, e = shaped_world(0.12, 40, seed=9)  # a bigger object than any trained on
    new = prior.at([0.12, 0.05, 1.12])
    assert isinstance(new, LinearPushModel) and new.categories is None
    np.testing.assert_allclose(new.predict(s, t, d), e, atol=1e-6)
    _, pooled = fit_on([0.06, 0.08, 0.10], ridge=np.inf)
    err = np.linalg.norm(pooled.at([0.12, 0.05, 1.12]).predict(s, t, d) - e, axis=1)
    assert np.mean(err) == pytest.approx(0.5 * (0.12 - 0.08), abs=0.002)  # the pooled model: the mean object's travel
    # a learner updates it like any prior
    learner = PushLearner(new)
    learner.add(s[:5], t[:5], d[:5], e[:5])
    np.testing.assert_allclose(learner.model().predict(s, t, d), e, atol=1e-6)


def test_pooling_is_the_least_squares_model_of_all_training_pushes():
    (s, t, d, e, shape, names), pooled = fit_on([0.06, 0.08, 0.10], ridge=np.inf)
    ref = LinearPushModel.fit("push-frame", s, t, e, distance=d, uses_distance=True)
    np.testing.assert_allclose(pooled.at([0.2, 0.1, 3.0]).coef, ref.coef, atol=1e-12)
    loo = leave_one_object_out(s, t, d, e, shape, names, ridge=1e-6)
    assert set(loo) == {"o0", "o1", "o2"} and max(loo.values()) < 1e-5  # linear in the shape: exact
    with pytest.raises(InvalidInputError, match="ridge -1"):
        ShapePrior.fit(s, t, d, e, shape, names, ridge=-1.0)
    with pytest.raises(InvalidInputError, match="footprint"):
        ShapePrior.fit(s, t, d, e, shape[:, :2], names)


def test_a_learner_given_another_prior_keeps_the_pushes_it_learned():
    s, t, d, e = shaped_world(0.1, 20, seed=3)
    other = LinearPushModel.fit("push-frame", s[:5] + 0.01, t[:5], e[:5], distance=d[:5], uses_distance=True)
    a = PushLearner(travel_prior(RANGE))
    a.add(s, t, d, e)
    b = PushLearner(other)
    b.add(s, t, d, e)
    moved = a.with_prior(other)
    assert moved.n == 20
    np.testing.assert_allclose(moved.model().coef, b.model().coef, atol=1e-12)
    with pytest.raises(InvalidInputError, match="design columns"):
        a.with_prior(LinearPushModel.fit("push-frame", s, t, e))


def test_campaigns_with_one_seed_get_one_goal_sequence_wherever_the_object_is():
    from lfd.tasks.ur10.learning_campaign import STREAM_GOAL, campaign_rng, draw_goal

    def goals(seen):
        return [draw_goal(campaign_rng(4, STREAM_GOAL, k), "slab", np.array(seen), 0.15) for k in range(8)]

    a, b = goals([0.9, 0.9, 0.02]), goals([-0.9, -0.9, 0.02])  # two corners, far from the region's goals
    assert a == b and len(set(a)) == 8
    assert goals([0.9, 0.9, 0.02]) != [draw_goal(campaign_rng(5, STREAM_GOAL, k), "slab", np.array([0.9, 0.9, 0.0]),
                                                 0.15) for k in range(8)]


def experience_file(path, object_name, surface, n=12):
    """A push dataset of ``n`` made-up pushes (through the experience file's writer)."""
    from types import SimpleNamespace

    from lfd.tasks.ur10 import push_experience as pe

    exp = pe.PushExperience(path, object_name, surface, travel_prior(RANGE))
    s, t, d, e = shaped_world(0.08, n, seed=1)
    oc = SimpleNamespace(success=True, slipped=False, toppled=False, stuck=False)
    for k in range(n):
        cyc = SimpleNamespace(start=np.r_[s[k], 0.02], end=np.r_[e[k], 0.02], theta=t[k], distance=d[k], outcome=oc,
                              executed=True, still=True, settle_s=0.4, reason="pushed", track_time=np.zeros(1),
                              track_pos=np.zeros((1, 3)))
        exp.record(cyc, np.r_[s[k], 0], np.r_[e[k], 0], goal=(0.3, 0.2), seed=0)
    return path, (s, t, d, e)


def test_the_own_prior_takes_the_first_pushes_of_the_object_s_own_dataset(tmp_path, monkeypatch):
    from lfd.tasks.ur10 import push_experience as pe
    from lfd.tasks.ur10.prior_sources import own_first_pushes, shape_prior_from_datasets

    monkeypatch.setattr(pe, "asdict", vars)
    path, (s, t, d, e) = experience_file(tmp_path / "own.h5", "slab", "wood")
    own = own_first_pushes(path, object_name="slab", surface="wood", k=4)
    np.testing.assert_allclose(own.end_xy, e[:4])
    exp = pe.PushExperience(tmp_path / "exp.h5", "slab", "wood", travel_prior(RANGE), own=own)
    assert exp.own_pushes == 4 and exp.learner.n == 4 and len(exp.dataset) == 0  # learned, not written
    with pytest.raises(DataFileError, match="expected the brick on wood"):
        own_first_pushes(path, object_name="brick", surface="wood", k=4)
    with pytest.raises(DataFileError, match="need 40"):
        own_first_pushes(path, object_name="slab", surface="wood", k=40)
    with pytest.raises(InvalidInputError, match="pushes of the slab itself"):
        shape_prior_from_datasets([path], new_object="slab", surface="wood")
    with pytest.raises(DataFileError, match="expected 'rubber'"):
        shape_prior_from_datasets([path], new_object="can", surface="rubber")


def test_learn_pushing_refuses_a_prior_without_its_data_before_anything_moves(tmp_path):
    from typer.testing import CliRunner

    from lfd.cli import app

    base = ["learn-pushing", "--object", "slab", "--surface", "wood", "--out", str(tmp_path / "o")]
    r = CliRunner().invoke(app, [*base, "--prior", "own"])
    assert r.exit_code == 2 and "expected one --prior-data file of the slab's pushes, got 0" in r.output, r.output
    r = CliRunner().invoke(app, [*base, "--prior", "shape"])
    assert r.exit_code == 2 and "give the other objects' push datasets" in r.output, r.output
    r = CliRunner().invoke(app, [*base, "--prior", "guess"])
    assert r.exit_code == 2 and "guess" in r.output and "travel" in r.output, r.output
    assert not (tmp_path / "o" / "experience.h5").exists()


def test_push_to_learns_from_the_prior_learn_pushing_uses_mapped_through_the_shape_it_measures(tmp_path, monkeypatch):
    import json
    from types import SimpleNamespace

    from typer.testing import CliRunner

    from lfd.cli import app
    from lfd.perception.object_shape import ObjectShape
    from lfd.tasks.ur10 import prior_sources as ps
    pt = importlib.import_module("lfd.tasks.ur10.push_to")

    _, prior = fit_on([0.06, 0.08, 0.10], ridge=1e-6)
    seen = ObjectShape(0.14, 0.08, 0.04)  # what the fake cameras measure once the object is placed
    given: list = []
    monkeypatch.setattr(ps, "shape_prior_from_datasets",
                        lambda paths, **kw: given.append((list(paths), kw)) or prior)
    monkeypatch.setattr(ps, "sense_shape", lambda ctx, rng, looks=ps.SHAPE_LOOKS: seen)
    calls: list = []

    def fake_push_to(config, model, out_dir, *, experience, prepare, **kw):
        assert experience.model().name == ps.travel_prior(ps.TRAVEL_RANGE).name  # before the object is seen
        prepare("cell")
        calls.append(experience.model())
        out = tmp_path / "o"
        out.mkdir(exist_ok=True)
        (out / "metrics.json").write_text("{}")
        res = SimpleNamespace(reached_true=True, stop_reason="reached", pushes=0, direct_line=1, first_plan_pushes=1,
                              model="m", planner="inverse", final_err_vision_m=0.01, final_err_true_m=0.01)
        return res, {"metrics": out / "metrics.json"}

    monkeypatch.setattr(pt, "push_to", fake_push_to)
    r = CliRunner().invoke(app, ["push-to", "--goal", "0.3", "0.2", "--object", "slab", "--surface", "wood",
                                 "--learn", str(tmp_path / "exp.h5"), "--prior", "shape", "--prior-data", "a.h5",
                                 "--prior-data", "b.h5", "--out", str(tmp_path / "o")])
    assert r.exit_code == 0, r.output
    assert given == [([Path("a.h5"), Path("b.h5")], {"new_object": "slab", "surface": "wood"})]
    np.testing.assert_allclose(calls[0].coef, prior.at(seen.features()).coef, atol=1e-12)
    learning = json.loads((tmp_path / "o" / "metrics.json").read_text())["learning"]
    assert learning["prior"]["kind"] == "shape" and learning["prior"]["shape"]["length_m"] == pytest.approx(0.14)


def test_push_to_refuses_a_prior_as_learn_pushing_does_before_anything_moves(tmp_path):
    from typer.testing import CliRunner

    from lfd.cli import app

    base = ["push-to", "--goal", "0.3", "0.2", "--object", "slab", "--surface", "wood", "--out", str(tmp_path / "o")]
    learn = ["--learn", str(tmp_path / "exp.h5")]
    (tmp_path / "m.h5").write_bytes(b"")  # refused for the choice before it is read
    for extra, message in (([*learn, "--prior", "own"], "expected one --prior-data file of the slab's pushes, got 0"),
                           ([*learn, "--prior", "shape"], "give the other objects' push datasets"),
                           ([*learn, "--prior", "guess"], "unknown --prior 'guess'"),
                           ([*learn, "--prior", "own", "--prior-data", "x.h5", "--model", str(tmp_path / "m.h5")],
                            "choose one starting point"),
                           (["--prior", "shape", "--prior-data", "x.h5"], "give --learn DATASET too")):
        r = CliRunner().invoke(app, [*base, *extra])
        assert r.exit_code == 2 and message in r.output, (extra, r.output)
    assert not (tmp_path / "exp.h5").exists() and not (tmp_path / "o" / "metrics.json").exists()


def test_push_to_measures_the_object_once_it_is_placed_and_before_the_first_plan(tmp_path, monkeypatch):
    from types import SimpleNamespace

    pt = importlib.import_module("lfd.tasks.ur10.push_to")
    from lfd.tasks.ur10.push_to_config import PushToConfig

    order: list[str] = []
    cell = SimpleNamespace(close=lambda: order.append("close"))
    monkeypatch.setattr(pt, "make_push_cell", lambda config, layout=None: cell)
    monkeypatch.setattr(pt, "place_start", lambda ctx, config, rng: order.append("place"))
    monkeypatch.setattr(pt, "planner_feasibility", lambda ctx, config, rmap=None: None)
    monkeypatch.setattr(pt, "run_push_to", lambda *a, **k: order.append("run") or SimpleNamespace())
    monkeypatch.setattr(pt, "write_outputs", lambda result, out_dir, video=None: {})
    pt.push_to(PushToConfig("slab", "wood", (0.3, 0.2)), travel_prior(RANGE), tmp_path,
               prepare=lambda ctx: order.append("prepare" if ctx is cell else "?"))
    assert order == ["place", "prepare", "run", "close"]


def test_a_campaign_puts_back_an_object_it_sees_toppled_outside_the_region_or_not_at_all():
    from lfd.perception.pointcloud import Detection, PointCloud
    from lfd.tasks.ur10.learning_campaign import reset_reason

    def seen(xy, top):  # a can's cloud: a column of points up to ``top`` above the table [m]
        z = np.linspace(0.0, top, 200)
        pts = np.column_stack([np.full(200, xy[0]), np.full(200, xy[1]), z])
        return Detection(True, np.array([xy[0], xy[1], top / 2]), 200, PointCloud(pts, np.zeros((200, 3), np.uint8)))

    assert reset_reason(seen((0.4, 0.0), 0.14), 0.14) == ""  # upright inside the region
    assert reset_reason(seen((0.4, 0.0), 0.06), 0.14) == "toppled"  # lying on its side: its top 6 cm up
    assert reset_reason(seen((0.4, 0.0), 0.06), 0.14, rolls=True) == ""  # a ball has no upright
    assert reset_reason(seen((0.9, 0.0), 0.14), 0.14) == "outside the region"
    assert reset_reason(Detection(False, np.full(3, np.nan), 0, PointCloud(np.zeros((0, 3)), np.zeros((0, 3),
                                                                                                      np.uint8))),
                        0.14) == "not seen"
