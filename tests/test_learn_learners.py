"""Learners and DS model kinds behind one interface: dispatch by name, refusals, and the file-tag registry."""

import numpy as np
import pytest

from lfd.errors import DataFileError, InvalidInputError
from lfd.learn.dynamical_system import ds_kinds, is_ds_file, load_ds, register_ds
from lfd.learn.learners import LEARNERS, METHODS, DSTrainOptions, fit_ds, get_learner


def _line_demos(n: int = 3, T: int = 60) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Straight-line demonstrations into the origin with exponentially decaying speed (2-D)."""
    t = np.linspace(0, 3, T)[:, None]
    X, Xd = [], []
    for a in np.linspace(0.2, 1.2, n):
        x0 = np.array([np.cos(a), np.sin(a)]) * 10.0
        X.append(x0 * np.exp(-1.5 * t))
        Xd.append(-1.5 * x0 * np.exp(-1.5 * t))
    return np.vstack(X), np.vstack(Xd), np.zeros(2)


def test_every_method_is_a_registered_learner_and_a_typo_names_them_all():
    assert set(METHODS) == {"seds", "lpvds", "clfds"} == set(LEARNERS)
    with pytest.raises(InvalidInputError, match=r"Available methods: \['seds', 'lpvds', 'clfds'\]"):
        get_learner("gmr")


@pytest.mark.parametrize("method", ["seds", "lpvds", "clfds"])
def test_fit_ds_returns_a_stable_model_that_round_trips_through_load_ds(method, tmp_path):
    X, Xd, att = _line_demos()
    fit = fit_ds(method, X, Xd, att, DSTrainOptions(K=2, max_iter=40))
    assert fit.method == method and fit.metrics["method"] == method
    assert fit.K == 2 or method == "clfds"  # CLF-DS infers K in its gating
    assert fit.model.check_stability(raise_on_fail=False) < 0
    path = fit.model.save(tmp_path / "m.h5")
    assert is_ds_file(path)
    again = load_ds(path)
    probe = np.array([[3.0, 4.0], [-2.0, 1.0]])
    np.testing.assert_allclose(again.velocity(probe), fit.model.velocity(probe))


def test_learners_refuse_settings_they_cannot_honour():
    with pytest.raises(InvalidInputError, match="--select-k"):
        get_learner("lpvds").check(DSTrainOptions(select_k="aic"))
    with pytest.raises(InvalidInputError, match="--gating"):
        get_learner("lpvds").check(DSTrainOptions(gating="x"))
    with pytest.raises(InvalidInputError, match="--trials"):
        get_learner("seds").check(DSTrainOptions(trials=0))


def test_a_new_model_kind_registers_by_its_file_tag(tmp_path):
    import h5py

    @register_ds("test.toy/1")
    class Toy:
        @classmethod
        def load(cls, path):
            return cls()

    path = tmp_path / "toy.h5"
    with h5py.File(path, "w") as f:
        f.attrs["model"] = "test.toy/1"
    try:
        assert isinstance(load_ds(path), Toy)
    finally:
        from lfd.learn import dynamical_system

        dynamical_system._DS_KINDS.pop("test.toy/1")
    with pytest.raises(DataFileError, match="not a dynamical system"):
        load_ds(path)
    assert {"lfd.seds/1", "lfd.lpvds/1", "lfd.clfds/1"} <= set(ds_kinds())
