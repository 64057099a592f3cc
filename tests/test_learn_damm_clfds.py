"""DAMM gating, WSAQF Lyapunov candidate, CLF-DS and the LASA split: properties checked on samples."""

from __future__ import annotations

import numpy as np
import pytest

from lfd.learn.clfds import CLFDSModel, fit_clfds
from lfd.learn.damm import fit_dp_mixture
from lfd.learn.dynamical_system import box_grid, load_ds
from lfd.learn.lyapunov_wsaqf import WSAQF, _loss_grad, fit_wsaqf


def _spiral(n: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """A stroke that first moves away from the target then loops in: no quadratic V decreases along it."""
    t = np.linspace(0.0, 1.0, n)
    r = 10.0 * (1.0 - t) + 2.0 * np.sin(np.pi * t)
    th = 4.0 * t
    X = np.stack([r * np.cos(th), r * np.sin(th)], axis=1)
    V = np.gradient(X, t / 10.0, axis=0)
    V[-1] = 0.0
    return X - X[-1], V


def test_dp_mixture_infers_number_of_clusters():
    rng = np.random.default_rng(0)
    centres = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 3.0], [3.0, 3.0]])
    Z = np.vstack([c + 0.3 * rng.standard_normal((80, 2)) for c in centres])
    for truncation in (8, 24):  # the data, not the truncation, decide K
        fit = fit_dp_mixture(Z, prior_scale=1.0, truncation=truncation, seed=1)
        assert fit.mixture.n_components == 4
        found = fit.mixture.means[np.argsort(fit.mixture.means @ [1.0, 10.0])]
        assert np.allclose(found, centres, atol=0.15)


def test_wsaqf_positive_and_only_critical_point_at_target():
    rng = np.random.default_rng(2)
    L = rng.standard_normal((3, 2, 2))
    V = WSAQF(np.array([[2.0, 0.3], [0.3, 1.0]]), L @ np.transpose(L, (0, 2, 1)), rng.standard_normal((3, 2)) * 3)
    X = box_grid(np.array([[-10.0, -10.0], [10.0, 10.0]]), 0.2, 61)
    X = X[np.linalg.norm(X, axis=1) > 1e-9]
    val, G = V.value_and_grad(X)
    assert val.min() > 0 and V.value_and_grad(np.zeros((1, 2)))[0][0] == 0.0
    assert np.all((X * G).sum(axis=1) > 0)  # x . grad V > 0: no other critical point
    e = 1e-6  # gradient against central differences
    num = np.stack([(V.value_and_grad(X + e * u)[0] - V.value_and_grad(X - e * u)[0]) / (2 * e)
                    for u in np.eye(2)], axis=1)
    assert np.allclose(num, G, rtol=1e-4, atol=1e-5 * np.abs(G).max())


def test_wsaqf_loss_gradient_matches_finite_differences():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(40, 2))
    Vv = -X + 0.8 * rng.normal(size=(40, 2))
    th = 0.7 * rng.normal(size=3 + 3 * 5)
    _, g = _loss_grad(th, 2, 3, X, Vv, 0.05, 1e-3)
    e = 1e-6
    num = [(_loss_grad(th + e * u, 2, 3, X, Vv, 0.05, 1e-3)[0] - _loss_grad(th - e * u, 2, 3, X, Vv, 0.05, 1e-3)[0])
           / (2 * e) for u in np.eye(len(th))]
    assert np.allclose(num, g, atol=1e-8)


def test_wsaqf_and_warp_fits_beat_quadratic_where_the_motion_loops():
    from lasa_data import LASA  # $LFD_LASA or ../shared/lasa; CI fails if missing
    from lfd.io.demos import load_lasa, stack_demos
    from lfd.learn.lpvds import fit_p
    from lfd.learn.lyapunov_warp import fit_warp, warp_objective
    from lfd.learn.lyapunov_wsaqf import wsaqf_objective

    X, V, _ = stack_demos([d.subsample(2) for d in load_lasa(LASA / "DoubleBendedLine.mat")][:4])
    Xn, Vn = X / np.sqrt((X * X).sum(1).mean()), V / np.sqrt((V * V).sum(1).mean())
    quad = fit_wsaqf(Xn, Vn, n_asym=0, rate=0.05, n_starts=1)
    rich = fit_wsaqf(Xn, Vn, n_asym=3, rate=0.05, n_starts=1)
    assert wsaqf_objective(rich, Xn, Vn, 0.05) < 0.5 * wsaqf_objective(quad, Xn, Vn, 0.05)
    P = fit_p(Xn, Vn, 0.05)
    unwarped = fit_warp(Xn, Vn, rate=0.05, P0=P, max_iter=0)  # the P-QLF quadratic itself
    warped = fit_warp(Xn, Vn, rate=0.05, P0=P, subsample=150, max_iter=60)
    assert warped.lipschitz() < 0.9
    assert warp_objective(warped, Xn, Vn, 0.05) < 0.7 * warp_objective(unwarped, Xn, Vn, 0.05)


@pytest.fixture(scope="module")
def clf_fit():
    X, V = _spiral()
    att = np.array([1.0, -2.0])
    return fit_clfds(X, V, attractor=att, seed=0), X, att


def test_clfds_decreases_v_over_enlarged_box_and_arrives(clf_fit):
    r, X, att = clf_fit
    pts = box_grid(X + att, 0.2, 51)
    pts = pts[np.linalg.norm(pts - att, axis=1) > 1e-6]
    assert r.model.decrease_on(pts).max() <= 1e-8
    rng = np.random.default_rng(3)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    ro = r.model.rollout(rng.uniform(lo, hi, (20, 2)), max_steps=20_000, tol=0.5, keep_paths=False)
    assert ro.converged.all()
    assert r.model.check_stability(points=pts) < 0


def test_clfds_save_load_round_trip(clf_fit, tmp_path):
    r, X, att = clf_fit
    path = r.model.save(tmp_path / "m.h5")
    m2 = load_ds(path)
    assert isinstance(m2, CLFDSModel)
    assert np.allclose(m2.velocity(X[::37] + att), r.model.velocity(X[::37] + att))


def test_damm_lpvds_models_are_stable():
    from lfd.learn.lpvds import fit_lpvds

    X, V = _spiral()
    r = fit_lpvds(X, V, gating="damm", seed=0)
    assert r.K >= 2 and r.max_eig < 0
    pts = box_grid(X, 0.2, 41)
    vel = r.model.velocity(pts)
    assert np.all(np.einsum("ij,jk,ik->i", pts, r.model.P, vel)[np.linalg.norm(pts, axis=1) > 1e-6] < 0)


def test_multi_pattern_split_keeps_every_pattern():
    from lfd.io.demos import make_demo
    from lfd.io.lasa import pattern_groups, split_demos

    t = np.linspace(0, 1, 20)
    demos = [make_demo(t, np.outer(1 - t, s)) for s in ([10, 0], [10.5, 0.2], [9.8, 0], [-10, 0], [-10, 0.4])]
    assert pattern_groups(demos) == [[0, 1, 2], [3, 4]]
    train, test = split_demos(demos, multi_pattern=True)
    assert len(train) == 3 and len(test) == 2
    assert {round(float(d.pos[0, 0])) for d in train} == {10, -10}


def test_clfds_in_3d_decreases_v_and_arrives():
    t = np.linspace(0.0, 1.0, 300)
    X = np.stack([np.cos(5 * t) * (1 - t), np.sin(5 * t) * (1 - t), 0.5 * (1 - t) ** 2], axis=1) * 0.3
    V = np.gradient(X, t * 4.0, axis=0)
    X, V = X - X[-1], np.vstack([V[:-1], np.zeros((1, 3))])
    r = fit_clfds(X, V, seed=0)
    pts = box_grid(X, 0.2, 15)
    pts = pts[np.linalg.norm(pts, axis=1) > 1e-6]
    assert r.model.decrease_on(pts).max() <= 1e-8
    ro = r.model.rollout(pts[::97], max_steps=20_000, tol=0.01, keep_paths=False)
    assert ro.converged.all()


def test_wsaqf_condition_bound_holds_and_gradient_matches():
    from lfd.learn.lyapunov_wsaqf import condition_floor

    rng = np.random.default_rng(4)
    X = rng.normal(size=(60, 2))
    Vv = np.stack([-X[:, 0], 0.05 * X[:, 1]], axis=1)  # barely decreasing along x_2: favours a thin x^T P_0 x
    free = fit_wsaqf(X, Vv, n_asym=0, rate=0.0, n_starts=1)
    bounded = fit_wsaqf(X, Vv, n_asym=0, rate=0.0, n_starts=1, max_condition=50.0)
    e_free, e_b = np.linalg.eigvalsh(free.P0), np.linalg.eigvalsh(bounded.P0)
    assert e_free[1] / e_free[0] > 50.0 and e_b[1] / e_b[0] <= 50.0 * (1 + 1e-9)
    eps = condition_floor(50.0, 2)
    th = 0.7 * rng.normal(size=3 + 2 * 5)
    _, g = _loss_grad(th, 2, 2, X, Vv, 0.05, 1e-3, eps)
    e = 1e-6
    num = [(_loss_grad(th + e * u, 2, 2, X, Vv, 0.05, 1e-3, eps)[0]
            - _loss_grad(th - e * u, 2, 2, X, Vv, 0.05, 1e-3, eps)[0]) / (2 * e) for u in np.eye(len(th))]
    assert np.allclose(num, g, atol=1e-8)


@pytest.mark.parametrize(("cond", "arrives"), [(1e3, False), (100.0, True)])
def test_euler_rollouts_stall_in_a_valley_narrower_than_a_step(cond, arrives):
    """V = x^T P_0 x with a weak axis along which the mixture field expands at the data's rate (1/s). The
    corrected field decreases V in continuous time for any condition number, but forward Euler (0.01 s) only
    follows the valley when it is wider than a step: cond(P_0) <= 1 / (dt r) = 100."""
    V = WSAQF(np.diag([1.0, 1.0 / cond]), np.zeros((0, 2, 2)), np.zeros((0, 2)))
    model = CLFDSModel([1.0], [[0.0, 0.0]], [1e4 * np.eye(2)], [np.diag([-1.0, 1.0])], V, rate=0.1)
    pts = box_grid(np.array([[-30.0, -30.0], [30.0, 30.0]]), 0.0, 21)
    pts = pts[np.linalg.norm(pts, axis=1) > 1e-6]
    assert model.decrease_on(pts).max() <= 1e-8  # the continuous-time guarantee holds either way
    starts = np.array([[5.0, 30.0], [0.5, -25.0], [-3.0, 20.0]])
    with np.errstate(all="ignore"):
        ro = model.rollout(starts, dt=0.01, max_steps=5_000, tol=1.0, keep_paths=False)
    assert bool(ro.converged.all()) is arrives  # arriving takes about 35 s at the guaranteed rate 0.1 / s


def test_warped_quadratic_is_a_lyapunov_candidate():
    from lfd.learn.lyapunov_warp import WarpedQuadratic

    rng = np.random.default_rng(5)
    C = rng.uniform(-8, 8, (6, 2))
    W = rng.standard_normal((6, 2))
    W *= 0.95 * 2.0 * np.exp(0.5) / np.linalg.norm(W, axis=1).sum()  # Lipschitz bound 0.95 at width 2
    V = WarpedQuadratic(np.array([[2.0, 0.4], [0.4, 0.5]]), C, W, 2.0)
    assert 0.9 < V.lipschitz() < 1.0
    X = box_grid(np.array([[-10.0, -10.0], [10.0, 10.0]]), 0.2, 61)
    X = X[np.linalg.norm(X, axis=1) > 1e-9]
    val, G = V.value_and_grad(X)
    lam = np.linalg.eigvalsh(V.P).min() * (1 - V.lipschitz()) ** 2
    assert V.value_and_grad(np.zeros((1, 2)))[0][0] < 1e-24
    assert np.all(val >= lam * (X * X).sum(axis=1) * (1 - 1e-9))  # positive definite, radially unbounded
    assert np.linalg.norm(G, axis=1).min() > 0  # no critical point but the target
    phi, _ = V.warp(X)
    i, j = rng.integers(len(X), size=(2, 400))
    far = np.linalg.norm(X[i] - X[j], axis=1) > 0
    ratio = np.linalg.norm(phi[i] - phi[j], axis=1)[far] / np.linalg.norm(X[i] - X[j], axis=1)[far]
    assert ratio.min() >= 1 - V.lipschitz() - 1e-9  # injective: a diffeomorphism onto its image
    e = 1e-6
    num = np.stack([(V.value_and_grad(X + e * u)[0] - V.value_and_grad(X - e * u)[0]) / (2 * e)
                    for u in np.eye(2)], axis=1)
    assert np.allclose(num, G, rtol=1e-4, atol=1e-5 * np.abs(G).max())


def test_clfds_with_warped_quadratic_decreases_v_and_round_trips(tmp_path):
    from lfd.learn.lyapunov_warp import WarpedQuadratic

    X, V = _spiral()
    r = fit_clfds(X, V, seed=0, lyapunov="warp")
    assert isinstance(r.model.lyapunov, WarpedQuadratic) and r.model.lyapunov.lipschitz() < 1.0
    pts = box_grid(X, 0.2, 51)
    pts = pts[np.linalg.norm(pts, axis=1) > 1e-6]
    assert r.model.decrease_on(pts).max() <= 1e-8
    assert r.model.check_stability(points=pts) < 0
    m2 = load_ds(r.model.save(tmp_path / "w.h5"))
    assert np.allclose(m2.velocity(X[::37]), r.model.velocity(X[::37]))
