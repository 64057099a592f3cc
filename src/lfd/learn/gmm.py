"""Gaussian mixture models fitted by EM (k-means++ initialisation), with BIC/AIC model selection.

Pure numpy. All randomness comes from ``np.random.default_rng(seed)``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError, TrainingError
from lfd.validation import check_array

_LOG_2PI = float(np.log(2.0 * np.pi))


def log_gaussian(X: np.ndarray, means: np.ndarray, covariances: np.ndarray) -> np.ndarray:
    """Log density of every sample under every component.

    Args:
        X: samples, shape (N, D).
        means: shape (K, D).
        covariances: shape (K, D, D), symmetric positive definite.

    Returns:
        shape (N, K): ``log N(X[n] | means[k], covariances[k])``.
    """
    D = X.shape[1]
    chol = np.linalg.cholesky(covariances)  # (K, D, D)
    eye = np.broadcast_to(np.eye(D), chol.shape)
    chol_inv = np.linalg.solve(chol, eye)  # (K, D, D) lower triangular inverse
    # z[n, k] = L_k^-1 (x_n - mu_k)
    z = np.einsum("kij,nj->nki", chol_inv, X) - np.einsum("kij,kj->ki", chol_inv, means)[None]
    maha = np.einsum("nki,nki->nk", z, z)
    log_det = 2.0 * np.log(np.diagonal(chol, axis1=1, axis2=2)).sum(axis=1)  # (K,)
    return -0.5 * (D * _LOG_2PI + log_det[None, :] + maha)


def logsumexp_rows(L: np.ndarray) -> np.ndarray:
    """``log(sum(exp(L), axis=1))`` computed stably; shape (N,) for L of shape (N, K)."""
    m = L.max(axis=1, keepdims=True)
    m = np.where(np.isfinite(m), m, 0.0)
    return (m + np.log(np.exp(L - m).sum(axis=1, keepdims=True)))[:, 0]


def kmeans_pp(X: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """k-means++ seeding: ``k`` initial centres, shape (k, D), chosen among the rows of ``X``."""
    N = X.shape[0]
    centres = np.empty((k, X.shape[1]))
    centres[0] = X[rng.integers(N)]
    d2 = ((X - centres[0]) ** 2).sum(axis=1)
    for i in range(1, k):
        total = d2.sum()
        idx = rng.integers(N) if total <= 0 else rng.choice(N, p=d2 / total)
        centres[i] = X[idx]
        d2 = np.minimum(d2, ((X - centres[i]) ** 2).sum(axis=1))
    return centres


def kmeans(X: np.ndarray, k: int, rng: np.random.Generator, n_iter: int = 20) -> np.ndarray:
    """Lloyd iterations from a k-means++ seed; returns the label of every row, shape (N,)."""
    centres = kmeans_pp(X, k, rng)
    labels = np.zeros(X.shape[0], dtype=int)
    for _ in range(n_iter):
        d2 = ((X[:, None, :] - centres[None]) ** 2).sum(axis=2)
        new = d2.argmin(axis=1)
        if np.array_equal(new, labels) and _ > 0:
            break
        labels = new
        for j in range(k):
            members = X[labels == j]
            if len(members):
                centres[j] = members.mean(axis=0)
    return labels


class GaussianMixture:
    """A Gaussian mixture ``sum_k priors[k] N(x | means[k], covariances[k])``.

    Build it from parameters, or fit it with :meth:`fit` (EM).

    Attributes:
        priors: shape (K,), sum 1.
        means: shape (K, D).
        covariances: shape (K, D, D).
    """

    def __init__(
        self,
        priors: npt.ArrayLike | None = None,
        means: npt.ArrayLike | None = None,
        covariances: npt.ArrayLike | None = None,
    ) -> None:
        self.priors = np.empty(0)
        self.means = np.empty((0, 0))
        self.covariances = np.empty((0, 0, 0))
        self.n_iter_ = 0
        self.converged_ = False
        if priors is not None or means is not None or covariances is not None:
            if priors is None or means is None or covariances is None:
                raise InvalidInputError("GaussianMixture: give priors, means and covariances together")
            m = check_array(means, "means", (None, None))
            K, D = m.shape
            self.priors = check_array(priors, "priors", (K,))
            self.means = m
            self.covariances = check_array(covariances, "covariances", (K, D, D))

    @property
    def n_components(self) -> int:
        """Number of components K."""
        return int(self.priors.shape[0])

    @property
    def n_features(self) -> int:
        """Dimension D."""
        return int(self.means.shape[1])

    def n_parameters(self) -> int:
        """Free parameters: (K - 1) priors + K*D means + K*D(D+1)/2 covariances."""
        K, D = self.n_components, self.n_features
        return (K - 1) + K * D + K * D * (D + 1) // 2

    def fit(
        self,
        X: npt.ArrayLike,
        n_components: int,
        *,
        seed: int | None = 0,
        max_iter: int = 200,
        tol: float = 1e-6,
        reg_covar: float = 1e-6,
        rng: np.random.Generator | None = None,
    ) -> GaussianMixture:
        """Fit by EM from a k-means++/Lloyd initialisation.

        Args:
            X: samples, shape (N, D).
            n_components: K >= 1, at most N.
            seed: seeds ``np.random.default_rng`` unless ``rng`` is given.
            max_iter: EM iterations at most.
            tol: stop when the mean log-likelihood improves by less than this.
            reg_covar: added to the diagonal of every covariance, relative to the data variance.

        Returns:
            ``self``.
        """
        X = check_array(X, "X", (None, None))
        N, D = X.shape
        K = int(n_components)
        if K < 1 or K > N:
            raise InvalidInputError(f"n_components: expected 1..{N} (number of samples), got {K}")
        rng = rng if rng is not None else np.random.default_rng(seed)
        reg = reg_covar * max(float(X.var(axis=0).mean()), 1e-12)
        labels = kmeans(X, K, rng)
        resp = np.zeros((N, K))
        resp[np.arange(N), labels] = 1.0
        self._m_step(X, resp, reg)
        prev = -np.inf
        self.converged_ = False
        for it in range(1, max_iter + 1):
            L = np.log(np.maximum(self.priors, 1e-300))[None] + log_gaussian(X, self.means, self.covariances)
            lse = logsumexp_rows(L)
            ll = float(lse.mean())
            resp = np.exp(L - lse[:, None])
            self._m_step(X, resp, reg)
            self.n_iter_ = it
            if abs(ll - prev) < tol * max(1.0, abs(ll)):
                self.converged_ = True
                break
            prev = ll
        if not np.all(np.isfinite(self.covariances)):
            raise TrainingError("GaussianMixture.fit: EM diverged (non-finite covariance)")
        return self

    def _m_step(self, X: np.ndarray, resp: np.ndarray, reg: float) -> None:
        N, D = X.shape
        nk = resp.sum(axis=0) + 10 * np.finfo(float).eps  # (K,)
        means = (resp.T @ X) / nk[:, None]
        diff = X[:, None, :] - means[None]  # (N, K, D)
        cov = np.einsum("nk,nki,nkj->kij", resp, diff, diff) / nk[:, None, None]
        cov += reg * np.eye(D)[None]
        self.priors = nk / nk.sum()
        self.means = means
        self.covariances = 0.5 * (cov + np.transpose(cov, (0, 2, 1)))

    def _check_fitted(self) -> None:
        if self.n_components == 0:
            raise InvalidInputError("GaussianMixture: not fitted; call fit() or pass parameters")

    def log_prob_components(self, X: npt.ArrayLike) -> np.ndarray:
        """``log(priors[k]) + log N(x_n | k)``, shape (N, K)."""
        self._check_fitted()
        X = check_array(X, "X", (None, self.n_features))
        return np.log(np.maximum(self.priors, 1e-300))[None] + log_gaussian(X, self.means, self.covariances)

    def score_samples(self, X: npt.ArrayLike) -> np.ndarray:
        """Log density of each sample, shape (N,)."""
        return logsumexp_rows(self.log_prob_components(X))

    def log_likelihood(self, X: npt.ArrayLike) -> float:
        """Total log-likelihood of ``X`` (sum over samples)."""
        return float(self.score_samples(X).sum())

    def predict_proba(self, X: npt.ArrayLike) -> np.ndarray:
        """Responsibilities, shape (N, K), rows sum to 1."""
        L = self.log_prob_components(X)
        return np.exp(L - logsumexp_rows(L)[:, None])

    def predict(self, X: npt.ArrayLike) -> np.ndarray:
        """Most responsible component per sample, shape (N,)."""
        return self.log_prob_components(X).argmax(axis=1)

    def bic(self, X: npt.ArrayLike) -> float:
        """Bayesian information criterion ``-2 log L + p log N`` (lower is better)."""
        X = check_array(X, "X", (None, None))
        return -2.0 * self.log_likelihood(X) + self.n_parameters() * np.log(X.shape[0])

    def aic(self, X: npt.ArrayLike) -> float:
        """Akaike information criterion ``-2 log L + 2 p`` (lower is better)."""
        return -2.0 * self.log_likelihood(X) + 2.0 * self.n_parameters()

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Draw ``n`` samples, shape (n, D)."""
        self._check_fitted()
        comp = rng.choice(self.n_components, size=n, p=self.priors)
        chol = np.linalg.cholesky(self.covariances)
        z = rng.standard_normal((n, self.n_features))
        return self.means[comp] + np.einsum("nij,nj->ni", chol[comp], z)

    def save(self, path: str | Path) -> Path:
        """Write datasets ``priors``, ``means``, ``covariances`` to an HDF5 file."""
        from lfd.model_files import write_model_h5

        self._check_fitted()
        return write_model_h5(
            path, {"priors": self.priors, "means": self.means, "covariances": self.covariances},
            {"model": "lfd.gmm/1"},
        )

    @classmethod
    def load(cls, path: str | Path) -> GaussianMixture:
        """Read a file written by :meth:`save` (or any file with the same three datasets)."""
        from lfd.model_files import read_model_h5

        data, _ = read_model_h5(path, ("priors", "means", "covariances"))
        return cls(data["priors"], data["means"], data["covariances"])


@dataclass(frozen=True)
class SelectKResult:
    """Outcome of :func:`select_k`.

    Attributes:
        k: the chosen number of components.
        criterion: "bic" or "aic".
        scores: criterion value per K tried (lower is better).
        model: the mixture fitted with ``k`` components.
    """

    k: int
    criterion: str
    scores: dict[int, float]
    model: GaussianMixture


def select_k(
    X: npt.ArrayLike,
    k_range: Iterable[int],
    criterion: str = "bic",
    *,
    seed: int | None = 0,
    reg_covar: float = 1e-6,
    max_iter: int = 200,
) -> SelectKResult:
    """Fit one mixture per K in ``k_range`` and keep the one with the lowest BIC (or AIC)."""
    if criterion not in ("bic", "aic"):
        raise InvalidInputError(f"criterion: expected one of ['aic', 'bic'], got {criterion!r}")
    X = check_array(X, "X", (None, None))
    rng = np.random.default_rng(seed)
    scores: dict[int, float] = {}
    best: tuple[float, int, GaussianMixture] | None = None
    for k in k_range:
        k = int(k)
        if k < 1 or k > X.shape[0]:
            continue
        gmm = GaussianMixture().fit(X, k, rng=rng, reg_covar=reg_covar, max_iter=max_iter)
        s = gmm.bic(X) if criterion == "bic" else gmm.aic(X)
        scores[k] = float(s)
        if best is None or s < best[0]:
            best = (float(s), k, gmm)
    if best is None:
        raise InvalidInputError("k_range: no admissible number of components")
    return SelectKResult(k=best[1], criterion=criterion, scores=scores, model=best[2])


__all__ = ["GaussianMixture", "SelectKResult", "kmeans_pp", "log_gaussian", "logsumexp_rows", "select_k"]
