"""A learned diffeomorphism of a quadratic: a Lyapunov candidate whose level sets are warped ellipses.

    V(x) = phi(x)^T P phi(x),   phi(x) = x + r(x) - r(0),   r(x) = sum_j w_j exp(-|x - c_j|^2 / (2 s^2))

with ``x`` relative to the target, ``P`` positive definite, centres ``c_j`` on the demonstrations, width ``s``
and weights ``w_j`` (d,) fitted so the demonstrations decrease ``V``. Each bump's gradient is at most
``exp(-1/2) / s`` in norm, so ``r`` is Lipschitz with constant at most ``L = exp(-1/2) / s sum_j |w_j|``; the fit
keeps ``L < 1`` (weights scaled by ``beta / (beta + sum_j |u_j|)``, ``beta = L_max s exp(1/2)``). Properties
(proof sketch in the docs, checked on samples by the tests):

- ``phi`` is a diffeomorphism of R^d with ``phi(0) = 0``: ``|phi(x) - phi(y)| >= (1 - L) |x - y|`` (injective,
  proper) and its Jacobian ``I + J_r`` has smallest singular value ``>= 1 - L > 0``.
- ``V(x) >= lambda_min(P) (1 - L)^2 |x|^2``: positive definite and radially unbounded; ``V`` is smooth.
- The only critical point is the target: ``grad V = 2 (I + J_r)^T P phi(x)`` vanishes only where ``phi = 0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError

#: Largest Lipschitz constant of the warp's residual the fit allows (< 1 keeps ``phi`` a diffeomorphism).
DEFAULT_MAX_LIPSCHITZ = 0.9


@dataclass(frozen=True)
class WarpedQuadratic:
    """The function ``V`` of the module docstring (positions relative to the target).

    Attributes:
        P: shape (d, d), symmetric positive definite.
        centres: shape (J, d).
        weights: shape (J, d).
        width: ``s`` (> 0), same units as the positions.
    """

    P: np.ndarray
    centres: np.ndarray
    weights: np.ndarray
    width: float

    def __post_init__(self) -> None:
        d = self.P.shape[0]
        if self.P.shape != (d, d) or self.centres.ndim != 2 or self.centres.shape[1] != d or (
                self.weights.shape != self.centres.shape) or not self.width > 0:
            raise InvalidInputError(f"WarpedQuadratic: expected P (d, d), centres and weights (J, d), width > 0; got "
                                    f"{self.P.shape}, {self.centres.shape}, {self.weights.shape}, {self.width}")

    @property
    def dim(self) -> int:
        """The dimension d."""
        return int(self.P.shape[0])

    def lipschitz(self) -> float:
        """Upper bound ``exp(-1/2) / s sum_j |w_j|`` on the Lipschitz constant of ``r``."""
        return float(np.exp(-0.5) / self.width * np.linalg.norm(self.weights, axis=1).sum())

    def warp(self, X: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """``phi(x)`` (N, d) and its Jacobian (N, d, d) at positions ``X`` (N, d)."""
        X = np.asarray(X, dtype=float)
        D = X[:, None, :] - self.centres[None]  # (N, J, d)
        k = np.exp(-0.5 * (D * D).sum(axis=2) / self.width ** 2)  # (N, J)
        k0 = np.exp(-0.5 * (self.centres * self.centres).sum(axis=1) / self.width ** 2)  # (J,)
        phi = X + k @ self.weights - k0 @ self.weights
        J = np.eye(X.shape[1])[None] - np.einsum("ja,nj,njb->nab", self.weights, k, D) / self.width ** 2
        return phi, J

    def value_and_grad(self, X: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """``V(x)`` (N,) and ``grad V(x)`` (N, d) at positions ``X`` (N, d) relative to the target."""
        phi, J = self.warp(X)
        Pphi = phi @ self.P
        return np.einsum("ni,ni->n", phi, Pphi), 2.0 * np.einsum("nab,na->nb", J, Pphi)

    def min_eigs(self) -> tuple[float, float]:
        """Smallest eigenvalue of ``P`` (must be > 0) and ``1 - L`` (must be > 0): the structural part of the
        proof."""
        return float(np.linalg.eigvalsh(self.P).min()), 1.0 - self.lipschitz()

    def scaled(self, sx: float) -> WarpedQuadratic:
        """The same function of ``x sx`` (``V'(x) = V(x / sx)``): from normalised to data units."""
        return WarpedQuadratic(self.P / sx ** 2, self.centres * sx, self.weights * sx, self.width * sx)


def _unpack(theta: np.ndarray, d: int, centres: np.ndarray, width: float, beta: float) -> WarpedQuadratic:
    rows, cols = np.tril_indices(d)
    n = len(rows)
    L0 = np.zeros((d, d))
    L0[rows, cols] = theta[:n]
    L0[np.diag_indices(d)] = np.exp(L0[np.diag_indices(d)])
    U = theta[n:].reshape(len(centres), d)
    total = np.sqrt((U * U).sum(axis=1) + 1e-12).sum()
    return WarpedQuadratic(L0 @ L0.T, centres, U * (beta / (beta + total)), width)


def warp_objective(V: WarpedQuadratic, Xn: np.ndarray, Vn: np.ndarray, rate: float) -> float:
    """Squared velocity error the condition ``grad V . f <= -rate |x| |grad V|`` forces on the samples, relative
    to ``mean |xdot|^2`` (as :func:`lfd.learn.lyapunov_wsaqf.wsaqf_objective`)."""
    _, G = V.value_and_grad(Xn)
    q = np.maximum((G * G).sum(axis=1), 1e-300)
    r = np.maximum((G * Vn).sum(axis=1) + rate * np.linalg.norm(Xn, axis=1) * np.sqrt(q), 0.0)
    return float((r * r / q).mean() / max(float((Vn * Vn).sum(axis=1).mean()), 1e-300))


def _loss_grad(theta: np.ndarray, d: int, centres: np.ndarray, width: float, beta: float, X: np.ndarray,
               Vv: np.ndarray, rate: float, reg: float) -> tuple[float, np.ndarray]:
    """:func:`warp_objective` at ``_unpack(theta)`` plus ``reg |theta_warp|^2``, and its analytic gradient: each
    term changes by ``w_G . dG`` (as in :func:`lfd.learn.lyapunov_wsaqf._loss_grad`) with ``dG = 2 dJ^T P phi +
    2 J^T dP phi + 2 J^T P dphi``, ``dphi = sum_j dw_j (k_j - k_j(0))``, ``dJ = -sum_j dw_j (k_j D_j / s^2)^T``,
    then through the weights' scaling and ``P``'s Cholesky factor."""
    rows, cols = np.tril_indices(d)
    n = len(rows)
    W = _unpack(theta, d, centres, width, beta)
    N = len(X)
    v2 = max(float((Vv * Vv).sum(axis=1).mean()), 1e-300)
    D = X[:, None, :] - centres[None]
    k = np.exp(-0.5 * (D * D).sum(axis=2) / width ** 2)
    k0 = np.exp(-0.5 * (centres * centres).sum(axis=1) / width ** 2)
    phi = X + (k - k0) @ W.weights
    Jm = np.eye(d)[None] - np.einsum("ja,nj,njb->nab", W.weights, k, D) / width ** 2
    Pphi = phi @ W.P
    G = 2.0 * np.einsum("nab,na->nb", Jm, Pphi)
    q = np.maximum((G * G).sum(axis=1), 1e-300)
    xn = np.linalg.norm(X, axis=1)
    r = np.maximum((G * Vv).sum(axis=1) + rate * xn * np.sqrt(q), 0.0)
    rest = theta[n:]
    f = float((r * r / q).mean() / v2 + reg * float(rest @ rest))
    wG = (2.0 * r / q)[:, None] * (Vv + (rate * xn / np.sqrt(q))[:, None] * G) - (2.0 * r * r / (q * q))[:, None] * G
    wG /= N * v2
    JwG = np.einsum("nab,nb->na", Jm, wG)  # J w_G
    GP = 2.0 * JwG.T @ phi
    GP = 0.5 * (GP + GP.T)
    PJw = JwG @ W.P
    gW = 2.0 * (k - k0).T @ PJw - (2.0 / width ** 2) * np.einsum("na,nj,nj->ja", Pphi, k,
                                                                  np.einsum("njb,nb->nj", D, wG))
    U = rest.reshape(len(centres), d)
    norms = np.sqrt((U * U).sum(axis=1) + 1e-12)
    T = norms.sum()
    c = beta / (beta + T)
    gU = c * gW - (c / (beta + T)) * float((U * gW).sum()) * U / norms[:, None]
    L0 = np.zeros((d, d))
    L0[rows, cols] = theta[:n]
    L0[np.diag_indices(d)] = np.exp(L0[np.diag_indices(d)])
    g0 = (2.0 * GP @ L0)[rows, cols]
    g0[rows == cols] *= np.diag(L0)
    return f, np.concatenate([g0, gU.ravel() + 2.0 * reg * rest])


def fit_warp(
    Xn: np.ndarray,
    Vn: np.ndarray,
    *,
    rate: float = 0.0,
    P0: np.ndarray | None = None,
    n_centres: int = 12,
    width: float = 0.3,
    max_lipschitz: float = DEFAULT_MAX_LIPSCHITZ,
    subsample: int = 300,
    reg: float = 1e-3,
    max_iter: int = 200,
) -> WarpedQuadratic:
    """A warped quadratic minimising :func:`warp_objective` on the samples (normalised units, positions relative
    to the target) plus ``reg`` times the squared warp parameters, by L-BFGS-B from ``P = P0`` (or the identity)
    and no warp; ``n_centres`` centres evenly spaced over the samples, ``width`` the bumps' ``s``, and
    ``max_lipschitz`` (< 1) the bound on the warp's residual that keeps ``phi`` a diffeomorphism."""
    from scipy.optimize import minimize

    if not 0.0 < max_lipschitz < 1.0:
        raise InvalidInputError(f"max_lipschitz: expected in (0, 1), got {max_lipschitz}")
    if not width > 0:
        raise InvalidInputError(f"width: expected > 0, got {width}")
    Xn, Vn = np.asarray(Xn, dtype=float), np.asarray(Vn, dtype=float)
    d = Xn.shape[1]
    keep = (np.linalg.norm(Xn, axis=1) > 1e-3) & (np.linalg.norm(Vn, axis=1) > 1e-3)
    Xk, Vk = Xn[keep], Vn[keep]
    step = max(1, len(Xk) // int(subsample))
    Xs, Vs = Xk[::step], Vk[::step]
    centres = Xk[np.linspace(0, len(Xk) - 1, int(n_centres)).astype(int)]
    beta = max_lipschitz * width * np.exp(0.5)
    rows, cols = np.tril_indices(d)
    L0 = np.linalg.cholesky(P0 if P0 is not None else np.eye(d))
    t0 = L0[rows, cols].copy()
    t0[rows == cols] = np.log(np.diag(L0))

    def J(theta: np.ndarray) -> tuple[float, np.ndarray]:
        return _loss_grad(theta, d, centres, width, beta, Xs, Vs, rate, reg)

    th0 = np.concatenate([t0, np.zeros(len(centres) * d)])
    bounds = [(-4.0, 4.0) if r == c else (None, None) for r, c in zip(rows, cols, strict=True)]
    bounds += [(None, None)] * (len(centres) * d)
    res = minimize(J, th0, jac=True, method="L-BFGS-B", bounds=bounds, options={"maxiter": int(max_iter)})
    best = res.x if np.isfinite(res.fun) and res.fun <= J(th0)[0] else th0
    return _unpack(best, d, centres, width, beta)


__all__ = ["DEFAULT_MAX_LIPSCHITZ", "WarpedQuadratic", "fit_warp", "warp_objective"]
