"""GMM (EM, BIC/AIC) and GMR against closed-form truth."""

import numpy as np
import pytest

from lfd.errors import InvalidInputError
from lfd.learn import GMR, GaussianMixture, select_k


def test_gmr_single_gaussian_equals_closed_form_conditional():
    rng = np.random.default_rng(0)
    D = 5
    B = rng.standard_normal((D, D))
    cov = B @ B.T + 0.5 * np.eye(D)
    mu = rng.standard_normal(D)
    i, o = [0, 3], [1, 2, 4]
    gmr = GMR([1.0], mu[None], cov[None], i, o)
    X = rng.standard_normal((7, 2))
    mean, C = gmr.predict(X, return_cov=True)
    S_ii, S_oi, S_oo = cov[np.ix_(i, i)], cov[np.ix_(o, i)], cov[np.ix_(o, o)]
    expected = mu[o] + (X - mu[i]) @ np.linalg.solve(S_ii, S_oi.T)
    np.testing.assert_allclose(mean, expected, atol=1e-12)
    np.testing.assert_allclose(C[3], S_oo - S_oi @ np.linalg.solve(S_ii, S_oi.T), atol=1e-12)
    np.testing.assert_allclose(gmr.predict_one(X[2]), expected[2], atol=1e-12)


def test_conditioning_on_x2_gives_variance_0_3():
    gmr = GMR([1.0], [[0.0, 0.0]], [[[0.5, -1.0], [-1.0, 5.0]]], in_dims=[1], out_dims=[0])
    _, cov = gmr.predict([[0.7]], return_cov=True)
    assert cov[0, 0, 0] == pytest.approx(0.3)


def test_gmr_mixture_batch_matches_one_by_one_and_reference_formula():
    rng = np.random.default_rng(1)
    K, D = 4, 6
    means = rng.standard_normal((K, D)) * 2
    B = rng.standard_normal((K, D, D))
    covs = B @ np.transpose(B, (0, 2, 1)) + np.eye(D)
    pri = rng.dirichlet(np.ones(K))
    gmr = GMR(pri, means, covs, [0, 1, 2])
    X = rng.standard_normal((50, 3)) * 3
    Y = gmr.predict(X)
    # reference: eq. (9)-(10) of Appendix A.2, with scipy densities
    from scipy.stats import multivariate_normal

    dens = np.stack([pri[k] * multivariate_normal(means[k, :3], covs[k, :3, :3]).pdf(X) for k in range(K)], 1)
    h = dens / dens.sum(1, keepdims=True)
    ref = sum(h[:, [k]] * (means[k, 3:] + (X - means[k, :3]) @ np.linalg.solve(covs[k, :3, :3],
                                                                             covs[k, :3, 3:])) for k in range(K))
    np.testing.assert_allclose(Y, ref, atol=1e-9)
    np.testing.assert_allclose(np.stack([gmr.predict_one(x) for x in X]), Y, atol=1e-9)
    big = np.repeat(X, 400, axis=0)  # > one chunk
    np.testing.assert_allclose(gmr.predict(big)[::400], Y, atol=1e-9)


def test_gmr_rejects_overlapping_dims():
    with pytest.raises(InvalidInputError, match="disjoint"):
        GMR([1.0], [[0.0, 0.0]], [np.eye(2)], [0], [0])


def _clusters(rng, n=300):
    centres = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]])
    X = np.vstack([c + rng.standard_normal((n, 2)) * [1.0, 0.5] for c in centres])
    return centres, X


def test_em_recovers_well_separated_clusters():
    rng = np.random.default_rng(2)
    centres, X = _clusters(rng)
    g = GaussianMixture().fit(X, 3, seed=3)
    order = [int(np.argmin(np.linalg.norm(g.means - c, axis=1))) for c in centres]
    assert sorted(order) == [0, 1, 2]
    np.testing.assert_allclose(g.means[order], centres, atol=0.2)
    np.testing.assert_allclose(g.priors[order], 1 / 3, atol=0.02)
    for k in order:
        np.testing.assert_allclose(np.diag(g.covariances[k]), [1.0, 0.25], rtol=0.25)


def test_bic_and_aic_choose_three_clusters():
    rng = np.random.default_rng(4)
    _, X = _clusters(rng)
    assert select_k(X, range(1, 6), "bic", seed=0).k == 3
    res = select_k(X, range(1, 6), "aic", seed=0)
    assert res.k >= 3 and set(res.scores) == {1, 2, 3, 4, 5}
    with pytest.raises(InvalidInputError, match="criterion"):
        select_k(X, range(1, 3), "foo")


def test_gmm_save_load_identical(tmp_path):
    rng = np.random.default_rng(5)
    _, X = _clusters(rng, 50)
    g = GaussianMixture().fit(X, 3, seed=0)
    g.save(tmp_path / "g.h5")
    g2 = GaussianMixture.load(tmp_path / "g.h5")
    np.testing.assert_array_equal(g.score_samples(X), g2.score_samples(X))
    np.testing.assert_array_equal(g.predict_proba(X), g2.predict_proba(X))
