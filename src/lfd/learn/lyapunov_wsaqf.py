"""Weighted sum of asymmetric quadratic functions (WSAQF, after Khansari-Zadeh & Billard 2014): a Lyapunov
candidate that can follow motions a single quadratic cannot (loops, strokes that first move away from the
target).

    V(x) = x^T P_0 x + sum_l b_l(x) s_l(x)^2,   s_l(x) = x^T P_l (x - mu_l),   b_l = 1 if s_l >= 0 else 0

with ``x`` relative to the target, ``P_0`` positive definite, ``P_l`` positive semi-definite and centres
``mu_l``. Properties (proof sketch in the docs, checked on samples by the tests):

- ``V(0) = 0`` and ``V(x) >= x^T P_0 x > 0`` for ``x != 0``: positive definite and radially unbounded.
- ``V`` is continuously differentiable: ``b_l s_l^2`` has gradient ``2 b_l s_l grad s_l``, continuous where
  ``s_l`` changes sign because the factor ``s_l`` vanishes there; ``grad s_l = P_l (2 x - mu_l)``.
- The only critical point is the target: ``x . grad V = 2 x^T P_0 x + sum_l 2 b_l s_l (x^T P_l x + s_l) > 0``
  for ``x != 0`` (every term of the sum is >= 0 where ``b_l = 1``). So a field with ``grad V . f < 0`` away from
  the target has no other equilibrium or limit set.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError


@dataclass(frozen=True)
class WSAQF:
    """The function ``V`` of the module docstring (positions relative to the target).

    Attributes:
        P0: shape (d, d), symmetric positive definite.
        P: shape (L, d, d), symmetric positive semi-definite.
        mu: shape (L, d).
    """

    P0: np.ndarray
    P: np.ndarray
    mu: np.ndarray

    def __post_init__(self) -> None:
        d = self.P0.shape[0]
        if self.P0.shape != (d, d) or self.P.ndim != 3 or self.P.shape[1:] != (d, d) or self.mu.shape != (
                len(self.P), d):
            raise InvalidInputError(f"WSAQF: expected P0 (d, d), P (L, d, d), mu (L, d); got {self.P0.shape}, "
                                    f"{self.P.shape}, {self.mu.shape}")

    @property
    def dim(self) -> int:
        """The dimension d."""
        return int(self.P0.shape[0])

    def value_and_grad(self, X: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """``V(x)`` (N,) and ``grad V(x)`` (N, d) at positions ``X`` (N, d) relative to the target."""
        X = np.asarray(X, dtype=float)
        PX = np.einsum("lij,nj->nli", self.P, X)  # P_l x, (N, L, d)
        Pmu = np.einsum("lij,lj->li", self.P, self.mu)  # P_l mu_l, (L, d)
        s = np.einsum("nli,ni->nl", PX, X) - X @ Pmu.T  # (N, L)
        sp = np.maximum(s, 0.0)
        V = np.einsum("ni,ij,nj->n", X, self.P0, X) + (sp * sp).sum(axis=1)
        G = 2.0 * X @ self.P0 + 2.0 * np.einsum("nl,nli->ni", sp, 2.0 * PX - Pmu[None])
        return V, G

    def min_eigs(self) -> tuple[float, float]:
        """Smallest eigenvalue of ``P_0`` (must be > 0) and of the ``P_l`` (must be >= 0; 0.0 when L = 0): the
        structural part of the positivity proof."""
        e0 = float(np.linalg.eigvalsh(self.P0).min())
        el = float(np.linalg.eigvalsh(self.P).min()) if len(self.P) else 0.0
        return e0, el


def condition_floor(max_condition: float | None, d: int) -> float:
    """The ``eps`` of ``P_0 = M + eps tr(M) / d I`` (``M`` positive definite) that bounds the condition number of
    ``P_0`` by ``max_condition``: ``lambda_min >= eps tr M / d`` and ``lambda_max <= (1 + eps / d) tr M``, so
    ``cond P_0 <= 1 + d / eps``; ``eps = d / (max_condition - 1)`` (0 for None: no bound)."""
    if max_condition is None:
        return 0.0
    if not max_condition > 1.0:
        raise InvalidInputError(f"max_condition: expected > 1 (or None), got {max_condition}")
    return d / (float(max_condition) - 1.0)


def _unpack(theta: np.ndarray, d: int, L: int, eps: float = 0.0) -> WSAQF:
    rows, cols = np.tril_indices(d)
    n = len(rows)
    L0 = np.zeros((d, d))
    L0[rows, cols] = theta[:n]
    L0[np.diag_indices(d)] = np.exp(L0[np.diag_indices(d)])
    P0 = L0 @ L0.T
    P0 = P0 + (eps * np.trace(P0) / d) * np.eye(d)
    rest = theta[n:].reshape(L, n + d)
    Ll = np.zeros((L, d, d))
    Ll[:, rows, cols] = rest[:, :n]
    return WSAQF(P0, Ll @ np.transpose(Ll, (0, 2, 1)), rest[:, n:].copy())


def wsaqf_objective(V: WSAQF, Xn: np.ndarray, Vn: np.ndarray, rate: float) -> float:
    """Squared velocity error the condition ``grad V . f <= -rate |x| |grad V|`` forces on the samples (the
    distance from each ``xdot_n`` to that half-space), relative to ``mean |xdot|^2``, as
    :func:`lfd.learn.lpvds.p_objective`."""
    _, G = V.value_and_grad(Xn)
    r = np.maximum((G * Vn).sum(axis=1) + rate * np.linalg.norm(Xn, axis=1) * np.linalg.norm(G, axis=1), 0.0)
    return float((r * r / np.maximum((G * G).sum(axis=1), 1e-300)).mean() / max(float((Vn * Vn).sum(axis=1).mean()),
                                                                               1e-300))


def _loss_grad(theta: np.ndarray, d: int, L: int, X: np.ndarray, Vv: np.ndarray, rate: float,
               reg: float, eps: float = 0.0) -> tuple[float, np.ndarray]:
    """:func:`wsaqf_objective` at ``_unpack(theta)`` plus ``reg |theta_asym|^2``, and its analytic gradient.

    With ``r = max(0, G.v + rate |x| |G|)``, ``q = |G|^2`` each term ``r^2 / q`` changes by ``w_G . dG``
    (``w_G = 2 r (v + rate |x| G / |G|) / q - 2 r^2 G / q^2``); ``dV``, ``dG`` are linear in ``dP_0``, ``dP_l``,
    ``dmu_l`` (``ds_l = x^T dP_l (x - mu_l) - x^T P_l dmu_l``), then through ``P_0 = M + eps tr(M) / d I`` and the
    Cholesky factors."""
    W = _unpack(theta, d, L, eps)
    N = len(X)
    v2 = max(float((Vv * Vv).sum(axis=1).mean()), 1e-300)
    PX = np.einsum("lij,nj->nli", W.P, X)
    Pmu = np.einsum("lij,lj->li", W.P, W.mu)
    s = np.einsum("nli,ni->nl", PX, X) - X @ Pmu.T
    sp = np.maximum(s, 0.0)
    Q = 2.0 * PX - Pmu[None]  # grad s_l, (N, L, d)
    G = 2.0 * X @ W.P0 + 2.0 * np.einsum("nl,nli->ni", sp, Q)
    q = np.maximum((G * G).sum(axis=1), 1e-300)
    xn = np.linalg.norm(X, axis=1)
    r = np.maximum((G * Vv).sum(axis=1) + rate * xn * np.sqrt(q), 0.0)
    rest = theta[d * (d + 1) // 2:]
    f = float((r * r / q).mean() / v2 + reg * float(rest @ rest))
    scale = 1.0 / (N * v2)
    wV = np.zeros(N)  # V itself does not enter the condition, only grad V
    wG = (2.0 * r / q)[:, None] * (Vv + (rate * xn / np.sqrt(q))[:, None] * G) - (2.0 * r * r / (q * q))[:, None] * G
    wG *= scale
    GP0 = (wV[:, None] * X).T @ X + 2.0 * wG.T @ X
    GP0 = 0.5 * (GP0 + GP0.T)
    GP0 = GP0 + (eps / d) * np.trace(GP0) * np.eye(d)  # d tr(M) = tr(dM)
    c = 2.0 * sp * wV[:, None] + 2.0 * (s > 0) * np.einsum("ni,nli->nl", wG, Q)  # (N, L)
    Xm = X[:, None, :] - W.mu[None]  # x - mu_l, (N, L, d)
    GP = np.einsum("nl,ni,nlj->lij", c, X, Xm) + np.einsum("nl,ni,nlj->lij", 2.0 * sp, wG, X[:, None, :] + Xm)
    GP = 0.5 * (GP + np.transpose(GP, (0, 2, 1)))
    Gmu = -np.einsum("lij,lj->li", W.P, np.einsum("nl,ni->li", c, X) + np.einsum("nl,ni->li", 2.0 * sp, wG))
    rows, cols = np.tril_indices(d)
    diag = rows == cols
    n = len(rows)
    L0 = np.zeros((d, d))
    L0[rows, cols] = theta[:n]
    L0[np.diag_indices(d)] = np.exp(L0[np.diag_indices(d)])
    g0 = (2.0 * GP0 @ L0)[rows, cols]
    g0[diag] *= np.diag(L0)  # through exp of the log diagonal
    Ll = theta[n:].reshape(L, n + d)[:, :n]
    Lm = np.zeros((L, d, d))
    Lm[:, rows, cols] = Ll
    gl = (2.0 * GP @ Lm)[:, rows, cols]
    g = np.concatenate([g0, np.concatenate([gl, Gmu], axis=1).ravel()]) if L else g0
    g[n:] += 2.0 * reg * rest
    return f, g


def fit_wsaqf(
    Xn: np.ndarray,
    Vn: np.ndarray,
    *,
    n_asym: int = 3,
    rate: float = 0.0,
    P0: np.ndarray | None = None,
    n_starts: int = 3,
    subsample: int = 300,
    reg: float = 1e-3,
    seed: int = 0,
    max_iter: int = 150,
    fit_p0: bool = True,
    p0_range: float | None = None,
    max_condition: float | None = None,
) -> WSAQF:
    """A WSAQF with ``n_asym`` asymmetric terms minimising :func:`wsaqf_objective` on the samples (normalised
    units, positions relative to the target) plus ``reg`` times the squared parameters, by L-BFGS-B (analytic
    gradient, :func:`_loss_grad`) from ``n_starts`` seeded starts (``P_0`` from ``P0`` or the identity, centres
    on training samples, ``P_l = 0.25 I``) on at most ``subsample`` evenly spaced samples; the best is kept.

    ``fit_p0``: optimise ``P_0`` too (default; log diagonal of its factor in [-4, 4], or with ``p0_range`` every
    entry of the factor (log diagonal, off-diagonal) within ``p0_range`` of the start's); False: ``P_0`` stays at
    ``P0``. The condition is ``grad V . f <= -rate |x| |grad V|`` (the speed down V's gradient at least ``rate
    |x|``), which does not depend on V's scale: with ``-rate V`` instead, a ``P_0`` shrunk towards singular made
    ``V`` so small along a stroke that the decay it guaranteed left rollouts crawling there.

    ``max_condition``: bound on the condition number of ``P_0`` (None: none), by the parametrisation ``P_0 = M +
    eps tr(M) / d I`` of :func:`condition_floor`, ``M = L_0 L_0^T`` the optimised factor. Without it ``P_0`` can
    become nearly singular: ``x^T P_0 x`` then has a valley along its weak axis narrower than a rollout step,
    inside which only the decrease across the valley is enforced (:mod:`lfd.learn.clfds`)."""
    from scipy.optimize import minimize

    Xn, Vn = np.asarray(Xn, dtype=float), np.asarray(Vn, dtype=float)
    N, d = Xn.shape
    L = int(n_asym)
    if L < 0:
        raise InvalidInputError(f"n_asym: expected >= 0, got {n_asym}")
    keep = (np.linalg.norm(Xn, axis=1) > 1e-3) & (np.linalg.norm(Vn, axis=1) > 1e-3)
    Xk, Vk = Xn[keep], Vn[keep]
    step = max(1, len(Xk) // int(subsample))
    Xs, Vs = Xk[::step], Vk[::step]
    rows, cols = np.tril_indices(d)
    eps = condition_floor(max_condition, d)
    M0 = np.asarray(P0, dtype=float) if P0 is not None else np.eye(d)
    shift = eps * np.trace(M0) / (d * (1.0 + eps))  # M0 - shift I + eps tr(M0 - shift I) / d I = M0
    if np.linalg.eigvalsh(M0).min() > 2.0 * shift:
        M0 = M0 - shift * np.eye(d)
    L0 = np.linalg.cholesky(M0)
    t0 = L0[rows, cols].copy()
    t0[rows == cols] = np.log(np.diag(L0))
    rng = np.random.default_rng(seed)

    def J(theta: np.ndarray) -> tuple[float, np.ndarray]:
        return _loss_grad(theta, d, L, Xs, Vs, rate, reg, eps)

    if fit_p0 and p0_range is not None:  # every entry of P_0's factor within p0_range of the start's
        bounds: list[tuple[float | None, float | None]] = [(float(t) - p0_range, float(t) + p0_range) for t in t0]
    elif fit_p0:
        bounds = [(-4.0, 4.0) if r == c else (None, None) for r, c in zip(rows, cols, strict=True)]
    else:  # P_0 held at its start (equal bounds)
        bounds = [(float(t), float(t)) for t in t0]
    bounds += [(None, None)] * (L * (len(rows) + d))
    best, best_J = None, np.inf
    for _ in range(max(1, int(n_starts))):
        parts = [t0]
        for _l in range(L):
            lt = np.where(rows == cols, 0.5, 0.0)
            parts.append(np.concatenate([lt, Xs[rng.integers(len(Xs))]]))
        th = np.concatenate(parts)
        res = minimize(J, th, jac=True, method="L-BFGS-B", bounds=bounds, options={"maxiter": int(max_iter)})
        if np.isfinite(res.fun) and res.fun < best_J:
            best, best_J = res.x, float(res.fun)
    assert best is not None
    return _unpack(best, d, L, eps)


__all__ = ["WSAQF", "condition_floor", "fit_wsaqf", "wsaqf_objective"]
