"""Object yaw from points and the orientation-aware push model (push-frame-yaw)."""

from __future__ import annotations

import numpy as np
import pytest

from lfd.errors import InvalidInputError
from lfd.io.push_dataset import PushDataset, TrialRecord, stack_pushes
from lfd.io.push_models import load_push_model, save_push_model
from lfd.learn.push_regression import LinearPushModel, feature_names, to_push_frame
from lfd.learn.push_regressors import SklearnPushModel
from lfd.perception.object_orientation import object_yaw, principal_axis, symmetry_of
from lfd.tasks.ur10.training import fit_model, predict_arrays


def _rot(points: np.ndarray, yaw: float, centre=(0.2, -0.45)) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return points @ np.array([[c, s], [-s, c]]) + np.asarray(centre)


def _box(rng, n=600, length=0.08, width=0.03) -> np.ndarray:
    return rng.uniform([-length / 2, -width / 2], [length / 2, width / 2], size=(n, 2))


def _duck(rng, n=800) -> np.ndarray:
    """A body (std 2.5 x 1.5 cm) and a small head disc 7 cm out at +x: long tail of the points on +x."""
    body = rng.normal(0, 1, size=(n, 2)) * [0.025, 0.015]
    ang, r = rng.uniform(0, 2 * np.pi, n // 10), 0.012 * np.sqrt(rng.uniform(0, 1, n // 10))
    head = np.stack([0.07 + r * np.cos(ang), r * np.sin(ang)], axis=1)
    return np.vstack([body, head])


@pytest.mark.parametrize("yaw", [-3.0, -1.6, -0.7, 0.0, 0.4, 1.5, 2.2, 3.1])
def test_brick_yaw_modulo_pi(yaw):
    rng = np.random.default_rng(int(yaw * 10) + 50)
    pts = np.column_stack([_rot(_box(rng), yaw), rng.uniform(0, 0.05, 600)])  # (N, 3) with heights
    got = object_yaw(pts, "pi")
    assert -np.pi / 2 <= got < np.pi / 2
    assert abs(np.angle(np.exp(2j * (got - yaw)))) / 2 < np.radians(2)


@pytest.mark.parametrize("yaw", [-3.0, -1.6, -0.7, 0.0, 0.4, 1.5, 2.2, 3.1])
def test_duck_yaw_head_tail_resolved_by_skew(yaw):
    rng = np.random.default_rng(int(yaw * 10) + 80)
    got = object_yaw(_rot(_duck(rng), yaw), "skew")
    assert abs(np.angle(np.exp(1j * (got - yaw)))) < np.radians(6)  # a full turn, not modulo pi
    _, ratio, skew = principal_axis(_rot(_duck(rng), yaw))
    assert ratio > 1.5 and abs(skew) > 0.2  # along the axis as returned (mod pi)


def test_round_or_degenerate_footprints_have_no_yaw():
    rng = np.random.default_rng(3)
    disc = rng.normal(0, 0.02, size=(500, 2))
    assert np.isnan(object_yaw(disc, "round")) and np.isnan(object_yaw(disc, "pi"))  # not elongated
    assert np.isnan(object_yaw(_box(rng, 5), "pi"))  # too few points
    assert symmetry_of("ball") == "round" and symmetry_of("brick") == "pi" and symmetry_of("duck") == "skew"
    with pytest.raises(InvalidInputError):
        object_yaw(disc, "square")
    with pytest.raises(InvalidInputError):
        object_yaw(np.zeros(5), "pi")


# ---------------------------------------------------------------------------------------------- features
def _yaw_pushes(n=80, seed=0):
    rng = np.random.default_rng(seed)
    s = rng.uniform(-0.4, 0.4, size=(n, 2))
    t = rng.uniform(-np.pi, np.pi, n)
    yaw = rng.uniform(-np.pi, np.pi, n)
    phi = t - yaw
    along = 0.13 + 0.01 * np.cos(2 * phi)
    side = 0.03 * np.sin(2 * phi) + 0.02 * np.sin(phi)  # the sideways slip depends on the relative angle
    e = s + along[:, None] * np.stack([np.cos(t), np.sin(t)], 1) + side[:, None] * np.stack([-np.sin(t), np.cos(t)], 1)
    return s, t, yaw, e


def test_known_orientation_law_is_recovered_exactly():
    s, t, yaw, e = _yaw_pushes()
    m = LinearPushModel.fit("push-frame-yaw", s, t, e, object_yaw=yaw, yaw_resolved=True)
    assert feature_names("push-frame-yaw", yaw_resolved=True)[-4:] == ["cos 2phi", "sin 2phi", "cos phi", "sin phi"]
    s2, t2, yaw2, e2 = _yaw_pushes(20, seed=4)
    np.testing.assert_allclose(m.predict(s2, t2, object_yaw=yaw2), e2, atol=1e-12)
    # pi-symmetric encoding cannot hold the sin(phi) term; positions only cannot hold either
    m_pi = LinearPushModel.fit("push-frame-yaw", s, t, e, object_yaw=yaw)
    m_pf = LinearPushModel.fit("push-frame", s, t, e)
    err = [np.abs(to_push_frame(s2, mm.predict(s2, t2, **kw), t2) - to_push_frame(s2, e2, t2)).max()
           for mm, kw in ((m_pi, {"object_yaw": yaw2}), (m_pf, {}))]
    assert 0.005 < err[0] < err[1]
    # a NaN yaw (no orientation known) is allowed: the yaw columns are zero
    assert np.all(np.isfinite(m.predict(s2, t2, object_yaw=np.full(20, np.nan))))


def test_yaw_model_needs_object_yaw():
    s, t, yaw, e = _yaw_pushes()
    m = LinearPushModel.fit("push-frame-yaw", s, t, e, object_yaw=yaw)
    with pytest.raises(InvalidInputError, match="object_yaw"):
        m.predict(s[:3], t[:3])
    with pytest.raises(InvalidInputError, match="object_yaw"):
        m.predict(s[:3], t[:3], object_yaw=[0.0, 1.0])
    with pytest.raises(InvalidInputError, match="object_yaw"):
        LinearPushModel.fit("push-frame-yaw", s, t, e)


def test_yaw_models_save_load_round_trip(tmp_path):
    s, t, yaw, e = _yaw_pushes(60)
    s2, t2, yaw2, _ = _yaw_pushes(10, seed=7)
    models = [LinearPushModel.fit("push-frame-yaw", s, t, e, object_yaw=yaw, yaw_resolved=True),
              LinearPushModel.fit("push-frame-yaw", s, t, e, object_yaw=yaw),
              SklearnPushModel.fit("gp", "push-frame-yaw", s, t, e, object_yaw=yaw, yaw_resolved=True, seed=1),
              SklearnPushModel.fit("knn", "push-frame-yaw", s, t, e, object_yaw=yaw)]
    for i, m in enumerate(models):
        back = load_push_model(save_push_model(tmp_path / f"y{i}.h5", m))
        assert back.features == "push-frame-yaw" and back.yaw_resolved == m.yaw_resolved  # type: ignore[attr-defined]
        np.testing.assert_array_equal(back.predict(s2, t2, object_yaw=yaw2),  # type: ignore[call-arg]
                                      m.predict(s2, t2, object_yaw=yaw2))
        sd = m.predict_std(s2, t2, object_yaw=yaw2)
        if sd is not None:
            np.testing.assert_array_equal(back.predict_std(s2, t2, object_yaw=yaw2), sd)  # type: ignore[call-arg]


# ---------------------------------------------------------------------------------------------- stack_pushes
def test_stack_pushes_gives_the_vision_yaw(tmp_path):
    rng = np.random.default_rng(2)
    yaws = rng.uniform(-np.pi, np.pi, 8)
    ds = PushDataset.open(tmp_path / "d.h5", create={"object": "brick", "surface": "wood", "seed": 0})
    for i, y in enumerate(yaws):
        s = rng.uniform(-0.3, 0.3, 2)
        arrays = {} if i == 7 else {"object_start/points": np.column_stack(
            [_rot(_box(rng), y, s), np.full(600, 0.02)]).astype(np.float32)}
        ds.write_trial(TrialRecord(i, attrs={
            "theta": 0.3, "distance": 0.1, "executed": True, "skipped": False, "toppled": False, "stuck": False,
            "start_pos_vision": [*s, 0.03], "end_pos_vision": [*(s + 0.1), 0.03],
            "start_pos_true": [*s, 0.03], "end_pos_true": [*(s + 0.1), 0.03]}, arrays=arrays))
    a = stack_pushes(ds)
    assert a.object_yaw is not None and a.object_yaw.shape == (8,) and np.isnan(a.object_yaw[7])
    assert np.all(np.abs(np.angle(np.exp(2j * (a.object_yaw[:7] - yaws[:7])))) / 2 < np.radians(2))
    assert a.counts["used"] == 8 and len(a.subset([1, 2]).object_yaw) == 2  # type: ignore[arg-type]
    # a pi-symmetric object gives a pi-symmetric model; predictions use the rows' yaws
    m = fit_model("linear", "push-frame-yaw", a)
    assert not m.yaw_resolved and predict_arrays(m, a)[0].shape == (8, 2)
