"""SEDS: a stable dynamical system ``xdot = f(x)`` learned as a GMM over ``[x; xdot]`` (Khansari-Zadeh &
Billard 2011; Appendix A.3).

The target is the origin of ``x`` (positions relative to the target). The regression of the GMM is
``f(x) = sum_k h_k(x) A_k x`` with ``A_k = Sigma_k^{xdot x} (Sigma_k^x)^-1``; it is globally
asymptotically stable at the origin when ``A_k + A_k^T`` is negative definite for every ``k``.

Here the constraint is *hard*, held by construction: every component is parametrised as

    A_k = -(P_k P_k^T + eps I) + (C_k - C_k^T),   Sigma_k^x = L_k L_k^T,
    mu_k^xdot = A_k mu_k^x,   Sigma_k^{xdot x} = A_k Sigma_k^x,   Sigma_k^xdot = A_k Sigma_k^x A_k^T + Q_k Q_k^T,

(P, L, Q lower triangular with log-parametrised diagonals, C strictly lower), so ``A_k + A_k^T <= -2 eps I``
for any parameter vector: the optimiser (scipy L-BFGS-B with analytic gradients) never leaves the
stable set. ``eps`` is a margin relative to the data's own rate ``rms|xdot| / rms|x|`` so that far from
the data the field still contracts at a useful rate: ``|x(t)| <= |x(0)| exp(-eps t)``. A robot DS can
instead (or in addition) be given a minimum rate in physical units (``min_rate`` [1/s]): then the arrival
time from any start is bounded, ``t <= ln(|x(0)| / tol) / min_rate``, whatever the data look like.

Initialisation: EM over ``[x; xdot]`` gives the gating (priors, ``mu_x``, ``Sigma_x``); the A_k are the
least-squares fit of the whole mixture under that gating, projected onto the stable set. L-BFGS first
optimises only the A_k with the gating fixed (a convex problem for ``mse``), then everything.

Training works in normalised units (positions / rms|x|, velocities / rms|xdot|; isotropic, so the
constraint survives the scaling) and the model is stored in the data's own units.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError, TrainingError
from lfd.learn.dynamical_system import Rollout, cap_speed, cap_speed_one, euler_rollout, register_ds
from lfd.learn.gmm import GaussianMixture, select_k
from lfd.learn.gmr import GMR
from lfd.validation import check_array, check_positive

_LOG_2PI = float(np.log(2.0 * np.pi))
OBJECTIVES = ("mse", "likelihood")
INITS = ("ls", "em")
#: Default contraction margin of :func:`fit_seds` (relative to ``rms|xdot| / rms|x|``); the CLI uses it too.
DEFAULT_MARGIN = 0.05
SCHEMA = "lfd.seds/1"


# ----------------------------------------------------------------------------------------------------
# The dynamical system
# ----------------------------------------------------------------------------------------------------


@register_ds(SCHEMA)
class SEDSModel:
    """A SEDS dynamical system ``xdot = f(x)``, stored as a GMM over ``[x - attractor; xdot]``.

    Satisfies :class:`lfd.learn.dynamical_system.DynamicalSystem`.

    Args:
        priors: shape (K,).
        means: shape (K, 2d): ``[mu_x; mu_xdot]`` with ``mu_x`` relative to the attractor.
        covariances: shape (K, 2d, 2d).
        attractor: the target, shape (d,), in the frame and units of the data.
        metadata: training information (objective, K, seed, final_error, iterations, time_s, ...).
    """

    def __init__(
        self,
        priors: npt.ArrayLike,
        means: npt.ArrayLike,
        covariances: npt.ArrayLike,
        attractor: npt.ArrayLike | None = None,
        metadata: dict[str, Any] | None = None,
    ) -> None:
        mu = check_array(means, "means", (None, None))
        K, D = mu.shape
        if D % 2 or D == 0:
            raise InvalidInputError(f"means: expected shape (K, 2d), got {mu.shape}")
        d = D // 2
        self.priors = check_array(priors, "priors", (K,))
        self.means = mu
        self.covariances = check_array(covariances, "covariances", (K, D, D))
        self.attractor = np.zeros(d) if attractor is None else check_array(attractor, "attractor", (d,))
        self.metadata: dict[str, Any] = dict(metadata or {})
        self.d, self.n_components = d, K
        self._gmr = GMR(self.priors, self.means, self.covariances, list(range(d)), list(range(d, 2 * d)))
        vmax = self.metadata.get("max_speed")
        #: Speed cap [data units/s] (metadata ``max_speed``; None: the plain GMR field).
        self.max_speed = None if vmax is None else check_positive(float(vmax), "max_speed")

    def _field(self, Xrel: np.ndarray) -> np.ndarray:
        """Batch field on positions relative to the attractor (N, d) -> (N, d), speed-capped if set."""
        return cap_speed(self._gmr._mean(Xrel), self.max_speed)

    @property
    def A(self) -> np.ndarray:
        """Linear systems ``A_k = Sigma_k^{xdot x} (Sigma_k^x)^-1``, shape (K, d, d)."""
        return self._gmr.A

    def velocity(self, X: npt.ArrayLike) -> np.ndarray:
        """Velocities at positions ``X`` (data frame), shape (N, d) -> (N, d), in data units per second."""
        X = check_array(X, "X", (None, self.d))
        return self._field(X - self.attractor)

    def velocity_one(self, x: np.ndarray) -> np.ndarray:
        """Fast single query for control loops: ``x`` float64 of shape (d,), no validation."""
        return cap_speed_one(self._gmr.predict_one(x - self.attractor), self.max_speed)

    def check_stability(self, raise_on_fail: bool = True) -> float:
        """Largest eigenvalue of ``A_k + A_k^T`` over all k (negative means globally stable).

        Raises:
            TrainingError: if it is >= 0 (or not finite) and ``raise_on_fail``.
        """
        A = self.A
        sym = A + np.transpose(A, (0, 2, 1))
        max_eig = float(np.linalg.eigvalsh(sym).max())
        consistent = np.allclose(self._gmr.b, 0.0, atol=1e-6 * (1.0 + np.abs(self.means).max()))
        if raise_on_fail and (not np.isfinite(max_eig) or max_eig >= 0.0):
            raise TrainingError(f"SEDS stability check failed: max eigenvalue of A_k + A_k^T is {max_eig:.4g}")
        if raise_on_fail and not consistent:
            raise TrainingError("SEDS stability check failed: mu_xdot != A mu_x (field has no fixed point "
                                "at the attractor)")
        return max_eig

    def rollout(
        self,
        x0: npt.ArrayLike,
        dt: float = 0.01,
        max_steps: int = 20_000,
        tol: float = 1.0,
        keep_paths: bool = True,
    ) -> Rollout:
        """Forward-Euler simulation ``x <- x + dt f(x)`` from one or many starts.

        Args:
            x0: start(s) in the data frame, shape (d,) or (M, d).
            dt: time step in [s].
            max_steps: Euler steps at most.
            tol: a trajectory stops once within ``tol`` (data units) of the attractor.
            keep_paths: return the visited states (memory ~ steps * M * d floats).
        """
        return euler_rollout(self._field, self.attractor, x0, dt, max_steps, tol, keep_paths)

    def save(self, path: str | Path) -> Path:
        """Write the model (HDF5; layout in ``docs/reference/file-formats.md``). Refuses an unstable model."""
        from lfd.model_files import write_model_h5

        max_eig = self.check_stability()
        attrs: dict[str, Any] = {"model": SCHEMA, "attractor": self.attractor, "d": self.d,
                                 "K": self.n_components, "max_eig": max_eig}
        for key, value in self.metadata.items():
            if key not in attrs and isinstance(value, str | int | float | bool | np.ndarray):
                attrs[key] = value
        return write_model_h5(
            path, {"priors": self.priors, "means": self.means, "covariances": self.covariances}, attrs
        )

    @classmethod
    def load(cls, path: str | Path) -> SEDSModel:
        """Read a model written by :meth:`save` (or any file of the same layout) and check its stability.

        Raises:
            DataFileError: missing file or datasets, inconsistent shapes.
            TrainingError: the stored model violates the stability condition.
        """
        from lfd.errors import DataFileError
        from lfd.model_files import read_model_h5

        data, attrs = read_model_h5(path, ("priors", "means", "covariances"))
        D = data["means"].shape[-1] if data["means"].ndim == 2 else 0
        att = attrs.pop("attractor", np.zeros(max(D // 2, 1)))
        try:
            model = cls(data["priors"], data["means"], data["covariances"], np.atleast_1d(att), attrs)
        except InvalidInputError as exc:
            raise DataFileError(f"{path}: {exc}") from None
        model.check_stability()
        return model


# ----------------------------------------------------------------------------------------------------
# Training
# ----------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TrainResult:
    """One SEDS training run.

    Attributes:
        model: the trained, stability-checked :class:`SEDSModel` (data units).
        objective: "mse" or "likelihood".
        K: number of components.
        seed: seed of the initialisation.
        final_error: objective value at the end (normalised units): the "final error" of the practical.
        initial_error: objective value of the initialisation (see ``init`` of :func:`fit_seds`), after
            projection onto the stable set.
        rmse: training velocity RMSE (``docs/reference/protocol.md``) in data units per second.
        iterations: L-BFGS iterations (both stages).
        n_evals: objective/gradient evaluations.
        time_s: wall time of EM initialisation + optimisation in [s].
        max_eig: max eigenvalue of ``A_k + A_k^T`` over k (data units, < 0).
        message: optimiser status.
        contraction_rate: the guaranteed rate ``eps`` in [1/s] (data units): every ``A_k + A_k^T``
            has eigenvalues <= ``-2 contraction_rate``, so ``|x(t)| <= |x(0)| exp(-contraction_rate t)``.
    """

    model: SEDSModel
    objective: str
    K: int
    seed: int
    final_error: float
    initial_error: float
    rmse: float
    iterations: int
    n_evals: int
    time_s: float
    max_eig: float
    message: str = field(default="")
    contraction_rate: float = field(default=0.0)


def _tri_idx(d: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rows, cols = np.tril_indices(d)
    return rows, cols, rows == cols


class _Layout:
    """Packing of the SEDS parameters (normalised units) into one vector for L-BFGS."""

    def __init__(self, K: int, d: int, with_q: bool) -> None:
        self.K, self.d, self.with_q = K, d, with_q
        self.tr, self.tc, self.tdiag = _tri_idx(d)
        self.sr, self.sc = np.tril_indices(d, -1)
        nt, ns = len(self.tr), len(self.sr)
        sizes = [("w", 1), ("mu", d), ("L", nt), ("P", nt), ("C", ns)] + ([("Q", nt)] if with_q else [])
        self.slices: dict[str, slice] = {}
        start = 0
        for name, n in sizes:
            self.slices[name] = slice(start * K, (start + n) * K)
            start += n
        self.n_per = start
        self.size = start * K

    def get(self, theta: np.ndarray, name: str) -> np.ndarray:
        return theta[self.slices[name]].reshape(self.K, -1)

    def tri(self, t: np.ndarray) -> np.ndarray:
        """Lower-triangular (K, d, d) from (K, nt), exp on the diagonal."""
        L = np.zeros((self.K, self.d, self.d))
        vals = np.where(self.tdiag, np.exp(t), t)
        L[:, self.tr, self.tc] = vals
        return L

    def tri_grad(self, G_L: np.ndarray, L: np.ndarray) -> np.ndarray:
        """Gradient w.r.t. the (K, nt) parameters from dJ/dL (K, d, d)."""
        g = G_L[:, self.tr, self.tc]
        return np.where(self.tdiag, g * L[:, self.tr, self.tc], g)

    def bounds(self) -> list[tuple[float | None, float | None]]:
        b: list[tuple[float | None, float | None]] = [(None, None)] * self.size
        b[self.slices["w"]] = [(-30.0, 30.0)] * self.K
        for name in ("L", "P", "Q"):
            if name not in self.slices:
                continue
            idx = np.arange(self.slices[name].start, self.slices[name].stop).reshape(self.K, -1)
            for i in idx[:, self.tdiag].ravel():
                b[i] = (-12.0, 6.0)
        return b


def _unpack(lay: _Layout, theta: np.ndarray, eps: float) -> dict[str, np.ndarray]:
    K, d = lay.K, lay.d
    w = lay.get(theta, "w")[:, 0]
    w = w - w.max()
    pi = np.exp(w)
    pi /= pi.sum()
    L = lay.tri(lay.get(theta, "L"))
    P = lay.tri(lay.get(theta, "P"))
    C = np.zeros((K, d, d))
    C[:, lay.sr, lay.sc] = lay.get(theta, "C")
    A = -(P @ np.transpose(P, (0, 2, 1)) + eps * np.eye(d)) + (C - np.transpose(C, (0, 2, 1)))
    out = {"pi": pi, "mu": lay.get(theta, "mu"), "L": L, "P": P, "A": A}
    if lay.with_q:
        out["Q"] = lay.tri(lay.get(theta, "Q"))
    return out


def _objective(
    theta: np.ndarray, lay: _Layout, X: np.ndarray, Xd: np.ndarray, eps: float, objective: str
) -> tuple[float, np.ndarray]:
    """SEDS objective and its analytic gradient (normalised units).

    ``mse``: ``J = 1/(2N) sum_n |f(x_n) - xdot_n|^2``;
    ``likelihood``: ``J = -1/N sum_n log p(x_n, xdot_n)`` using
    ``p(x, xdot | k) = N(x | mu_k, Sigma_k^x) N(xdot | A_k x, Q_k Q_k^T)`` (the joint Gaussian factorised).
    """
    N, d = X.shape
    p = _unpack(lay, theta, eps)
    pi, mu, L, A = p["pi"], p["mu"], p["L"], p["A"]
    # Arrays are laid out (K, N, d) so that every contraction is a batched matmul.
    Linv = np.linalg.inv(L)  # (K, d, d)
    dx = X[None] - mu[:, None, :]  # (K, N, d)
    z = dx @ np.transpose(Linv, (0, 2, 1))
    logdet = 2.0 * np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)
    lg = (np.log(pi) - 0.5 * (d * _LOG_2PI + logdet))[:, None] - 0.5 * (z * z).sum(axis=2)  # (K, N)
    Y = X[None] @ np.transpose(A, (0, 2, 1))  # (K, N, d): A_k x_n
    g_Q = None
    if objective == "mse":
        h = np.exp(lg - lg.max(axis=0, keepdims=True))
        h /= h.sum(axis=0, keepdims=True)
        r = (h[:, :, None] * Y).sum(axis=0) - Xd  # (N, d)
        J = 0.5 * float((r * r).sum()) / N
        G_A = np.transpose(h[:, :, None] * (r / N)[None], (0, 2, 1)) @ X  # (K, d, d)
        g = (Y * r[None]).sum(axis=2) / N  # (K, N)
        q = h * (g - (h * g).sum(axis=0, keepdims=True))
    else:
        Qc = p["Q"]
        Qinv_c = np.linalg.inv(Qc)
        e = Xd[None] - Y  # (K, N, d)
        u = e @ np.transpose(Qinv_c, (0, 2, 1))
        logdet_q = 2.0 * np.log(np.diagonal(Qc, axis1=1, axis2=2)).sum(axis=1)
        lg = lg - 0.5 * (d * _LOG_2PI + logdet_q)[:, None] - 0.5 * (u * u).sum(axis=2)
        m = lg.max(axis=0, keepdims=True)
        ex = np.exp(lg - m)
        s = ex.sum(axis=0, keepdims=True)
        J = -float((m[0] + np.log(s[0])).mean())
        q = -(ex / s) / N
        Qinv = np.transpose(Qinv_c, (0, 2, 1)) @ Qinv_c
        qe = q[:, :, None] * e
        G_A = Qinv @ (np.transpose(qe, (0, 2, 1)) @ X)  # Qinv_k sum_n q_nk e_nk x_n^T
        Eq = np.transpose(qe, (0, 2, 1)) @ e
        qk = q.sum(axis=1)
        G_QQ = 0.5 * (Qinv @ Eq @ Qinv) - 0.5 * qk[:, None, None] * Qinv
        g_Q = lay.tri_grad(2.0 * G_QQ @ Qc, Qc)
    # Gradients through h / the x-marginal (shared by both objectives); q = dJ/dl, shape (K, N).
    qk = q.sum(axis=1)
    g_w = qk - pi * qk.sum()
    Sinv = np.transpose(Linv, (0, 2, 1)) @ Linv
    qdx = q[:, :, None] * dx
    g_mu = np.einsum("kij,kj->ki", Sinv, qdx.sum(axis=1))
    Dq = np.transpose(qdx, (0, 2, 1)) @ dx
    G_S = 0.5 * (Sinv @ Dq @ Sinv) - 0.5 * qk[:, None, None] * Sinv
    g_L = lay.tri_grad(2.0 * G_S @ L, L)
    P = p["P"]
    g_P = lay.tri_grad(-(G_A + np.transpose(G_A, (0, 2, 1))) @ P, P)
    G_C = G_A - np.transpose(G_A, (0, 2, 1))
    g_C = G_C[:, lay.sr, lay.sc]
    grad = np.empty(lay.size)
    grad[lay.slices["w"]] = g_w.ravel()
    grad[lay.slices["mu"]] = g_mu.ravel()
    grad[lay.slices["L"]] = g_L.ravel()
    grad[lay.slices["P"]] = g_P.ravel()
    grad[lay.slices["C"]] = g_C.ravel()
    if g_Q is not None:
        grad[lay.slices["Q"]] = g_Q.ravel()
    return J, grad


def _chol_params(S: np.ndarray, lay: _Layout, floor: float) -> np.ndarray:
    """(K, nt) log-diagonal Cholesky parameters of PD-projected symmetric matrices S (K, d, d)."""
    S = 0.5 * (S + np.transpose(S, (0, 2, 1)))
    lam, V = np.linalg.eigh(S)
    lam = np.maximum(lam, floor)
    S = (V * lam[:, None, :]) @ np.transpose(V, (0, 2, 1))
    L = np.linalg.cholesky(S)
    t = L[:, lay.tr, lay.tc]
    return np.where(lay.tdiag, np.log(np.maximum(t, 1e-300)), t)


def _init_theta(gmm: GaussianMixture, lay: _Layout, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """Parameters from an EM fit over normalised ``[x; xdot]``: A_k of EM projected onto the stable set.

    Returns:
        theta, and the (K, d, d) covariance Q used for ``Sigma^xdot`` when Q is not optimised.
    """
    d = lay.d
    mu = gmm.means[:, :d]
    S = gmm.covariances[:, :d, :d]
    S_vx = gmm.covariances[:, d:, :d]
    S_vv = gmm.covariances[:, d:, d:]
    A_em = S_vx @ np.linalg.inv(S)
    sym = 0.5 * (A_em + np.transpose(A_em, (0, 2, 1)))
    anti = 0.5 * (A_em - np.transpose(A_em, (0, 2, 1)))
    theta = np.zeros(lay.size)
    theta[lay.slices["w"]] = np.log(np.maximum(gmm.priors, 1e-12))
    theta[lay.slices["mu"]] = mu.ravel()
    theta[lay.slices["L"]] = _chol_params(S, lay, 1e-6).ravel()
    theta[lay.slices["P"]] = _chol_params(-sym - eps * np.eye(d), lay, 0.05).ravel()
    theta[lay.slices["C"]] = anti[:, lay.sr, lay.sc].ravel()
    Q = S_vv - S_vx @ np.linalg.inv(S) @ np.transpose(S_vx, (0, 2, 1))
    qp = _chol_params(Q, lay, 1e-4)
    if lay.with_q:
        theta[lay.slices["Q"]] = qp.ravel()
    Qm = lay.tri(qp)
    return theta, Qm @ np.transpose(Qm, (0, 2, 1))


def _gating(theta: np.ndarray, lay: _Layout, X: np.ndarray, eps: float) -> np.ndarray:
    """Responsibilities ``h_k(x_n)`` of the x-marginal encoded in ``theta``, shape (K, N)."""
    p = _unpack(lay, theta, eps)
    Linv = np.linalg.inv(p["L"])
    z = (X[None] - p["mu"][:, None, :]) @ np.transpose(Linv, (0, 2, 1))
    logdet = np.log(np.diagonal(p["L"], axis1=1, axis2=2)).sum(axis=1)
    lg = (np.log(p["pi"]) - logdet)[:, None] - 0.5 * (z * z).sum(axis=2)
    h = np.exp(lg - lg.max(axis=0, keepdims=True))
    return h / h.sum(axis=0, keepdims=True)


def _ls_dynamics(
    theta: np.ndarray, lay: _Layout, X: np.ndarray, Xd: np.ndarray, eps: float, floor: float = 1e-3
) -> tuple[np.ndarray, np.ndarray]:
    """Replace the A_k in ``theta`` by the least-squares fit of the whole mixture, projected onto the
    stable set.

    With the gating ``h_k(x)`` of the EM x-marginal held fixed, ``f(x) = sum_k h_k(x) A_k x`` is linear in
    the A_k, so the mse-optimal A_k (without the constraint) solve one linear least-squares problem over
    the features ``h_k(x_n) x_n``. EM's own ``Sigma^{xdot x} (Sigma^x)^-1`` instead fits each component to
    its own responsibility-weighted data, and projecting it onto the stable set ignores how the components
    blend, which left the optimiser in poor local optima. Projection: the symmetric part's eigenvalues
    are clipped to ``<= -(eps + floor)`` (nearest stable matrix in the Frobenius norm, up to ``floor``),
    the antisymmetric part is kept.

    Returns:
        theta with P and C replaced, and the per-component residuals (K, N, d) ``xdot_n - A_k x_n``.
    """
    K, d = lay.K, lay.d
    N = len(X)
    h = _gating(theta, lay, X, eps)
    Phi = (h.T[:, :, None] * X[:, None, :]).reshape(N, K * d)
    G = Phi.T @ Phi
    G[np.diag_indices_from(G)] += 1e-8 * np.trace(G) / (K * d) + 1e-12
    W = np.linalg.solve(G, Phi.T @ Xd)  # xdot ~ Phi W, A_k^T = W[k d:(k+1) d]
    A = np.transpose(W.reshape(K, d, d), (0, 2, 1))
    sym = 0.5 * (A + np.transpose(A, (0, 2, 1)))
    anti = 0.5 * (A - np.transpose(A, (0, 2, 1)))
    out = theta.copy()
    out[lay.slices["P"]] = _chol_params(-sym - eps * np.eye(d), lay, floor).ravel()
    out[lay.slices["C"]] = anti[:, lay.sr, lay.sc].ravel()
    A_st = _unpack(lay, out, eps)["A"]
    return out, Xd[None] - X[None] @ np.transpose(A_st, (0, 2, 1))


def _scales(X: np.ndarray, Xd: np.ndarray) -> tuple[float, float]:
    sx = float(np.sqrt((X * X).sum(axis=1).mean()))
    sv = float(np.sqrt((Xd * Xd).sum(axis=1).mean()))
    if sx <= 0 or sv <= 0:
        raise TrainingError("SEDS: positions or velocities are all zero")
    return sx, sv


def _check_data(X: npt.ArrayLike, Xd: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    X = check_array(X, "X", (None, None))
    Xd = check_array(Xd, "Xd", X.shape)
    if X.shape[0] < 2 * X.shape[1] + 2:
        raise TrainingError(f"SEDS: too few samples ({X.shape[0]}) for d = {X.shape[1]}")
    return X, Xd


def choose_k(
    X: npt.ArrayLike,
    Xd: npt.ArrayLike,
    k_max: int = 15,
    criterion: str = "bic",
    seed: int = 0,
    subsample: int = 20,
) -> int:
    """Number of components by GMM-BIC (or AIC) over normalised ``[x; xdot]``, K in 1..k_max.

    Consecutive samples of a trajectory are strongly correlated, so the criterion is computed on every
    ``subsample``-th sample (an effective sample count); on all samples BIC keeps adding components.
    """
    X, Xd = _check_data(X, Xd)
    sx, sv = _scales(X, Xd)
    Z = np.hstack([X / sx, Xd / sv])[:: max(int(subsample), 1)]
    return select_k(Z, range(1, min(int(k_max), len(Z) // 4) + 1), criterion, seed=seed, reg_covar=1e-4).k


def fit_seds(
    X: npt.ArrayLike,
    Xd: npt.ArrayLike,
    K: int,
    *,
    objective: str = "mse",
    max_iter: int = 300,
    seed: int = 0,
    margin: float = DEFAULT_MARGIN,
    attractor: npt.ArrayLike | None = None,
    tol: float = 1e-9,
    init: str = "ls",
    gating_iter: int | None = None,
    min_rate: float | None = None,
    speed_factor: float | None = None,
) -> TrainResult:
    """Train SEDS on positions relative to the target and their velocities.

    Args:
        X: positions relative to the target (target at the origin), shape (N, d), data units.
        Xd: velocities, shape (N, d), data units per second.
        K: number of Gaussian components.
        objective: "mse" (velocity error) or "likelihood" (negative log-likelihood of ``[x; xdot]``).
        max_iter: L-BFGS iterations at most.
        seed: seeds the EM initialisation.
        margin: contraction margin ``eps`` relative to ``rms|xdot| / rms|x|``: every ``A_k + A_k^T``
            has eigenvalues <= ``-2 eps``, so ``|x(t)| <= |x(0)| exp(-eps t)``. The default 0.05 makes the
            slowest possible time constant 20 ``rms|x| / rms|xdot|``; with 0.01 components fitted to the
            demonstrations' resting starts (velocity ~ 0) contract so slowly that rollouts entering their
            region did not arrive within 20,000 steps of 0.01 s (a LASA Saeghe fit, seed 1).
        attractor: target in the data frame, shape (d,) (stored in the model; default origin).
        tol: relative tolerance on the objective (L-BFGS ``ftol``).
        init: "ls" (default): EM over ``[x; xdot]`` gives priors, ``mu_x`` and ``Sigma_x``; the A_k are the
            least-squares fit of the whole mixture under that gating, projected onto the stable set.
            "em": EM's ``Sigma^{xdot x} (Sigma^x)^-1`` projected onto the stable set (the original's).
        gating_iter: of the ``max_iter`` iterations, at most this many are spent first with the gating
            (priors, ``mu_x``, ``Sigma_x``) held at its initial value, where the mse objective is a convex
            problem in the A_k (quadratic objective, convex constraint set); the rest optimise all
            parameters. Default ``max_iter // 3``; 0 optimises everything from the start.
        min_rate: minimum contraction rate in [1/s] (physical, independent of the data's scale): the
            margin becomes ``max(margin, min_rate * rms|x| / rms|xdot|)``, so every ``A_k + A_k^T`` has
            eigenvalues <= ``-2 min_rate`` and a rollout from ``x0`` is within ``tol`` of the target after
            at most ``ln(|x0| / tol) / min_rate`` seconds (e.g. 0.5 /s: 11 s from 25 cm to 1 mm). The
            relative margin alone can be tiny: demonstrations that start (or end) at rest give components
            whose data velocity is ~0, which are then held only at ``margin`` times the data's rate (a
            Katana pick model with margin 0.03: 0.024 /s, 22-55 s to arrive from starts beside the demos).
            None (default): ``margin`` alone. It costs accuracy where the demonstrations move slower
            than ``min_rate |x|`` (e.g. their resting starts).
        speed_factor: cap the field's speed at this multiple of the fastest training speed:
            ``f(x) = g(x) min(1, max_speed / |g(x)|)`` (model metadata ``max_speed`` [units/s]). A positive
            scalar factor keeps every Lyapunov decrease, so stability holds; the exponential rate bound
            then holds only where ``|g(x)| <= max_speed``. None (default): no cap.

    Returns:
        a :class:`TrainResult` whose model has passed :meth:`SEDSModel.check_stability`.
    """
    from scipy.optimize import minimize

    if objective not in OBJECTIVES:
        raise InvalidInputError(f"objective: expected one of {list(OBJECTIVES)}, got {objective!r}")
    if init not in INITS:
        raise InvalidInputError(f"init: expected one of {list(INITS)}, got {init!r}")
    X, Xd = _check_data(X, Xd)
    N, d = X.shape
    K = int(K)
    if K < 1 or K > N // 2:
        raise InvalidInputError(f"K: expected 1..{N // 2}, got {K}")
    eps = check_positive(margin, "margin")
    t0 = time.perf_counter()
    sx, sv = _scales(X, Xd)
    if min_rate is not None:
        eps = max(eps, check_positive(min_rate, "min_rate") * sx / sv)
    Xn, Xdn = X / sx, Xd / sv
    gmm = GaussianMixture().fit(np.hstack([Xn, Xdn]), K, seed=seed, reg_covar=1e-4)
    lay = _Layout(K, d, with_q=objective == "likelihood")
    theta0, Q_fixed = _init_theta(gmm, lay, eps)
    if init == "ls":
        theta0, resid = _ls_dynamics(theta0, lay, Xn, Xdn, eps)
        # Q_k: responsibility-weighted covariance of the residuals of the new A_k (EM responsibilities).
        R = gmm.predict_proba(np.hstack([Xn, Xdn])).T  # (K, N)
        Qe = np.einsum("kn,kni,knj->kij", R, resid, resid) / (R.sum(axis=1)[:, None, None] + 1e-12)
        qp = _chol_params(Qe + 1e-4 * np.eye(d), lay, 1e-4)
        if lay.with_q:
            theta0[lay.slices["Q"]] = qp.ravel()
        Qm = lay.tri(qp)
        Q_fixed = Qm @ np.transpose(Qm, (0, 2, 1))
    J0, _ = _objective(theta0, lay, Xn, Xdn, eps, objective)
    max_iter = int(max_iter)
    n_fixed = max_iter // 3 if gating_iter is None else min(max(int(gating_iter), 0), max_iter)
    bounds = lay.bounds()
    opts = {"ftol": tol, "gtol": 1e-7, "maxcor": 20}
    theta, J, nit, nfev, message = theta0, float(J0), 0, 0, "initialisation kept"
    stages = []
    if n_fixed > 0:
        fixed = list(bounds)
        for name in ("w", "mu", "L"):
            for i in range(lay.slices[name].start, lay.slices[name].stop):
                fixed[i] = (float(theta0[i]), float(theta0[i]))
        stages.append((fixed, n_fixed))
    if max_iter - n_fixed > 0:
        stages.append((bounds, max_iter - n_fixed))
    for stage_bounds, n in stages:
        res = minimize(_objective, theta, args=(lay, Xn, Xdn, eps, objective), jac=True, method="L-BFGS-B",
                       bounds=stage_bounds, options={"maxiter": n, **opts})
        nit, nfev = nit + int(res.nit), nfev + int(res.nfev)
        if np.isfinite(res.fun) and res.fun <= J:
            theta, J, message = res.x, float(res.fun), str(res.message)
    p = _unpack(lay, theta, eps)
    A, L = p["A"], p["L"]
    S = L @ np.transpose(L, (0, 2, 1))
    Q = p["Q"] @ np.transpose(p["Q"], (0, 2, 1)) if lay.with_q else Q_fixed
    # Back to data units: [x; xdot] = diag(sx I, sv I) [x'; xdot'].
    A_phys = (sv / sx) * A
    S_x = sx * sx * S
    mu_x = sx * p["mu"]
    means = np.concatenate([mu_x, np.einsum("kij,kj->ki", A_phys, mu_x)], axis=1)
    cov = np.zeros((K, 2 * d, 2 * d))
    cov[:, :d, :d] = S_x
    cov[:, d:, :d] = A_phys @ S_x
    cov[:, :d, d:] = np.transpose(cov[:, d:, :d], (0, 2, 1))
    cov[:, d:, d:] = A_phys @ S_x @ np.transpose(A_phys, (0, 2, 1)) + sv * sv * Q
    cov = 0.5 * (cov + np.transpose(cov, (0, 2, 1)))
    elapsed = time.perf_counter() - t0
    att = np.zeros(d) if attractor is None else check_array(attractor, "attractor", (d,))
    meta = {"objective": objective, "seed": int(seed), "final_error": J, "iterations": nit,
            "time_s": elapsed, "margin": eps, "scale_x": sx, "scale_v": sv, "init": init,
            "gating_iter": n_fixed, "contraction_rate": eps * sv / sx}
    if min_rate is not None:
        meta["min_rate"] = float(min_rate)
    if speed_factor is not None:  # the cap scales f(x) by a positive factor: stability is untouched
        factor = check_positive(speed_factor, "speed_factor")
        meta["speed_factor"] = factor
        meta["max_speed"] = factor * float(np.linalg.norm(Xd, axis=1).max())
    model = SEDSModel(p["pi"], means, cov, att, meta)
    max_eig = model.check_stability()
    v = model.velocity(X + att)
    rmse = float(np.sqrt(((v - Xd) ** 2).mean(axis=1)).mean())
    model.metadata["rmse_train"] = rmse
    return TrainResult(model=model, objective=objective, K=K, seed=int(seed), final_error=J,
                       initial_error=float(J0), rmse=rmse, iterations=nit, n_evals=nfev,
                       time_s=elapsed, max_eig=max_eig, message=message, contraction_rate=eps * sv / sx)


def fit_seds_trials(
    X: npt.ArrayLike,
    Xd: npt.ArrayLike,
    K: int,
    trials: int = 1,
    *,
    seed: int = 0,
    callback: Callable[[int, TrainResult], None] | None = None,
    **kwargs: Any,
) -> tuple[TrainResult, list[TrainResult]]:
    """Repeat :func:`fit_seds` from ``trials`` random initialisations (seeds ``seed, seed+1, ...``).

    Returns:
        the run with the lowest final error, and all runs in order.
    """
    if int(trials) < 1:
        raise InvalidInputError(f"trials: expected >= 1, got {trials}")
    runs: list[TrainResult] = []
    for i in range(int(trials)):
        r = fit_seds(X, Xd, K, seed=seed + i, **kwargs)
        runs.append(r)
        if callback is not None:
            callback(i, r)
    best = min(runs, key=lambda r: r.final_error)
    return best, runs


__all__ = [
    "DEFAULT_MARGIN",
    "OBJECTIVES",
    "Rollout",
    "SEDSModel",
    "TrainResult",
    "choose_k",
    "fit_seds",
    "fit_seds_trials",
]
