"""LPV-DS: Lyapunov condition for every fit (hypothesis), the documented file layout, known linear systems,
contraction rate and speed bounds, and the DS interface shared with SEDS."""

import json

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.linalg import expm
from typer.testing import CliRunner

from csv_demos import write_csv_demos
from lasa_data import LASA  # $LFD_LASA or ../shared/lasa; CI fails if missing
from lfd.cli import app
from lfd.errors import DataFileError, InvalidInputError, TrainingError
from lfd.learn import SEDSModel, fit_seds
from lfd.learn.dynamical_system import DynamicalSystem, box_grid, load_ds
from lfd.learn.gmm import GaussianMixture
from lfd.learn.lpvds import (
    LPVDSModel,
    _p_from_params,
    _p_loss,
    fit_lpvds,
    fit_p,
    p_objective,
    rollout_corrections,
    solve_dynamics,
)


def _linear_demos(A, starts, T=4.0, n=200):
    ts = np.linspace(0, T, n)
    X = np.vstack([np.stack([expm(A * t) @ x0 for t in ts]) for x0 in starts])
    return X, X @ A.T


def _field_from_file(path, X):
    """The field evaluated from the documented HDF5 layout alone (plain h5py + numpy)."""
    with h5py.File(path, "r") as f:
        pi, mu, S, A = f["priors"][()], f["means"][()], f["covariances"][()], f["A"][()]
        att = np.atleast_1d(f.attrs["attractor"])
        vmax = f.attrs.get("max_speed", None)
    Xr = X - att
    logp = []
    for k in range(len(pi)):
        dx = Xr - mu[k]
        Si = np.linalg.inv(S[k])
        logp.append(np.log(pi[k]) - 0.5 * np.log(np.linalg.det(2 * np.pi * S[k]))
                    - 0.5 * np.einsum("ni,ij,nj->n", dx, Si, dx))
    L = np.array(logp).T
    h = np.exp(L - L.max(axis=1, keepdims=True))
    h /= h.sum(axis=1, keepdims=True)
    V = np.einsum("nk,kij,nj->ni", h, A, Xr)
    if vmax is not None:
        s = np.linalg.norm(V, axis=1, keepdims=True)
        V = V * np.minimum(1.0, vmax / np.maximum(s, 1e-300))
    return V


def test_recovers_known_linear_system_1d():
    a = -0.7
    t = np.linspace(0, 5, 300)
    X = np.concatenate([3.0 * np.exp(a * t), -2.0 * np.exp(a * t)])[:, None]
    res = fit_lpvds(X, a * X, K=1, speed_factor=None, tube=0.0, refine=0)
    np.testing.assert_allclose(res.model.A[0], [[a]], atol=1e-4)
    np.testing.assert_allclose(res.model.P, [[1.0]])
    assert res.rmse < 1e-3


def test_recovers_known_linear_system_2d_seds_stable():
    A = np.array([[-1.0, 2.0], [-2.5, -1.5]])
    X, Xd = _linear_demos(A, [np.array([3.0, 1.0]), np.array([-2.0, 2.5]), np.array([0.5, -3.0])])
    res = fit_lpvds(X, Xd, K=1, speed_factor=None, tube=0.0, refine=0)
    np.testing.assert_allclose(res.model.A[0], A, atol=2e-3)
    assert res.rmse < 1e-2 and res.max_eig < 0 and res.p_violation == 0.0
    # the default tube of virtual samples (width 0.05 rms|x|) biases a linear fit by O(tube^2) only
    tubed = fit_lpvds(X, Xd, K=1, speed_factor=None, refine=0)
    np.testing.assert_allclose(tubed.model.A[0], A, atol=2e-2)
    # the rollout corrections pull back at the data's rate, not the system's: a bias of (A + I)(x_j - x) on
    # each correction, small at their weight (default: tube and one refinement round)
    default = fit_lpvds(X, Xd, K=1, speed_factor=None)
    np.testing.assert_allclose(default.model.A[0], A, atol=4e-2)
    assert default.max_eig < 0


def test_learned_p_recovers_a_system_that_needs_it():
    # Hurwitz, but A + A^T is indefinite: SEDS's condition (P = I) cannot hold, a learned P can.
    A = np.array([[-1.0, 3.0], [0.0, -2.0]])
    assert np.linalg.eigvalsh(A + A.T).max() > 0
    starts = [np.array([np.cos(a), np.sin(a)]) * 3 for a in np.linspace(0, 2 * np.pi, 6, endpoint=False)]
    X, Xd = _linear_demos(A, starts, T=5.0)
    res = fit_lpvds(X, Xd, K=1, speed_factor=None, max_rate=100.0, margin=0.01, tube=0.0, refine=0)
    P = res.model.P
    assert np.linalg.eigvalsh(A.T @ P + P @ A).max() < 0  # the true system is stable under the learned V
    assert p_objective(P, X, Xd) < 1e-8
    np.testing.assert_allclose(res.model.A[0], A, atol=2e-2)
    identity = fit_lpvds(X, Xd, K=1, speed_factor=None, max_rate=100.0, margin=0.01, learn_p=False, tube=0.0,
                         refine=0)
    assert identity.rmse > 10 * res.rmse


@settings(max_examples=10, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**16), d=st.sampled_from([1, 2, 3]), K=st.integers(1, 3),
       gating=st.sampled_from(["pc", "em"]), cap=st.booleans())
def test_lyapunov_condition_holds_for_every_saved_model(tmp_path, seed, d, K, gating, cap):
    rng = np.random.default_rng(seed)
    # arbitrary (even divergent, noisy) demonstrations
    X = rng.standard_normal((60, d)) * rng.uniform(0.1, 50)
    Xd = rng.standard_normal((60, d)) * rng.uniform(0.1, 50) + rng.uniform(-2, 2) * X
    res = fit_lpvds(X, Xd, K=K, gating=gating, seed=seed, speed_factor=1.5 if cap else None,
                    attractor=rng.standard_normal(d), max_iter=300)
    m = res.model
    path = m.save(tmp_path / f"m{seed}_{d}_{K}.h5")
    with h5py.File(path, "r") as f:  # independent check from the file
        A, P = f["A"][()], f["P"][()]
        assert f.attrs["model"] == "lfd.lpvds/1"
    assert np.linalg.eigvalsh(P).min() > 0
    Q = np.transpose(A, (0, 2, 1)) @ P + P @ A
    assert np.linalg.eigvalsh(Q).max() < 0
    # the guaranteed rate c: A^T P + P A <= -2 c P (generalised eigenvalues)
    Li = np.linalg.inv(np.linalg.cholesky(P))
    assert np.linalg.eigvalsh(Li @ Q @ Li.T).max() <= -2 * res.contraction_rate * (1 - 1e-6)
    loaded = LPVDSModel.load(path)
    Xq = rng.standard_normal((50, d)) * X.std() * 2
    np.testing.assert_array_equal(loaded.velocity(Xq), m.velocity(Xq))
    np.testing.assert_allclose(_field_from_file(path, Xq), m.velocity(Xq), rtol=1e-9, atol=1e-9)


def test_file_round_trip_and_refusals(tmp_path):
    A = np.array([[-1.0, 2.0], [-2.5, -1.5]])
    X, Xd = _linear_demos(A, [np.array([3.0, 1.0]), np.array([-2.0, 2.5])])
    X = X + np.array([0.2, -0.1]) * np.linalg.norm(X, axis=1, keepdims=True)  # not linear: K = 3 matters
    m = fit_lpvds(X, Xd, K=3, attractor=np.array([1.0, 2.0])).model
    path = m.save(tmp_path / "lpv.h5")
    back = load_ds(path)
    assert isinstance(back, LPVDSModel) and back.max_speed == m.max_speed
    starts = np.array([[4.0, 3.0], [-1.0, 5.0]])
    np.testing.assert_array_equal(back.rollout(starts).final, m.rollout(starts).final)
    x = np.array([2.5, 0.5])
    np.testing.assert_array_equal(back.velocity_one(x), m.velocity_one(x))
    np.testing.assert_allclose(m.velocity_one(x), m.velocity(x[None])[0], rtol=1e-12, atol=1e-12)
    # a tampered file (one A_k made unstable) is refused on load
    with h5py.File(path, "r+") as f:
        f["A"][0] = -f["A"][0]
    with pytest.raises(TrainingError):
        LPVDSModel.load(path)
    # an unstable model is refused on save; wrong tags / missing datasets on load
    bad = LPVDSModel(m.priors, m.means, m.covariances, -m.A, m.P)
    with pytest.raises(TrainingError):
        bad.save(tmp_path / "bad.h5")
    seds_path = fit_seds(X, Xd, K=1, max_iter=20).model.save(tmp_path / "seds.h5")
    assert isinstance(load_ds(seds_path), SEDSModel)
    with pytest.raises(DataFileError):
        LPVDSModel.load(seds_path)
    with pytest.raises(DataFileError):
        load_ds(tmp_path / "missing.h5")


def test_contraction_rate_and_speed_bounds():
    rng = np.random.default_rng(3)
    t = np.linspace(0, 1, 200)[:, None]
    # a curved, partly outward-moving demonstration set
    X = np.vstack([np.hstack([10 * np.cos(3 * t + p) * (1 - t), 6 * np.sin(3 * t + p) * (1 - t)]) for p in (0, 1, 2)])
    Xd = np.vstack([np.gradient(X[i * 200:(i + 1) * 200], t[:, 0], axis=0) for i in range(3)])
    vmax = np.linalg.norm(Xd, axis=1).max()
    res = fit_lpvds(X, Xd, min_rate=0.5, speed_factor=None, seed=1)
    m = res.model
    assert res.contraction_rate >= 0.5
    Q = rng.standard_normal((2000, 2)) * 30  # far beyond the data too
    V = m.velocity(Q)
    # dV/dt = 2 x^T P f(x) <= -2 c x^T P x everywhere
    dV = 2 * np.einsum("ni,ij,nj->n", Q, m.P, V)
    assert np.all(dV <= -2 * 0.5 * np.einsum("ni,ij,nj->n", Q, m.P, Q) * (1 - 1e-9))
    # stiffness bound: |f(x)| <= sqrt(cond P) (m + s) |x|
    assert np.all(np.linalg.norm(V, axis=1) <= res.stiffness_bound * np.linalg.norm(Q, axis=1) * (1 + 1e-9))
    capped = fit_lpvds(X, Xd, min_rate=0.5, speed_factor=1.5, seed=1).model
    G = box_grid(X, 0.2)
    assert np.linalg.norm(capped.velocity(G), axis=1).max() <= 1.5 * vmax * (1 + 1e-12)
    # the cap keeps V decreasing and the rollouts arriving
    Vc = capped.velocity(Q)
    assert np.all(np.einsum("ni,ij,nj->n", Q, capped.P, Vc) < 0)
    assert capped.rollout(Q[:50], max_steps=20_000, tol=0.1, keep_paths=False).converged.all()


def test_rollout_corrections_follow_each_demo_in_order():
    # Two L-shaped demos stacked (along x, then down y to the origin), and a field that cuts every corner
    # (A = -I, straight to the target): the matched sample of each rollout only moves forward, by at most
    # the arc length the state can travel per step, and never into the other demo; each target is the
    # matched demo velocity plus the pull back onto it.
    t = np.linspace(0.0, 1.0, 100)
    leg1 = np.stack([3.0 - 2.0 * t, np.full_like(t, 2.0)], axis=1)
    leg2 = np.stack([np.full_like(t, 1.0), 2.0 - 2.0 * t], axis=1)
    demo = np.vstack([leg1, leg2[1:]]) - [1.0, 0.0]
    vel = np.gradient(demo, 0.01, axis=0)
    Xn = np.vstack([demo, demo * [1.0, -1.0]])
    Vn = np.vstack([vel, vel * [1.0, -1.0]])
    n1 = len(demo)
    gmm = GaussianMixture(np.ones(1), np.zeros((1, 2)), np.eye(2)[None] * 4.0)
    An = -np.eye(2)[None]
    S, T, J = rollout_corrections(gmm, An, Xn, Vn, np.random.default_rng(0), n_starts=60, n_steps=20,
                                  horizon=0.5, width=0.1, gain=0.7)
    Jr = J.reshape(20, 60)
    assert (np.diff(Jr, axis=0) >= 0).all()
    first = Jr[0] < n1
    assert ((Jr < n1) == first).all()  # every rollout stays on its own demo
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(Xn, axis=0), axis=1))])
    reach = 3.0 * (0.5 / 20) * np.linalg.norm(Vn, axis=1).max()
    assert (np.diff(arc[Jr], axis=0) <= reach + 1e-12).all()
    np.testing.assert_allclose(T, Vn[J] + 0.7 * (Xn[J] - S))
    # the states are the field's own forward-Euler rollout: each step moves by dt * (-x)
    Sr = S.reshape(20, 60, 2)
    np.testing.assert_allclose(Sr[1:], Sr[:-1] * (1.0 - 0.5 / 20), atol=1e-12)


def test_sample_weight_equals_repeating_samples():
    # weight sqrt(3) on a sample's residual is the same problem as that sample three times (the objective only
    # scales, the ridge with it)
    rng = np.random.default_rng(4)
    X = rng.standard_normal((40, 2))
    V = -X + 0.3 * rng.standard_normal((40, 2))
    H = rng.dirichlet([1.0, 1.0], size=40)
    w = np.ones(40)
    w[:5] = np.sqrt(3.0)
    rep = np.concatenate([np.arange(40), np.arange(5), np.arange(5)])
    Aw, _ = solve_dynamics(X, V, H, np.eye(2), 0.05, 10.0, 10.0, sample_weight=w, tol=1e-10, max_iter=20000)
    Ar, _ = solve_dynamics(X[rep], V[rep], H[rep], np.eye(2), 0.05, 10.0, 10.0, tol=1e-10, max_iter=20000)
    np.testing.assert_allclose(Aw, Ar, atol=1e-6)


def test_refinement_is_optional_and_validated():
    A = np.array([[-1.0, 2.0], [-2.5, -1.5]])
    X, Xd = _linear_demos(A, [np.array([3.0, 1.0]), np.array([-2.0, 2.5])])
    plain = fit_lpvds(X, Xd, K=2, refine=0)
    zero_weight = fit_lpvds(X, Xd, K=2, refine_weight=0.0)
    np.testing.assert_array_equal(plain.model.A, zero_weight.model.A)
    refined = fit_lpvds(X, Xd, K=2)
    assert refined.model.metadata["refine"] == 1 and refined.max_eig < 0
    with pytest.raises(InvalidInputError):
        fit_lpvds(X, Xd, K=2, refine=-1)


def test_fista_matches_the_unconstrained_optimum_when_inactive():
    rng = np.random.default_rng(0)
    X = rng.standard_normal((300, 2))
    A_true = np.array([[-1.0, 0.5], [-0.5, -2.0]])
    Xd = X @ A_true.T + 0.01 * rng.standard_normal((300, 2))
    H = np.ones((300, 1))
    A, _ = solve_dynamics(X, Xd, H, np.eye(2), 0.01, 100.0, 100.0, ridge=0.0, tol=1e-12, max_iter=20_000)
    W, *_ = np.linalg.lstsq(X, Xd, rcond=None)
    np.testing.assert_allclose(A[0], W.T, atol=1e-6)


@pytest.mark.parametrize("d", [2, 3])
def test_p_objective_gradient_matches_finite_differences(d):
    from scipy.optimize import approx_fprime

    rng = np.random.default_rng(d)
    X = rng.standard_normal((150, d))
    Xd = -X @ rng.standard_normal((d, d)) + 0.3 * rng.standard_normal((150, d))  # partly outward: active terms

    def plain(theta):  # the objective written from its definition
        P = _p_from_params(theta, d)
        return p_objective(P, X, Xd, 0.1) + 1e-3 * float((np.log(np.linalg.eigvalsh(P)) ** 2).mean())

    for _ in range(3):
        theta = rng.uniform(-1.0, 1.0, d * (d + 1) // 2)
        f, g = _p_loss(theta, X, Xd, 0.1, 1e-3)
        assert f == pytest.approx(plain(theta), rel=1e-12)
        np.testing.assert_allclose(g, approx_fprime(theta, plain, 1e-7), atol=1e-6)


def test_gating_keeps_the_most_likely_of_its_initialisations():
    from lfd.learn.gmm import GaussianMixture, select_k
    from lfd.learn.lpvds import fit_gating, gating_features

    t = np.linspace(0, 1, 300)[:, None]
    X = np.vstack([np.hstack([np.cos(4 * t + p) * (1 - t), np.sin(4 * t + p) * (1 - t)]) for p in (0, 2)])
    V = np.vstack([np.gradient(X[i * 300:(i + 1) * 300], t[:, 0], axis=0) for i in range(2)])
    Zs = gating_features(X, V, "pc", 0.5)[::3]  # every 3rd sample: min(10, 600 // 200)
    # one EM per K at tolerance 1e-6 is plain BIC model selection (the setting before the restarts)
    ref = select_k(Zs, range(1, 16), "bic", seed=4, reg_covar=1e-4).model
    np.testing.assert_array_equal(fit_gating(X, V, None, seed=4, n_init=1, em_tol=1e-6).means, ref.means[:, :2])
    # with restarts: the most likely of the n_init fits from one seeded stream
    rng = np.random.default_rng(4)
    fits = [GaussianMixture().fit(Zs, 4, rng=rng, reg_covar=1e-4, tol=1e-4) for _ in range(3)]
    best = max(fits, key=lambda f: f.log_likelihood(Zs))
    assert best.log_likelihood(Zs) >= fits[0].log_likelihood(Zs)
    np.testing.assert_array_equal(fit_gating(X, V, 4, seed=4, n_init=3, em_tol=1e-4).means, best.means[:, :2])
    with pytest.raises(InvalidInputError):
        fit_gating(X, V, None, n_init=0)


def test_p_is_scale_free_and_validated():
    X = np.random.default_rng(1).standard_normal((100, 2))
    Xd = -X
    P = fit_p(X, Xd)
    assert abs(np.linalg.det(P) - 1) < 1e-9 and p_objective(P, X, Xd) == 0.0
    assert p_objective(3 * P, X, -Xd) == pytest.approx(p_objective(P, X, -Xd))
    with pytest.raises(InvalidInputError):
        fit_lpvds(X, Xd, gating="foo")
    with pytest.raises(InvalidInputError):
        fit_lpvds(X, Xd, max_rate=0.01, margin=0.05)


def test_both_learners_satisfy_the_ds_interface():
    A = np.array([[-1.0, 2.0], [-2.5, -1.5]])
    X, Xd = _linear_demos(A, [np.array([3.0, 1.0]), np.array([-2.0, 2.5])])
    for m in (fit_seds(X, Xd, K=1, max_iter=20).model, fit_lpvds(X, Xd, K=1).model):
        assert isinstance(m, DynamicalSystem)
        assert m.check_stability() < 0
        ro = m.rollout(np.array([[3.0, 1.0]]), tol=0.01)
        assert ro.converged.all() and ro.paths[0].shape[1] == m.d


def test_cli_train_and_eval_lpvds(tmp_path):
    runner = CliRunner()
    demos = write_csv_demos(tmp_path / "demos")
    out = tmp_path / "out" / "lpv.h5"
    res = runner.invoke(app, ["train-seds", "--method", "lpvds", "--demos", str(demos), "--K", "2", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "LPV-DS K = 2" in res.output and out.exists() and (out.parent / "metrics.json").exists()
    metrics = json.loads((out.parent / "metrics.json").read_text())
    assert metrics["method"] == "lpvds" and metrics["max_eig"] < 0
    res = runner.invoke(app, ["eval-seds", str(out), "--demos", str(demos), "--json", "--n-random", "10"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    assert data["model"] == "lfd.lpvds/1" and data["converged_fraction"] == 1.0 and data["rmse"] < 0.1
    assert data["speed_multiple"] <= 1.5 + 1e-9
    for bad in (["--method", "foo"], ["--method", "lpvds", "--select-k", "aic"], ["--method", "lpvds", "--gating", "x"],
                ["--method", "lpvds", "--max-rate", "0"]):
        res = runner.invoke(app, ["train-seds", "--demos", str(demos), *bad, "--out", str(tmp_path / "x.h5")])
        assert res.exit_code == 2, (bad, res.output)


@pytest.mark.skipif(not (LASA / "Angle.mat").is_file(), reason="LASA data not available")
def test_lasa_shape_is_stable_and_tame():
    from lfd.io.demos import load_lasa, stack_demos
    from lfd.learn.dynamical_system import speed_ratio
    from lfd.learn.metrics import converged_fraction, evaluate_ds, random_starts

    demos = [d.subsample(2) for d in load_lasa(LASA / "Angle.mat")]
    X, Xd, att = stack_demos(demos[:4])
    res = fit_lpvds(X, Xd, attractor=att)
    m = res.model
    ev = evaluate_ds(m, [(d.pos, d.vel) for d in demos[4:]])
    assert ev.rmse < 12 and res.max_eig < 0
    pts = np.vstack([d.pos for d in demos])
    starts = random_starts(pts, 20, np.random.default_rng(0))
    assert converged_fraction(m, starts) == 1.0
    assert speed_ratio(m, pts, np.linalg.norm(Xd, axis=1)) <= 1.5 + 1e-9
