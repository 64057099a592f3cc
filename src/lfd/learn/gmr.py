"""Gaussian mixture regression (Appendix A.2): condition a GMM on any subset of its dimensions.

``E[y | x] = sum_k h_k(x) (mu_y^k + Sigma_yx^k (Sigma_x^k)^-1 (x - mu_x^k))`` with responsibilities
``h_k(x) ∝ pi_k N(x | mu_x^k, Sigma_x^k)`` computed by log-sum-exp. Everything that does not depend on
the query is precomputed at construction, so one query costs a handful of small numpy calls.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError
from lfd.learn.gmm import GaussianMixture
from lfd.validation import check_array

_LOG_2PI = float(np.log(2.0 * np.pi))
_CHUNK = 16384  # rows per block in batch prediction (keeps the (N, K) temporaries in cache)


class GMR:
    """Regression ``x -> y`` from a Gaussian mixture over ``[x; y]`` (any split of the dimensions).

    Args:
        priors: shape (K,).
        means: shape (K, D).
        covariances: shape (K, D, D).
        in_dims: indices of the input dimensions (n of them).
        out_dims: indices of the output dimensions (m of them); default: all the others.
    """

    def __init__(
        self,
        priors: npt.ArrayLike,
        means: npt.ArrayLike,
        covariances: npt.ArrayLike,
        in_dims: Sequence[int],
        out_dims: Sequence[int] | None = None,
    ) -> None:
        mu = check_array(means, "means", (None, None))
        K, D = mu.shape
        pi = check_array(priors, "priors", (K,))
        cov = check_array(covariances, "covariances", (K, D, D))
        i_idx = np.asarray(in_dims, dtype=int)
        o_idx = np.setdiff1d(np.arange(D), i_idx) if out_dims is None else np.asarray(out_dims, dtype=int)
        if i_idx.size == 0 or o_idx.size == 0 or np.any(i_idx < 0) or np.any(i_idx >= D) \
                or np.any(o_idx < 0) or np.any(o_idx >= D) or np.intersect1d(i_idx, o_idx).size:
            raise InvalidInputError(f"in_dims/out_dims: expected disjoint non-empty subsets of 0..{D - 1}, "
                                    f"got {i_idx.tolist()} / {o_idx.tolist()}")
        n, m = i_idx.size, o_idx.size
        self.n_in, self.n_out, self.n_components = n, m, K
        self.in_dims, self.out_dims = i_idx, o_idx
        mu_i, mu_o = mu[:, i_idx], mu[:, o_idx]
        s_ii = cov[:, i_idx][:, :, i_idx]
        s_oi = cov[:, o_idx][:, :, i_idx]
        s_oo = cov[:, o_idx][:, :, o_idx]
        try:
            chol = np.linalg.cholesky(s_ii)
        except np.linalg.LinAlgError:
            raise InvalidInputError("covariances: input block is not positive definite") from None
        chol_inv = np.linalg.solve(chol, np.broadcast_to(np.eye(n), chol.shape))  # (K, n, n)
        s_ii_inv = np.transpose(chol_inv, (0, 2, 1)) @ chol_inv
        A = s_oi @ s_ii_inv  # (K, m, n) regression matrices
        b = mu_o - np.einsum("kij,kj->ki", A, mu_i)  # (K, m)
        log_det = 2.0 * np.log(np.diagonal(chol, axis1=1, axis2=2)).sum(axis=1)
        with np.errstate(divide="ignore"):
            self._log_c = np.log(pi) - 0.5 * (n * _LOG_2PI + log_det)  # (K,)
        self.A, self.b = A, b
        self.cond_cov = s_oo - A @ np.transpose(s_oi, (0, 2, 1))  # (K, m, m)
        # Stacked affine maps, one matmul per query:  rows [0, K n): whitened input; rows [K n, K(n+m)): A x + b.
        W = np.concatenate([chol_inv.reshape(K * n, n), A.reshape(K * m, n)], axis=0)
        c = np.concatenate([-np.einsum("kij,kj->ki", chol_inv, mu_i).ravel(), b.ravel()])
        self._W, self._WT, self._c = W, np.ascontiguousarray(W.T), c
        self._kn = K * n
        # Batch path: log pi_k N(x|k) = F(x) @ G + g0 with quadratic features F of the centred input,
        # which replaces K whitening products per query by one (N, n(n+1)/2 + n) @ (., K) product.
        self._x0 = mu_i.mean(axis=0)
        P = s_ii_inv
        d_mu = mu_i - self._x0
        iu, ju = np.triu_indices(n)
        quad = P[:, iu, ju] * np.where(iu == ju, 1.0, 2.0)  # (K, n(n+1)/2)
        lin = -2.0 * np.einsum("kij,kj->ki", P, d_mu)
        const = np.einsum("ki,kij,kj->k", d_mu, P, d_mu)
        self._iu, self._ju = iu, ju
        self._G = -0.5 * np.concatenate([quad, lin], axis=1).T.copy()  # (n(n+1)/2 + n, K)
        self._g0 = self._log_c - 0.5 * const
        self._A_cols = [np.ascontiguousarray(A[:, :, i]) for i in range(n)]  # each (K, m)

    @classmethod
    def from_gmm(cls, gmm: GaussianMixture, in_dims: Sequence[int], out_dims: Sequence[int] | None = None) -> GMR:
        """Build from a fitted :class:`~lfd.learn.gmm.GaussianMixture`."""
        return cls(gmm.priors, gmm.means, gmm.covariances, in_dims, out_dims)

    def responsibilities(self, X: npt.ArrayLike) -> np.ndarray:
        """``h_k(x)`` for a batch, shape (N, K)."""
        X = check_array(X, "X", (None, self.n_in))
        return self._resp(X - self._x0)

    def _resp(self, Xc: np.ndarray) -> np.ndarray:
        """Responsibilities for centred inputs ``Xc`` (N, n), by log-sum-exp, in place."""
        N, n = Xc.shape
        F = np.empty((N, self._G.shape[0]))
        nq = len(self._iu)
        for j, (a, b) in enumerate(zip(self._iu, self._ju, strict=True)):
            np.multiply(Xc[:, a], Xc[:, b], out=F[:, j])
        F[:, nq:] = Xc
        L = F @ self._G
        L += self._g0
        L -= L.max(axis=1, keepdims=True)
        np.exp(L, out=L)
        L /= L.sum(axis=1, keepdims=True)
        return L

    def predict(self, X: npt.ArrayLike, return_cov: bool = False) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """Conditional mean for a batch of queries.

        Args:
            X: inputs, shape (N, n).
            return_cov: also return the conditional covariance of the mixture, shape (N, m, m)
                (law of total covariance; its diagonal's square root is the 1-sigma band).

        Returns:
            mean, shape (N, m); and the covariance if requested.
        """
        X = check_array(X, "X", (None, self.n_in))
        if not return_cov:
            if len(X) <= _CHUNK:
                return self._mean(X)
            return np.concatenate([self._mean(X[i : i + _CHUNK]) for i in range(0, len(X), _CHUNK)])
        H = self._resp(X - self._x0)
        mean = self._mean(X, H)
        Yk = np.einsum("kij,nj->nki", self.A, X) + self.b[None]
        dev = Yk - mean[:, None, :]
        cov = np.einsum("nk,kij->nij", H, self.cond_cov) + np.einsum("nk,nki,nkj->nij", H, dev, dev)
        return mean, cov

    def _mean(self, X: np.ndarray, H: np.ndarray | None = None) -> np.ndarray:
        if H is None:
            H = self._resp(X - self._x0)
        mean = H @ self.b
        for i, A_i in enumerate(self._A_cols):
            mean += X[:, i : i + 1] * (H @ A_i)
        return mean

    def predict_one(self, x: np.ndarray) -> np.ndarray:
        """Fast path for one query (control loops): ``x`` a float64 array of shape (n,), no validation.

        Returns:
            the conditional mean, shape (m,).
        """
        y = self._W @ x
        y += self._c
        z = y[: self._kn].reshape(self.n_components, self.n_in)
        L = self._log_c - 0.5 * (z * z).sum(axis=1)
        h = np.exp(L - L.max())
        return (h @ y[self._kn:].reshape(self.n_components, self.n_out)) / h.sum()


def gmr_predict(
    gmm: GaussianMixture, X: npt.ArrayLike, in_dims: Sequence[int], out_dims: Sequence[int] | None = None
) -> np.ndarray:
    """One-shot conditional mean ``E[y | x]`` for a batch ``X`` of shape (N, n); returns (N, m)."""
    out = GMR.from_gmm(gmm, in_dims, out_dims).predict(X)
    assert isinstance(out, np.ndarray)
    return out


__all__ = ["GMR", "gmr_predict"]
