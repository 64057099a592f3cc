"""SEDS: recovers a known linear system, is always stable (hypothesis), round-trips through HDF5."""


import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

from lasa_data import LASA  # $LFD_LASA or ../shared/lasa; CI fails if missing
from lfd.errors import DataFileError, InvalidInputError, TrainingError
from lfd.learn import SEDSModel, choose_k, fit_seds, fit_seds_trials
from lfd.learn.seds import _Layout, _objective


def _linear_demos(A, starts, T=4.0, n=200):
    ts = np.linspace(0, T, n)
    X = np.vstack([np.stack([expm(A * t) @ x0 for t in ts]) for x0 in starts])
    return X, X @ A.T


def test_recovers_known_stable_linear_system():
    A = np.array([[-1.0, 2.0], [-2.5, -1.5]])
    assert np.linalg.eigvalsh(A + A.T).max() < 0
    X, Xd = _linear_demos(A, [np.array([3.0, 1.0]), np.array([-2.0, 2.5]), np.array([0.5, -3.0])])
    res = fit_seds(X, Xd, K=1, seed=0, max_iter=200)
    np.testing.assert_allclose(res.model.A[0], A, atol=2e-3)
    assert res.rmse < 1e-2 and res.max_eig < 0


@pytest.mark.parametrize("objective", ["mse", "likelihood"])
def test_gradient_matches_finite_differences(objective):
    rng = np.random.default_rng(0)
    X = rng.standard_normal((60, 3))
    Xd = -X + 0.2 * rng.standard_normal((60, 3))
    lay = _Layout(2, 3, objective == "likelihood")
    th = 0.3 * rng.standard_normal(lay.size)
    _, g = _objective(th, lay, X, Xd, 0.05, objective)
    h = 1e-6
    num = np.array([(_objective(th + h * e, lay, X, Xd, 0.05, objective)[0]
                     - _objective(th - h * e, lay, X, Xd, 0.05, objective)[0]) / (2 * h) for e in np.eye(lay.size)])
    np.testing.assert_allclose(g, num, atol=1e-7)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**16), d=st.sampled_from([2, 3]), K=st.integers(1, 3),
       objective=st.sampled_from(["mse", "likelihood"]))
def test_stability_holds_for_arbitrary_demonstrations(seed, d, K, objective):
    rng = np.random.default_rng(seed)
    # arbitrary (even divergent, noisy) demonstrations
    X = rng.standard_normal((40, d)) * rng.uniform(0.1, 50)
    Xd = rng.standard_normal((40, d)) * rng.uniform(0.1, 50) + rng.uniform(-2, 2) * X
    res = fit_seds(X, Xd, K=K, objective=objective, seed=seed, max_iter=15)
    A = res.model.A
    assert np.linalg.eigvalsh(A + np.transpose(A, (0, 2, 1))).max() < 0
    assert res.model.check_stability() < 0
    # time in the data's own scale (rms|x| / rms|xdot|): the margin guarantees contraction in those units
    tau = res.model.metadata["scale_x"] / res.model.metadata["scale_v"]
    ro = res.model.rollout(X[:5] * 1.2, dt=0.05 * tau, max_steps=20_000, tol=1e-2 * np.abs(X).max(),
                           keep_paths=False)
    assert ro.converged.all()


def test_least_squares_init_is_exact_for_a_linear_system_and_projected_when_unstable():
    A = np.array([[-1.0, 2.0], [-2.5, -1.5]])
    X, Xd = _linear_demos(A, [np.array([3.0, 1.0]), np.array([-2.0, 2.5])])
    # no iterations at all: the initialisation alone (K = 1: gating 1, plain least squares) is A
    res = fit_seds(X, Xd, K=1, seed=0, max_iter=0)
    assert res.iterations == 0 and res.final_error == res.initial_error
    np.testing.assert_allclose(res.model.A[0], A, atol=1e-8)
    # the EM initialisation of the same data is no better
    assert fit_seds(X, Xd, K=1, seed=0, max_iter=0, init="em").initial_error >= res.initial_error - 1e-12
    # an unstable least-squares solution is projected onto the stable set (margin held)
    B = np.array([[0.3, 1.0], [-1.0, -0.5]])  # B + B^T has a positive eigenvalue
    ts = np.linspace(0, 2, 100)
    Xb = np.vstack([np.stack([expm(-B * t) @ x0 for t in ts]) for x0 in ([1.0, 0.5], [-0.5, 1.0])])
    rb = fit_seds(Xb, Xb @ B.T, K=2, seed=0, max_iter=0, margin=0.05)
    eps = 0.05 * rb.model.metadata["scale_v"] / rb.model.metadata["scale_x"]
    assert rb.max_eig <= -2 * eps * (1 - 1e-9)


def test_gating_stage_keeps_the_em_marginal_and_counts_in_max_iter():
    rng = np.random.default_rng(3)
    A1, A2 = np.array([[-1.0, 1.5], [-1.5, -1.0]]), np.array([[-2.0, 0.0], [0.5, -0.5]])
    X = rng.uniform(-3, 3, (300, 2))
    Xd = np.where(X[:, :1] > 0, X @ A1.T, X @ A2.T)
    d = 2
    for how in ("em", "ls"):
        init = fit_seds(X, Xd, K=3, seed=2, max_iter=0, init=how)
        fixed = fit_seds(X, Xd, K=3, seed=2, max_iter=40, gating_iter=40, init=how)
        np.testing.assert_allclose(fixed.model.priors, init.model.priors, rtol=1e-12)
        np.testing.assert_allclose(fixed.model.means[:, :d], init.model.means[:, :d], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(fixed.model.covariances[:, :d, :d], init.model.covariances[:, :d, :d],
                                   rtol=1e-12, atol=1e-12)
        assert fixed.final_error <= init.initial_error
        if how == "em":  # EM's A_k are not the mixture's least-squares optimum: the fixed-gating stage improves
            assert fixed.final_error < init.initial_error - 1e-6
        else:  # (unconstrained) least squares under a fixed gating already is that optimum
            assert fixed.final_error <= fit_seds(X, Xd, K=3, seed=2, max_iter=40, gating_iter=40,
                                                 init="em").final_error + 1e-9
    both = fit_seds(X, Xd, K=3, seed=2, max_iter=60, gating_iter=20)
    assert both.iterations <= 60 and both.final_error <= fixed.final_error + 1e-9
    assert both.model.metadata["gating_iter"] == 20 and both.model.metadata["init"] == "ls"
    assert fit_seds(X, Xd, K=3, seed=2, max_iter=60).model.metadata["gating_iter"] == 20
    with pytest.raises(InvalidInputError, match="init"):
        fit_seds(X, Xd, 2, init="kmeans")


def test_default_margin_bounds_the_contraction_rate():
    A = np.array([[-0.02, 1.0], [-1.0, -0.02]])  # barely contracting rotation: the margin must bite
    X, Xd = _linear_demos(A, [np.array([2.0, 0.0])], T=6.0, n=150)
    res = fit_seds(X, Xd, K=1, seed=0, max_iter=50)
    eps = 0.05 * res.model.metadata["scale_v"] / res.model.metadata["scale_x"]
    assert res.model.metadata["margin"] == 0.05
    assert res.max_eig <= -2 * eps * (1 - 1e-9)


def test_min_rate_is_a_physical_rate_and_bounds_the_arrival_time():
    # Demonstrations that start at rest (velocity ~ 0 for a while) at a metre-ish scale: with the relative
    # margin alone the guaranteed rate depends on the data; min_rate states it in 1/s.
    A = np.array([[-2.0, 0.5], [-0.5, -2.0]])
    X, Xd = _linear_demos(A, [np.array([0.12, 0.05]), np.array([-0.08, 0.1])], T=3.0, n=150)
    X = np.vstack([np.repeat(X[:1], 40, axis=0), X])  # resting start
    Xd = np.vstack([np.zeros((40, 2)), Xd])
    rel = fit_seds(X, Xd, K=2, seed=0, max_iter=40)
    fast = fit_seds(X, Xd, K=2, seed=0, max_iter=40, min_rate=1.5)
    sx, sv = fast.model.metadata["scale_x"], fast.model.metadata["scale_v"]
    assert rel.contraction_rate == pytest.approx(0.05 * sv / sx) and "min_rate" not in rel.model.metadata
    assert fast.contraction_rate == pytest.approx(1.5) and fast.model.metadata["min_rate"] == 1.5
    assert fast.model.metadata["contraction_rate"] == pytest.approx(1.5)
    assert fast.model.metadata["margin"] == pytest.approx(1.5 * sx / sv)
    assert fast.max_eig <= -2 * 1.5 * (1 - 1e-9)  # every A_k + A_k^T <= -2 min_rate I (data units)
    # a rate below what the relative margin already guarantees changes nothing
    slow = fit_seds(X, Xd, K=2, seed=0, max_iter=40, min_rate=1e-6)
    np.testing.assert_array_equal(slow.model.means, rel.model.means)
    # arrival bound |x(t)| <= |x0| exp(-rate t) from far outside the data (forward Euler, small dt)
    starts = np.random.default_rng(0).uniform(-1.0, 1.0, (30, 2))
    dt, tol = 0.002, 1e-3
    ro = fast.model.rollout(starts, dt=dt, max_steps=20_000, tol=tol, keep_paths=False)
    bound = np.log(np.linalg.norm(starts, axis=1) / tol) / 1.5
    assert ro.converged.all() and np.all(ro.steps * dt <= bound * 1.02 + dt)
    with pytest.raises(InvalidInputError, match="min_rate"):
        fit_seds(X, Xd, 2, min_rate=0.0)


def test_save_load_identical_and_file_layout(tmp_path):
    A = np.array([[-1.0, 1.0], [-1.0, -2.0]])
    X, Xd = _linear_demos(A, [np.array([2.0, 1.0]), np.array([-1.0, 2.0])], n=80)
    X3 = np.hstack([X, 0.3 * X[:, :1]])
    Xd3 = np.hstack([Xd, 0.3 * Xd[:, :1]])
    res = fit_seds(X3, Xd3, K=2, seed=1, max_iter=40, attractor=[0.5, -0.2, 1.0], objective="likelihood")
    path = res.model.save(tmp_path / "m.h5")
    with h5py.File(path) as f:
        assert f["priors"].shape == (2,) and f["means"].shape == (2, 6) and f["covariances"].shape == (2, 6, 6)
        np.testing.assert_array_equal(f.attrs["attractor"], [0.5, -0.2, 1.0])
        assert f.attrs["objective"] == "likelihood" and f.attrs["K"] == 2 and "final_error" in f.attrs
    m2 = SEDSModel.load(path)
    Q = np.random.default_rng(0).standard_normal((20, 3))
    np.testing.assert_array_equal(res.model.velocity(Q), m2.velocity(Q))
    np.testing.assert_allclose(m2.velocity_one(Q[3]), m2.velocity(Q[3:4])[0], atol=1e-12)
    np.testing.assert_array_equal(res.model.rollout(Q[:2], max_steps=50).final, m2.rollout(Q[:2], max_steps=50).final)


def test_unstable_model_is_refused(tmp_path):
    S = np.eye(2)
    A = np.array([[0.5, 0.0], [0.0, -1.0]])  # not negative definite
    cov = np.block([[S, (A @ S).T], [A @ S, A @ S @ A.T + 0.1 * np.eye(2)]])
    m = SEDSModel([1.0], [[0.0, 0.0, 0.0, 0.0]], [cov])
    with pytest.raises(TrainingError, match="stability"):
        m.save(tmp_path / "bad.h5")
    from lfd.io.models import write_model_h5

    write_model_h5(tmp_path / "bad.h5", {"priors": [1.0], "means": np.zeros((1, 4)), "covariances": [cov]}, {})
    with pytest.raises(TrainingError):
        SEDSModel.load(tmp_path / "bad.h5")
    with pytest.raises(DataFileError, match="not found"):
        SEDSModel.load(tmp_path / "missing.h5")


def test_bad_arguments():
    X = np.random.default_rng(0).standard_normal((30, 2))
    with pytest.raises(InvalidInputError, match="objective"):
        fit_seds(X, -X, 2, objective="foo")
    with pytest.raises(InvalidInputError, match="K"):
        fit_seds(X, -X, 0)


@pytest.mark.skipif(not (LASA / "Angle.mat").exists(), reason="LASA data not available")
def test_lasa_angle_short_fit_converges():
    from lfd.io.demos import load_lasa, stack_demos

    demos = [d.subsample(4) for d in load_lasa(LASA / "Angle.mat")]
    X, Xd, att = stack_demos(demos[:4])
    assert 1 <= choose_k(X, Xd, k_max=6) <= 6
    best, runs = fit_seds_trials(X, Xd, 3, trials=2, seed=0, max_iter=60, attractor=att)
    assert len(runs) == 2 and best.final_error == min(r.final_error for r in runs)
    assert best.final_error < best.initial_error
    starts = np.array([d.pos[0] for d in demos])
    ro = best.model.rollout(starts, dt=0.01, max_steps=20_000, tol=1.0, keep_paths=False)
    assert ro.converged.all()


def test_speed_cap_bounds_the_field_keeps_stability_and_survives_the_file(tmp_path):
    """``speed_factor`` caps |f| at that multiple of the fastest training speed everywhere, the capped
    field still arrives from far away, and the cap is part of the saved model."""
    t = np.linspace(0.0, 1.0, 120)
    X = np.stack([np.cos(3 * t) * (1 - t), np.sin(3 * t) * (1 - t)], axis=1)
    Xd = np.gradient(X, t, axis=0)
    model = fit_seds(X, Xd, 2, max_iter=30, speed_factor=1.5).model
    vmax = 1.5 * np.linalg.norm(Xd, axis=1).max()
    assert model.max_speed == pytest.approx(vmax)
    far = np.random.default_rng(0).uniform(-50.0, 50.0, (500, 2))
    speeds = np.linalg.norm(model.velocity(far), axis=1)
    assert speeds.max() <= vmax * (1 + 1e-12)
    uncapped = SEDSModel(model.priors, model.means, model.covariances, model.attractor)
    assert np.linalg.norm(uncapped.velocity(far), axis=1).max() > vmax  # the cap is what bounds it
    assert np.allclose(model.velocity_one(far[0]), model.velocity(far[:1])[0])
    assert model.rollout(far[:10], dt=0.01, max_steps=20_000, tol=0.01, keep_paths=False).converged.all()
    loaded = SEDSModel.load(model.save(tmp_path / "capped.h5"))
    assert loaded.max_speed == pytest.approx(vmax)
    assert np.array_equal(loaded.velocity(far), model.velocity(far))
