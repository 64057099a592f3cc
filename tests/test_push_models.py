"""Push-effect models: exact recovery of known push laws, baselines on constructed data, model files,
stack_pushes and its errors."""

from __future__ import annotations

import numpy as np
import pytest

from lfd.errors import DataFileError, InvalidInputError, LfdError, TrainingError
from lfd.io.push_dataset import PushDataset, TrialRecord, stack_pushes
from lfd.io.push_models import load_push_model, push_model_kinds, save_push_model
from lfd.learn.push_baselines import ExtrapolationBaseline, MeanTravelBaseline, NoMotionBaseline, RandomBaseline
from lfd.learn.push_effect import PushEffectModel
from lfd.learn.push_regression import (
    PHI_SETS,
    LinearPushModel,
    from_push_frame,
    push_features,
    to_push_frame,
    wrap_angle,
)
from lfd.learn.push_regressors import SklearnPushModel


def _inputs(n: int = 60, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(-0.5, 0.5, size=(n, 2)), rng.uniform(-np.pi, np.pi, size=n)


def write_dataset(path, n: int = 30, *, obj: str = "brick", surface: str = "wood", seed: int = 0,
                  travel: float = 0.13, noise: float = 0.005, extra_flags: dict | None = None) -> PushDataset:
    """A tiny push dataset with only the trial attributes stack_pushes reads (no images/arrays)."""
    ds = PushDataset.open(path, create={"object": obj, "surface": surface, "seed": seed})
    rng = np.random.default_rng(seed)
    for i in range(n):
        s = rng.uniform(-0.4, 0.4, size=2)
        th = float(rng.uniform(-np.pi, np.pi))
        u, nrm = np.array([np.cos(th), np.sin(th)]), np.array([-np.sin(th), np.cos(th)])
        e = s + (travel + 0.05 * s[0]) * u + rng.normal(0, noise) * nrm
        flags = {"executed": True, "skipped": False, "toppled": False, "stuck": False}
        flags.update((extra_flags or {}).get(i, {}))
        ds.write_trial(TrialRecord(i, attrs={
            "theta": th, "distance": 0.10, **flags,
            "start_pos_vision": [*s, 0.03], "end_pos_vision": [*(e + rng.normal(0, 0.001, 2)), 0.03],
            "start_pos_true": [*s, 0.03], "end_pos_true": [*e, 0.03]}))
    return ds


# ---------------------------------------------------------------------------------------------- features
def test_phi_columns_match_the_issue():
    s, t = np.array([[0.2, -0.3]]), np.array([1.0])
    c, sn = np.cos(1.0), np.sin(1.0)
    expect = [1, 0.2, -0.3, 1.0, c, sn, c * c, sn * sn, 0.2 * c, -0.3 * sn]
    for k, name in enumerate(PHI_SETS):
        width = (4, 6, 8, 10)[k]
        np.testing.assert_allclose(push_features(name, s, t)[0], expect[:width])


@pytest.mark.parametrize("features", PHI_SETS)
def test_known_linear_push_law_is_recovered_exactly(features):
    s, t = _inputs()
    rng = np.random.default_rng(1)
    phi = push_features(features, s, t)
    w = rng.normal(size=(phi.shape[1], 2))
    end = phi @ w
    m = LinearPushModel.fit(features, s, t, end)
    s2, t2 = _inputs(20, seed=5)
    np.testing.assert_allclose(m.predict(s2, t2), push_features(features, s2, t2) @ w, atol=1e-10)
    if features in ("phi0", "phi1"):  # full rank: the weights themselves are unique
        np.testing.assert_allclose(m.coef, w, atol=1e-10)


def test_push_frame_law_is_recovered_exactly():
    s, t = _inputs()
    along = 0.12 + 0.02 * np.cos(t) - 0.05 * s[:, 1]
    side = -0.01 + 0.03 * np.sin(t) + 0.02 * s[:, 0]
    end = from_push_frame(s, np.stack([along, side], axis=1), t)
    m = LinearPushModel.fit("push-frame", s, t, end)
    np.testing.assert_allclose(m.coef, [[0.12, -0.01], [0.02, 0], [0, 0.03], [0, 0.02], [-0.05, 0]], atol=1e-12)
    np.testing.assert_allclose(m.predict(s, t), end, atol=1e-12)
    np.testing.assert_allclose(m.mean_travel, np.mean(along))


def test_push_frame_round_trip_and_angle_wrap():
    s, t = _inputs(10)
    e = s + np.random.default_rng(3).normal(0, 0.1, size=s.shape)
    np.testing.assert_allclose(from_push_frame(s, to_push_frame(s, e, t), t), e, atol=1e-12)
    assert np.all((wrap_angle([np.pi, -np.pi, 3 * np.pi]) >= -np.pi) & (wrap_angle([np.pi]) < np.pi))


def test_single_push_shape_and_bad_inputs():
    m = LinearPushModel.fit("phi1", *_inputs(), end_xy=_inputs()[0])
    assert m.predict([0.1, 0.2], 0.3).shape == (2,)
    with pytest.raises(InvalidInputError, match="theta"):
        m.predict(np.zeros((3, 2)), np.zeros(2))
    with pytest.raises(InvalidInputError, match="NaN"):
        m.predict([np.nan, 0.0], 0.0)
    with pytest.raises(TrainingError):
        LinearPushModel.fit("phi1", np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)))
    with pytest.raises(InvalidInputError, match="push-frame"):
        LinearPushModel.fit("phi9", *_inputs(), end_xy=_inputs()[0])


# ---------------------------------------------------------------------------------------------- baselines
def test_baselines_exact_on_constructed_data():
    s, t = _inputs()
    u = np.stack([np.cos(t), np.sin(t)], axis=1)
    np.testing.assert_array_equal(NoMotionBaseline().predict(s, t), s)
    np.testing.assert_allclose(ExtrapolationBaseline().predict(s, t), s + 0.10 * u, atol=1e-15)
    np.testing.assert_allclose(ExtrapolationBaseline().predict(s, t, np.full(len(t), 0.07)), s + 0.07 * u)
    end = s + 0.137 * u + 0.01 * np.stack([-u[:, 1], u[:, 0]], axis=1)  # sideways drift is not travel
    mt = MeanTravelBaseline.fit(s, t, end)
    assert mt.mean_travel == pytest.approx(0.137, abs=1e-12) and not mt.uses_distance
    np.testing.assert_allclose(mt.predict(s, t), s + 0.137 * u, atol=1e-12)
    d = np.random.default_rng(2).uniform(0.04, 0.12, size=len(t))  # travel = 0.03 + 1.1 d
    mt2 = MeanTravelBaseline.fit(s, t, s + (0.03 + 1.1 * d)[:, None] * u, d)
    assert mt2.uses_distance
    np.testing.assert_allclose(mt2.predict(s, t, d), s + (0.03 + 1.1 * d)[:, None] * u, atol=1e-12)
    for b in (NoMotionBaseline(), ExtrapolationBaseline(), mt, RandomBaseline()):
        assert isinstance(b, PushEffectModel) and b.predict_std(s, t) is None


def test_random_baseline_uniform_over_region_and_seeded():
    b = RandomBaseline((0.0, 0.0), 0.6, (0.0, 0.06), 0.25, seed=3)
    s, t = np.zeros((4000, 2)), np.zeros(4000)
    p = b.predict(s, t)
    np.testing.assert_array_equal(p, b.predict(s, t))
    r = np.linalg.norm(p, axis=1)
    assert np.all(r <= 0.6) and np.all(np.linalg.norm(p - [0, 0.06], axis=1) >= 0.25)
    # uniform over an annulus-like region: the share inside radius 0.45 is its area share
    area = np.pi * 0.6 ** 2 - np.pi * 0.25 ** 2
    inner = np.pi * 0.45 ** 2 - np.pi * 0.25 ** 2
    assert np.mean(r <= 0.45) == pytest.approx(inner / area, abs=0.03)
    with pytest.raises(InvalidInputError):
        RandomBaseline(radius=0.2, exclude_radius=0.5)


# ---------------------------------------------------------------------------------------------- model files
def _fitted_models(s, t, e):
    objs = np.array(["brick"] * 30 + ["duck"] * 30)
    surfs = np.array(["wood"] * 30 + ["rubber"] * 30)
    models = [LinearPushModel.fit(f, s, t, e) for f in (*PHI_SETS, "push-frame")]
    models.append(LinearPushModel.fit("push-frame", s, t, e, objects=objs, surfaces=surfs).bind("duck", "rubber"))
    models += [SklearnPushModel.fit(k, "push-frame", s, t, e, seed=1) for k in ("knn", "gbr", "gp")]
    models.append(SklearnPushModel.fit("gp", "phi1", s, t, e, seed=1))
    models.append(SklearnPushModel.fit("knn", "push-frame", s, t, e, objects=objs, surfaces=surfs).bind(
        "brick", "wood"))
    models += [NoMotionBaseline(), ExtrapolationBaseline(), MeanTravelBaseline.fit(s, t, e)]
    return models


def test_save_load_gives_identical_predictions(tmp_path):
    s, t = _inputs()
    e = s + 0.13 * np.stack([np.cos(t), np.sin(t)], axis=1) + np.random.default_rng(0).normal(0, 0.01, s.shape)
    s2, t2 = _inputs(15, seed=9)
    for i, m in enumerate(_fitted_models(s, t, e)):
        path = save_push_model(tmp_path / f"m{i}.h5", m, seed=1, meta={"i": i})
        ctx = getattr(m, "context", None)
        back = load_push_model(path, object_name=ctx[0], surface=ctx[1]) if ctx else load_push_model(path)
        assert isinstance(back, PushEffectModel) and back.name == m.name
        np.testing.assert_array_equal(back.predict(s2, t2), m.predict(s2, t2))
        sd = m.predict_std(s2, t2)
        if sd is None:
            assert back.predict_std(s2, t2) is None
        else:
            np.testing.assert_array_equal(back.predict_std(s2, t2), sd)
            assert np.all(sd > 0)


#: What a model file of each kind holds: the ``kind`` tag, the datasets and the attributes past the common
#: ones (the layout every earlier file has; a change here breaks old files).
FILE_LAYOUT = {
    "linear": (("feature_names", "coef", "resid_std", "xtx_pinv"), ("kind", "yaw_resolved")),  # + the spread
    "knn": (("feature_names", "estimator_skops"), ("kind", "yaw_resolved")),
    "gbr": (("feature_names", "estimator_skops"), ("kind", "yaw_resolved")),
    "gp": (("feature_names", "estimator_skops"), ("kind", "yaw_resolved")),
    "no-motion": ((), ("kind",)),
    "extrapolation": ((), ("kind",)),
    "mean-travel": ((), ("kind", "reference_distance_m")),
}
COMMON_ATTRS = ("format", "name", "uses_distance", "seed", "lfd_version", "meta", "features", "target", "universal",
                "categories", "mean_travel_m")


def test_every_registered_kind_round_trips_with_the_file_layout_unchanged(tmp_path):
    """Each model kind saves and loads through the registry: same tag, same datasets, same attributes
    as the files written before the registry, and the same predictions back."""
    import h5py

    assert set(push_model_kinds()) == set(FILE_LAYOUT)
    s, t = _inputs()
    e = s + 0.13 * np.stack([np.cos(t), np.sin(t)], axis=1)
    seen = set()
    for i, m in enumerate(_fitted_models(s, t, e)):
        path = save_push_model(tmp_path / f"k{i}.h5", m, seed=3)
        with h5py.File(path) as f:
            kind = str(f.attrs["kind"])
            datasets, extra = FILE_LAYOUT[kind]
            assert sorted(f.keys()) == sorted(datasets)
            assert tuple(k for k in f.attrs if k not in COMMON_ATTRS and k != "per_metre") == extra
            assert all(k in f.attrs for k in COMMON_ATTRS)
        seen.add(kind)
        ctx = getattr(m, "context", None)
        back = load_push_model(path, object_name=ctx[0], surface=ctx[1]) if ctx else load_push_model(path)
        assert type(back) is type(m)
        np.testing.assert_array_equal(back.predict(s, t), m.predict(s, t))
    assert seen == set(FILE_LAYOUT)
    with h5py.File(path, "a") as f:
        f.attrs["kind"] = "nonsense"
    with pytest.raises(DataFileError, match="unknown push-model kind"):
        load_push_model(path)


def test_universal_model_needs_its_context(tmp_path):
    s, t = _inputs()
    e = s + 0.1
    objs, surfs = np.array(["ball"] * 60), np.array(["wood"] * 30 + ["rubber"] * 30)
    m = LinearPushModel.fit("push-frame", s, t, e, objects=objs, surfaces=surfs)
    with pytest.raises(InvalidInputError, match="bind"):
        m.predict(s, t)
    with pytest.raises(InvalidInputError, match="ball/rubber"):
        m.bind("duck", "wood")
    path = save_push_model(tmp_path / "u.h5", m)
    with pytest.raises(InvalidInputError, match="bind"):
        load_push_model(path).predict(s, t)
    np.testing.assert_allclose(load_push_model(path, object_name="ball", surface="wood").predict(s, t),
                               m.bind("ball", "wood").predict(s, t))


def test_bad_model_files(tmp_path):
    with pytest.raises(DataFileError, match="not found"):
        load_push_model(tmp_path / "nope.h5")
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"not hdf5 at all")
    with pytest.raises(DataFileError):
        load_push_model(junk)
    ds = write_dataset(tmp_path / "d.h5", 3)
    with pytest.raises(DataFileError, match="not a push-model"):
        load_push_model(ds.path)
    with pytest.raises(InvalidInputError, match="cannot save"):
        save_push_model(tmp_path / "r.h5", RandomBaseline())


def test_untrusted_skops_archive_is_refused(tmp_path):
    import h5py
    import skops.io as sio

    s, t = _inputs()
    m = SklearnPushModel.fit("knn", "push-frame", s, t, s + 0.1)
    path = save_push_model(tmp_path / "k.h5", m)

    class Sneaky:  # any non-scikit-learn type is refused, whatever it is
        pass

    with h5py.File(path, "a") as f:
        del f["estimator_skops"]
        f["estimator_skops"] = np.frombuffer(sio.dumps([Sneaky(), Sneaky()]), dtype=np.uint8)
    with pytest.raises(DataFileError, match="does not trust"):
        load_push_model(path)


def test_gp_two_sigma_calibration_on_known_noise(tmp_path):
    """Residuals of a GP on a law with 5 mm Gaussian sideways noise fall within 2 sigma about 95 % of the time."""
    from lfd.tasks.ur10.training import score

    train = stack_pushes(write_dataset(tmp_path / "train.h5", 80, seed=4))
    test = stack_pushes(write_dataset(tmp_path / "test.h5", 200, seed=5))
    m = SklearnPushModel.fit("gp", "push-frame", train.start_xy, train.theta, train.end_true, seed=0)
    s = score(m, test)
    assert 0.85 <= s["within_2sigma"] <= 1.0
    assert s["std_median"] == pytest.approx(0.005 / np.sqrt(2), rel=0.6)  # world x/y share the sideways noise


# ---------------------------------------------------------------------------------------------- stack_pushes
def test_stack_pushes_leaves_out_and_counts(tmp_path):
    flags = {0: {"executed": False, "skipped": True}, 1: {"toppled": True}, 2: {"stuck": True},
             3: {"stuck": True}}
    ds = write_dataset(tmp_path / "d.h5", 12, extra_flags=flags)
    a = stack_pushes(ds)
    assert a.counts == {"trials": 12, "used": 8, "skipped": 1, "toppled": 1, "stuck": 2, "no_vision": 0}
    assert a.start_xy.shape == (8, 2) and a.end_true.shape == (8, 2) and list(a.index) == list(range(4, 12))
    assert set(a.object) == {"brick"} and set(a.surface) == {"wood"}
    # vision targets, ground truth alongside
    assert 0 < np.max(np.abs(a.end_xy - a.end_true)) < 0.01


def test_stack_pushes_empty_or_bad_dataset(tmp_path):
    empty = PushDataset.open(tmp_path / "e.h5", create={"object": "duck", "surface": "rubber", "seed": 0})
    with pytest.raises(DataFileError, match="0 usable pushes"):
        stack_pushes(empty)
    all_skipped = write_dataset(tmp_path / "s.h5", 3, extra_flags={i: {"executed": False, "skipped": True}
                                                                  for i in range(3)})
    with pytest.raises(DataFileError, match="3 skipped"):
        stack_pushes(all_skipped)
    with pytest.raises(DataFileError, match="not found"):
        stack_pushes(tmp_path / "missing.h5")
    (tmp_path / "bad.h5").write_text("garbage")
    with pytest.raises(LfdError):
        stack_pushes(tmp_path / "bad.h5")


def test_push_model_modules_do_not_import_mujoco():
    import subprocess
    import sys

    code = ("import sys, lfd.learn.push_regression, lfd.learn.push_baselines, lfd.learn.push_regressors, "
            "lfd.io.push_models; print('mujoco' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_comparison_figures_are_written(tmp_path):
    from lfd.viz.push_model_plots import plot_push_travel, plot_test_rmse_bars

    keys, models = ["brick_wood", "duck_wood"], ["linear-phi1", "extrapolation"]
    bars = plot_test_rmse_bars(tmp_path / "b.png", {k: {m: 0.01 * (i + 1) for i, m in enumerate(models)}
                                                    for k in keys}, keys, models)
    rng = np.random.default_rng(0)
    travel = plot_push_travel(tmp_path / "t.png", {k: rng.uniform(0.05, 0.15, 9) for k in keys},
                              {k: rng.normal(0, 10, 9) for k in keys})
    assert bars.stat().st_size > 5_000 and travel.stat().st_size > 5_000
