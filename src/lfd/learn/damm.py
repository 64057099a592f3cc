"""Directionality-aware mixture gating: a Dirichlet-process Gaussian mixture over positions and heading, its
number of components inferred from the data (after the DAMM idea of Sun, Gao, Li & Figueroa, RA-L 2024).

The features are ``z = [x, w xdot / |xdot|]`` (normalised positions, rms 1, and the heading scaled by ``w``):
two samples are in the same component only when they are near each other *and* move the same way, so the
components follow the motion. The mixture is a truncated stick-breaking Dirichlet process (concentration
``alpha``) with a Normal-Wishart prior on each component, fitted by mean-field variational Bayes (Blei &
Jordan 2006; the updates of Bishop, PRML 10.2, with the stick-breaking weights): every update is one batch
operation over all samples and components. The prior's covariance scale ``prior_scale`` (in feature units)
sets the granularity; the data decide how many of the ``truncation`` components are used, and components
left with fewer than ``min_count`` effective samples are dropped. This replaces BIC over K: one fit instead
of one per K.

Returns a :class:`lfd.learn.gmm.GaussianMixture` (the position marginal, for the LPV-DS gating): the stability
of the DS built on it does not depend on the gating at all (any positive weights summing to one keep
``sum_k h_k A_k`` inside the convex set of the A_k), so every guarantee of :mod:`lfd.learn.lpvds` stands.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import digamma

from lfd.errors import InvalidInputError
from lfd.learn.gmm import GaussianMixture, kmeans_pp

#: Default weight of the heading in the features (positions normalised to rms 1).
DEFAULT_DAMM_DIRECTION_WEIGHT = 1.0
#: Default prior standard deviation of a component, in feature units.
DEFAULT_PRIOR_SCALE = 0.15
#: Default Dirichlet-process concentration.
DEFAULT_ALPHA = 1.0
#: Default truncation (components at most).
DEFAULT_TRUNCATION = 24


@dataclass(frozen=True)
class DPMixture:
    """A variational Dirichlet-process mixture fit.

    Attributes:
        mixture: the used components (expected weights, posterior mean means and covariances), features.
        counts: effective samples per kept component, shape (K,).
        iterations: variational updates run.
        converged: the counts changed by less than the tolerance.
    """

    mixture: GaussianMixture
    counts: np.ndarray
    iterations: int
    converged: bool


def _expected_log_weights(counts: np.ndarray, alpha: float) -> np.ndarray:
    """``E[log pi_k]`` under the stick-breaking posterior ``v_k ~ Beta(1 + N_k, alpha + sum_{j>k} N_j)``."""
    tail = np.concatenate([np.cumsum(counts[::-1])[::-1][1:], [0.0]])
    g1, g2 = 1.0 + counts, alpha + tail
    dsum = digamma(g1 + g2)
    elog_v, elog_1mv = digamma(g1) - dsum, digamma(g2) - dsum
    elog_v[-1], elog_1mv[-1] = 0.0, -np.inf  # the last stick takes the rest
    return elog_v + np.concatenate([[0.0], np.cumsum(elog_1mv[:-1])])


def fit_dp_mixture(
    Z: np.ndarray,
    *,
    prior_scale: float = DEFAULT_PRIOR_SCALE,
    alpha: float = DEFAULT_ALPHA,
    truncation: int = DEFAULT_TRUNCATION,
    max_iter: int = 300,
    tol: float = 1e-3,
    min_count: float = 2.0,
    seed: int = 0,
) -> DPMixture:
    """Variational Dirichlet-process Gaussian mixture of the rows of ``Z`` (N, D).

    Prior: mean ``m0 = mean(Z)`` with strength ``beta0 = 1e-3``, Wishart with ``nu0 = D + 2`` degrees of
    freedom and expected covariance ``prior_scale^2 I``. Initialised from a k-means++ hard assignment to
    ``truncation`` centres (seeded), components sorted by size after every update (the stick-breaking prior
    favours the first). Stops when no component's count changes by more than ``tol N``.
    """
    Z = np.asarray(Z, dtype=float)
    if Z.ndim != 2 or len(Z) < 2:
        raise InvalidInputError(f"Z: expected shape (N, D) with N >= 2, got {Z.shape}")
    if not (prior_scale > 0 and alpha > 0 and int(truncation) >= 1):
        raise InvalidInputError(f"prior_scale, alpha and truncation must be positive, got {prior_scale}, {alpha}, "
                                f"{truncation}")
    N, D = Z.shape
    T = min(int(truncation), N)
    rng = np.random.default_rng(seed)
    m0, beta0, nu0 = Z.mean(axis=0), 1e-3, D + 2.0
    W0inv = (nu0 - D - 1.0) * prior_scale ** 2 * np.eye(D)  # E[Sigma] = W0^-1 / (nu0 - D - 1)
    centres = kmeans_pp(Z, T, rng)
    R = np.zeros((N, T))
    R[np.arange(N), ((Z[:, None, :] - centres[None]) ** 2).sum(axis=2).argmin(axis=1)] = 1.0
    counts_prev = R.sum(axis=0)
    it, converged = 0, False
    for it in range(1, int(max_iter) + 1):  # noqa: B007
        # M-step: posterior Normal-Wishart per component, sorted by size.
        order = np.argsort(-R.sum(axis=0), kind="stable")
        R = R[:, order]
        Nk = R.sum(axis=0)
        xbar = (R.T @ Z) / np.maximum(Nk, 1e-12)[:, None]
        dZ = Z[None, :, :] - xbar[:, None, :]  # (T, N, D)
        S = np.einsum("nk,kni,knj->kij", R, dZ, dZ)
        beta, nu = beta0 + Nk, nu0 + Nk
        m = (beta0 * m0 + Nk[:, None] * xbar) / beta[:, None]
        dm = xbar - m0
        Winv = W0inv + S + (beta0 * Nk / beta)[:, None, None] * np.einsum("ki,kj->kij", dm, dm)
        L = np.linalg.cholesky(Winv)
        logdet_Winv = 2.0 * np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)
        # E-step: responsibilities.
        elog_lam = digamma(0.5 * (nu[:, None] - np.arange(D)[None, :])).sum(axis=1) + D * np.log(2.0) - logdet_Winv
        diff = Z[None, :, :] - m[:, None, :]
        sol = np.linalg.solve(L[:, None, :, :], diff[..., None])[..., 0]  # L^-1 (z - m)
        maha = nu[:, None] * (sol * sol).sum(axis=2) + D / beta[:, None]  # (T, N)
        logr = (_expected_log_weights(Nk, alpha) + 0.5 * elog_lam)[None, :] - 0.5 * maha.T
        logr -= logr.max(axis=1, keepdims=True)
        R = np.exp(logr)
        R /= R.sum(axis=1, keepdims=True)
        counts = R.sum(axis=0)
        if np.abs(counts - counts_prev[order]).max() <= tol * N:
            converged = True
            break
        counts_prev = counts
    Nk = R.sum(axis=0)
    keep = np.flatnonzero(Nk >= min_count)
    if keep.size == 0:
        keep = np.array([int(Nk.argmax())])
    Rk = R[:, keep]
    Nk = Rk.sum(axis=0)
    xbar = (Rk.T @ Z) / Nk[:, None]
    dZ = Z[None, :, :] - xbar[:, None, :]
    S = np.einsum("nk,kni,knj->kij", Rk, dZ, dZ)
    beta, nu = beta0 + Nk, nu0 + Nk
    m = (beta0 * m0 + Nk[:, None] * xbar) / beta[:, None]
    dm = xbar - m0
    Winv = W0inv + S + (beta0 * Nk / beta)[:, None, None] * np.einsum("ki,kj->kij", dm, dm)
    cov = Winv / (nu - D - 1.0)[:, None, None]
    return DPMixture(GaussianMixture(Nk / Nk.sum(), m, cov), Nk, it, converged)


def fit_damm_gating(
    Xn: np.ndarray,
    Vn: np.ndarray,
    *,
    direction_weight: float = DEFAULT_DAMM_DIRECTION_WEIGHT,
    prior_scale: float = DEFAULT_PRIOR_SCALE,
    alpha: float = DEFAULT_ALPHA,
    truncation: int = DEFAULT_TRUNCATION,
    subsample: int = 10,
    seed: int = 0,
) -> GaussianMixture:
    """The LPV-DS gating (position marginal, normalised units) of a Dirichlet-process mixture over positions and
    heading of every n-th sample, ``n = min(subsample, max(1, N // 200))`` (see :func:`fit_dp_mixture`)."""
    Xn, Vn = np.asarray(Xn, dtype=float), np.asarray(Vn, dtype=float)
    d = Xn.shape[1]
    s = np.linalg.norm(Vn, axis=1, keepdims=True)
    heading = np.where(s > 1e-3, Vn / np.maximum(s, 1e-300), 0.0)
    Z = np.hstack([Xn, float(direction_weight) * heading])
    step = min(max(int(subsample), 1), max(1, len(Xn) // 200))
    fit = fit_dp_mixture(Z[::step], prior_scale=prior_scale, alpha=alpha, truncation=truncation, seed=seed)
    g = fit.mixture
    return GaussianMixture(g.priors, g.means[:, :d], g.covariances[:, :d, :d] + 1e-6 * np.eye(d))


__all__ = [
    "DEFAULT_ALPHA",
    "DEFAULT_DAMM_DIRECTION_WEIGHT",
    "DEFAULT_PRIOR_SCALE",
    "DEFAULT_TRUNCATION",
    "DPMixture",
    "fit_damm_gating",
    "fit_dp_mixture",
]
