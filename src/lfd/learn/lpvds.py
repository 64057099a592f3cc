"""LPV-DS: a stable dynamical system ``xdot = sum_k h_k(x) A_k (x - x*)`` with a learned quadratic
Lyapunov function ``V(x) = (x - x*)^T P (x - x*)`` (after Figueroa & Billard, CoRL 2018, "P-QLF").

Three steps, each a small problem of its own:

1. **Gating** ``h_k(x) = pi_k N(x | mu_k, Sigma_k) / sum_j pi_j N(x | mu_j, Sigma_j)``: a GMM on positions.
   ``gating="pc"`` (default, "physically consistent"): EM with K by BIC over positions *and* the
   demonstrations' heading ``w xdot / |xdot|``, then the position marginal. Points close in space but moving
   in different directions fall into different components, so the components lie along the
   trajectories instead of being placed by density alone. ``gating="em"``: EM + BIC on positions only.
   Every K is fitted from several k-means++ initialisations and the most likely fit enters the BIC comparison.
2. **P** (symmetric positive definite, ``det P = 1``): the metric in which the demonstrations move towards
   the target. Any admissible field has ``x^T P f(x) < 0``, so at a sample ``(x_n, xdot_n)`` it errs by at
   least the distance from ``xdot_n`` to that half-space (moved in by the contraction rate ``c``); P minimises
   the mean of these squared forced errors (:func:`p_objective`) plus a small ``|log eig P|^2`` regulariser
   (multi-start L-BFGS over the Cholesky factor).
3. **A_k** given the gating and P: with ``y = P^(1/2) x`` (so ``V = |y|^2``), ``A'_k = P^(1/2) A_k P^(-1/2)``
   and ``A_k^T P + P A_k = P^(1/2) (A'_k + A'_k^T) P^(1/2)``. The condition is held by constraining

       c I <= -(A'_k + A'_k^T) / 2 <= m I,     |skew(A'_k)|_2 <= s,

   i.e. ``A_k = P^-1 (S_k - M_k)`` with ``M_k = P^(1/2) M'_k P^(1/2)``, ``c P <= M_k <= m P``, ``S_k`` skew. The
   velocity least-squares problem over the A'_k is convex (quadratic objective, convex set whose Euclidean
   projection is an eigenvalue clip of the symmetric part and a norm clip of the skew part), solved by
   accelerated projected gradient (FISTA) to its global optimum. The fit also sees virtual samples in a
   thin tube around the demonstrations whose velocity points back to them (``tube``), so that the field
   beside the data follows the demonstrations instead of extrapolating one component.
4. **Rollout refinement** (``refine``, one round by default): the field is rolled out for a short time from
   displaced training samples, every visited state gets the velocity of the demonstration sample it has
   progressed to plus a pull back onto it (:func:`rollout_corrections`), and step 3 is solved again on the
   samples plus these corrections. Trajectory error comes from where the field's *own* rollouts go (corner
   cutting, starts outside the demonstrations), which the velocity error at the demonstrated states does not
   see; the refit stays the same convex problem over the same set, so the guarantees below are unchanged.

Guarantees of every fitted model (checked by :meth:`LPVDSModel.check_stability`):

- ``dV/dt = sum_k h_k 2 x^T P A_k x <= -2 c V``, so ``|x(t)|_P <= |x(0)|_P exp(-c t)``: a contraction rate
  ``c`` [1/s] (``margin`` relative to the data's rate ``rms|xdot| / rms|x|``, or ``min_rate`` in 1/s).
- Stiffness: ``|A'_k|_2 <= m + s``, so ``|xdot| <= sqrt(cond P) (m + s) |x - x*|`` everywhere (``max_rate``,
  relative to the data's rate): no component can be far stiffer than the data, which is what let SEDS fields
  blow up away from the demonstrations.
- Speed: the field may be capped at ``max_speed`` (``speed_factor`` times the fastest demonstrated speed):
  ``f(x) = g(x) min(1, max_speed / |g(x)|)``. A positive scalar factor keeps ``dV/dt < 0`` and the
  equilibrium; the rate ``c`` then holds wherever the cap is inactive, and where it is active the state
  still moves at ``max_speed`` with ``dV/dt < 0``.

Training works in normalised units (positions / rms|x|, velocities / rms|xdot|; isotropic, so P and the
constraints survive the scaling) and the model is stored in the data's units.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError, TrainingError
from lfd.learn.dynamical_system import Rollout, cap_speed, cap_speed_one, euler_rollout, register_ds
from lfd.learn.gmm import GaussianMixture
from lfd.learn.gmr import GMR
from lfd.validation import check_array, check_positive

SCHEMA = "lfd.lpvds/1"
GATINGS = ("pc", "em", "damm")
#: Default contraction margin (relative to ``rms|xdot| / rms|x|``), as SEDS's.
DEFAULT_MARGIN = 0.05
#: Default stiffness bound ``m = s`` (relative to ``rms|xdot| / rms|x|``).
DEFAULT_MAX_RATE = 10.0
#: Default speed cap: this multiple of the fastest demonstrated speed.
DEFAULT_SPEED_FACTOR = 1.5
#: Default weight of the heading in the ``pc`` gating features (positions normalised to rms 1).
DEFAULT_DIRECTION_WEIGHT = 0.5
#: Default subsampling of the gating EM and its BIC (every n-th sample).
DEFAULT_BIC_SUBSAMPLE = 10
#: Default width of the tube of virtual samples around the demonstrations (relative to rms|x|).
DEFAULT_TUBE = 0.05
#: Default EM initialisations per K of the gating (the most likely is kept).
DEFAULT_GATING_INITS = 3
#: Default relative EM tolerance of the gating (mean log-likelihood gain).
DEFAULT_GATING_TOL = 1e-4
#: Default rounds of the rollout refinement of the A_k (:func:`rollout_corrections`; 0: none).
DEFAULT_REFINE = 1
#: Default total weight of the rollout corrections, relative to the (tube-augmented) samples' weight.
DEFAULT_REFINE_WEIGHT = 0.25
#: Default displacement of the refinement rollouts' starts (relative to rms|x|).
DEFAULT_REFINE_WIDTH = 0.15
#: Default duration of the refinement rollouts (in units of rms|x| / rms|xdot|).
DEFAULT_REFINE_HORIZON = 0.5


# ----------------------------------------------------------------------------------------------------
# The dynamical system
# ----------------------------------------------------------------------------------------------------


def _sqrtm_spd(P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``P^(1/2)`` and ``P^(-1/2)`` of a symmetric positive definite matrix."""
    lam, V = np.linalg.eigh(0.5 * (P + P.T))
    if lam.min() <= 0:
        raise TrainingError(f"LPV-DS: P is not positive definite (eigenvalues {lam})")
    return (V * np.sqrt(lam)) @ V.T, (V / np.sqrt(lam)) @ V.T


def linear_field_gmr(priors: np.ndarray, mu: np.ndarray, covariances: np.ndarray, A: np.ndarray) -> GMR:
    """The GMR whose conditional mean is the LPV field ``sum_k h_k(x) A_k x`` (``h_k`` the gating posteriors).

    It is the GMR of a joint Gaussian per component with ``mu_xdot = A_k mu_k`` and ``Sigma_xdot,x = A_k Sigma_k``
    (the ``xdot`` block ``A_k Sigma_k A_k^T + I``; it does not enter the mean). Shapes: priors (K,), mu (K, d),
    covariances (K, d, d), A (K, d, d); positions relative to the attractor.
    """
    K, d = mu.shape
    AS = A @ covariances
    joint_mu = np.concatenate([mu, np.einsum("kij,kj->ki", A, mu)], axis=1)
    joint_cov = np.zeros((K, 2 * d, 2 * d))
    joint_cov[:, :d, :d] = covariances
    joint_cov[:, d:, :d] = AS
    joint_cov[:, :d, d:] = np.transpose(AS, (0, 2, 1))
    joint_cov[:, d:, d:] = AS @ np.transpose(A, (0, 2, 1)) + np.eye(d)
    return GMR(priors, joint_mu, joint_cov, list(range(d)), list(range(d, 2 * d)))


@register_ds(SCHEMA)
class LPVDSModel:
    """An LPV-DS ``xdot = c(x) sum_k h_k(x) A_k (x - attractor)`` with Lyapunov function
    ``(x - attractor)^T P (x - attractor)``; ``c(x) = min(1, max_speed / |sum_k ...|)`` (1 without a cap).

    Satisfies :class:`lfd.learn.dynamical_system.DynamicalSystem`.

    Args:
        priors: shape (K,).
        means: position means relative to the attractor, shape (K, d), data units.
        covariances: position covariances, shape (K, d, d).
        A: linear systems, shape (K, d, d), 1/s.
        P: Lyapunov matrix, shape (d, d), symmetric positive definite.
        attractor: the target, shape (d,), data frame.
        max_speed: speed cap in data units per second (None: no cap).
        metadata: training information.
    """

    def __init__(
        self,
        priors: npt.ArrayLike,
        means: npt.ArrayLike,
        covariances: npt.ArrayLike,
        A: npt.ArrayLike,
        P: npt.ArrayLike,
        attractor: npt.ArrayLike | None = None,
        max_speed: float | None = None,
        metadata: dict[str, Any] | None = None,
    ) -> None:
        mu = check_array(means, "means", (None, None))
        K, d = mu.shape
        if K == 0 or d == 0:
            raise InvalidInputError(f"means: expected shape (K, d) with K, d >= 1, got {mu.shape}")
        self.priors = check_array(priors, "priors", (K,))
        self.means = mu
        self.covariances = check_array(covariances, "covariances", (K, d, d))
        self.A = check_array(A, "A", (K, d, d))
        self.P = check_array(P, "P", (d, d))
        self.attractor = np.zeros(d) if attractor is None else check_array(attractor, "attractor", (d,))
        self.max_speed = None if max_speed is None else check_positive(max_speed, "max_speed")
        self.metadata: dict[str, Any] = dict(metadata or {})
        self.d, self.n_components = d, K
        self._gmr = linear_field_gmr(self.priors, mu, self.covariances, self.A)

    def _field(self, Xrel: np.ndarray) -> np.ndarray:
        """Batch field on positions relative to the attractor (N, d) -> (N, d)."""
        return cap_speed(self._gmr._mean(Xrel), self.max_speed)

    def velocity(self, X: npt.ArrayLike) -> np.ndarray:
        """Velocities at positions ``X`` (data frame), shape (N, d) -> (N, d), data units per second."""
        X = check_array(X, "X", (None, self.d))
        return self._field(X - self.attractor)

    def velocity_one(self, x: np.ndarray) -> np.ndarray:
        """Fast single query for control loops: ``x`` float64 of shape (d,), no validation."""
        return cap_speed_one(self._gmr.predict_one(x - self.attractor), self.max_speed)

    def lyapunov_eigs(self) -> np.ndarray:
        """Eigenvalues of ``P^(-1/2) (A_k^T P + P A_k) P^(-1/2)``, shape (K, d) (all < 0: stable)."""
        _, Ri = _sqrtm_spd(self.P)
        Q = np.transpose(self.A, (0, 2, 1)) @ self.P + self.P @ self.A
        return np.linalg.eigvalsh(Ri @ Q @ Ri)

    def check_stability(self, raise_on_fail: bool = True) -> float:
        """Largest eigenvalue of ``P^(-1/2) (A_k^T P + P A_k) P^(-1/2)`` over all k [1/s]; negative means
        ``V`` decreases everywhere (globally asymptotically stable), at rate at least ``-value`` (``dV/dt <=
        value * V`` where the speed cap is inactive). With ``P = I`` this is SEDS's ``max eig(A_k + A_k^T)``.

        Raises:
            TrainingError: ``P`` not symmetric positive definite, or the value >= 0 (or not finite), when
                ``raise_on_fail``.
        """
        sym_ok = np.allclose(self.P, self.P.T, atol=1e-10 * (1.0 + np.abs(self.P).max()))
        try:
            max_eig = float(self.lyapunov_eigs().max()) if sym_ok else float("nan")
        except TrainingError:
            max_eig = float("nan")
        if raise_on_fail and (not np.isfinite(max_eig) or max_eig >= 0.0):
            raise TrainingError("LPV-DS stability check failed: P must be symmetric positive definite and "
                                f"every A_k^T P + P A_k negative definite (max eigenvalue {max_eig:.4g})")
        return max_eig

    @property
    def contraction_rate(self) -> float:
        """Guaranteed decay rate of ``|x - x*|_P`` in [1/s] (where the speed cap is inactive)."""
        return -0.5 * self.check_stability(False)

    def rollout(
        self,
        x0: npt.ArrayLike,
        dt: float = 0.01,
        max_steps: int = 20_000,
        tol: float = 1.0,
        keep_paths: bool = True,
    ) -> Rollout:
        """Forward-Euler simulation ``x <- x + dt f(x)`` from one (d,) or many (M, d) starts (data frame);
        ``dt`` in [s], stop within ``tol`` (data units) of the attractor."""
        return euler_rollout(self._field, self.attractor, x0, dt, max_steps, tol, keep_paths)

    def save(self, path: str | Path) -> Path:
        """Write the model (HDF5, ``model = "lfd.lpvds/1"``; layout in
        ``docs/reference/file-formats.md``). Refuses an unstable model."""
        from lfd.model_files import write_model_h5

        max_eig = self.check_stability()
        attrs: dict[str, Any] = {"model": SCHEMA, "attractor": self.attractor, "d": self.d,
                                 "K": self.n_components, "max_eig": max_eig, "max_speed": self.max_speed}
        for key, value in self.metadata.items():
            if key not in attrs and isinstance(value, str | int | float | bool | np.ndarray):
                attrs[key] = value
        return write_model_h5(path, {"priors": self.priors, "means": self.means, "covariances": self.covariances,
                                     "A": self.A, "P": self.P}, attrs)

    @classmethod
    def load(cls, path: str | Path) -> LPVDSModel:
        """Read a model written by :meth:`save` and check its stability.

        Raises:
            DataFileError: missing file or datasets, wrong tag, inconsistent shapes.
            TrainingError: the stored model violates the Lyapunov condition.
        """
        from lfd.errors import DataFileError
        from lfd.model_files import read_model_h5

        data, attrs = read_model_h5(path, ("priors", "means", "covariances", "A", "P"))
        tag = attrs.get("model", "")
        if tag != SCHEMA:
            raise DataFileError(f"{path}: model tag {tag!r}, expected {SCHEMA!r}")
        d = data["means"].shape[-1] if data["means"].ndim == 2 else 1
        att = np.atleast_1d(attrs.pop("attractor", np.zeros(d)))
        vmax = attrs.pop("max_speed", None)
        try:
            model = cls(data["priors"], data["means"], data["covariances"], data["A"], data["P"], att,
                        None if vmax is None else float(vmax), attrs)
        except InvalidInputError as exc:
            raise DataFileError(f"{path}: {exc}") from None
        model.check_stability()
        return model


# ----------------------------------------------------------------------------------------------------
# Training
# ----------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LPVDSResult:
    """One LPV-DS fit.

    Attributes:
        model: the fitted, stability-checked :class:`LPVDSModel` (data units).
        K: number of components.
        seed: seed of the gating EM.
        gating: "pc" or "em".
        rmse: training velocity RMSE (``docs/reference/protocol.md``), data units per second.
        time_s: wall time of the whole fit (K selection included) in [s].
        max_eig: :meth:`LPVDSModel.check_stability` value (< 0).
        contraction_rate: guaranteed rate ``c`` of ``|x|_P`` [1/s].
        stiffness_bound: ``sqrt(cond P) (m + s)`` [1/s]: ``|f(x)| <= stiffness_bound |x - x*|`` everywhere.
        p_violation: fraction of training samples moving away from the target in P's metric
            (``x^T P xdot > 0``): where no field with this V can follow the demonstrations.
        iterations: FISTA iterations of the A_k solve.
    """

    model: LPVDSModel
    K: int
    seed: int
    gating: str
    rmse: float
    time_s: float
    max_eig: float
    contraction_rate: float
    stiffness_bound: float
    p_violation: float
    iterations: int


def _scales(X: np.ndarray, Xd: np.ndarray) -> tuple[float, float]:
    sx = float(np.sqrt((X * X).sum(axis=1).mean()))
    sv = float(np.sqrt((Xd * Xd).sum(axis=1).mean()))
    if sx <= 0 or sv <= 0:
        raise TrainingError("LPV-DS: positions or velocities are all zero")
    return sx, sv


def gating_features(Xn: np.ndarray, Vn: np.ndarray, gating: str, direction_weight: float) -> np.ndarray:
    """Features the gating EM clusters: positions, plus (``pc``) the scaled heading ``w xdot / |xdot|``
    (zero where the sample is at rest, below 1e-3 of the rms speed)."""
    if gating == "em":
        return Xn
    s = np.linalg.norm(Vn, axis=1, keepdims=True)
    heading = np.where(s > 1e-3, Vn / np.maximum(s, 1e-300), 0.0)
    return np.hstack([Xn, direction_weight * heading])


def fit_gating(
    Xn: np.ndarray,
    Vn: np.ndarray,
    K: int | None,
    *,
    gating: str = "pc",
    k_max: int = 15,
    seed: int = 0,
    direction_weight: float = DEFAULT_DIRECTION_WEIGHT,
    bic_subsample: int = DEFAULT_BIC_SUBSAMPLE,
    n_init: int = DEFAULT_GATING_INITS,
    em_tol: float = DEFAULT_GATING_TOL,
    damm_options: dict[str, Any] | None = None,
) -> GaussianMixture:
    """The position GMM of the gating (normalised units), then its position marginal.

    ``gating="damm"``: the Dirichlet-process mixture over positions and heading of :mod:`lfd.learn.damm`
    instead (K inferred, ``K`` must be None; ``damm_options``: keyword arguments of
    :func:`lfd.learn.damm.fit_damm_gating`; ``bic_subsample`` is its subsampling).

    EM on :func:`gating_features` of every n-th sample, ``n = min(bic_subsample, max(1, N // 200))``
    (consecutive samples of a trajectory are nearly identical: the subsample keeps the shape and makes BIC
    count roughly independent samples); K by BIC over 1..``k_max`` unless given, the mixture of the chosen K
    is the gating. Every K is fitted from ``n_init`` k-means++ initialisations (one seeded stream) and the
    most likely fit is kept: EM stops in local optima, and BIC compares the K fairly only when each K's
    likelihood is near its best. ``em_tol``: EM stops when the mean log-likelihood gains less than this
    (relative).
    """
    if gating not in GATINGS:
        raise InvalidInputError(f"gating: expected one of {list(GATINGS)}, got {gating!r}")
    if gating == "damm":
        from lfd.learn.damm import fit_damm_gating

        if K is not None:
            raise InvalidInputError("K: the damm gating infers the number of components; give K=None")
        return fit_damm_gating(Xn, Vn, seed=seed, subsample=bic_subsample, **(damm_options or {}))
    if int(n_init) < 1:
        raise InvalidInputError(f"n_init: expected >= 1, got {n_init}")
    Z = gating_features(Xn, Vn, gating, direction_weight)
    d = Xn.shape[1]
    step = min(max(int(bic_subsample), 1), max(1, len(Xn) // 200))
    Zs = Z[::step]
    n_max = len(Zs) // 2
    if K is None:
        ks = range(1, max(1, min(int(k_max), len(Zs) // 4)) + 1)
    else:
        if not 1 <= int(K) <= n_max:
            raise InvalidInputError(f"K: expected 1..{n_max}, got {K}")
        ks = range(int(K), int(K) + 1)
    rng = np.random.default_rng(seed)
    best_bic, gmm = np.inf, None
    for k in ks:
        fits = [GaussianMixture().fit(Zs, k, rng=rng, reg_covar=1e-4, tol=em_tol) for _ in range(int(n_init))]
        g = max(fits, key=lambda f: f.log_likelihood(Zs))
        b = g.bic(Zs)
        if gmm is None or b < best_bic:
            best_bic, gmm = b, g
    assert gmm is not None
    cov = gmm.covariances[:, :d, :d] + 1e-6 * np.eye(d)
    return GaussianMixture(gmm.priors, gmm.means[:, :d], cov)


def _p_from_params(theta: np.ndarray, d: int) -> np.ndarray:
    rows, cols = np.tril_indices(d)
    diag = rows == cols
    t = theta.copy()
    t[diag] -= t[diag].mean()  # det P = 1
    L = np.zeros((d, d))
    L[rows, cols] = np.where(diag, np.exp(t), t)
    return L @ L.T


def p_objective(P: np.ndarray, Xn: np.ndarray, Vn: np.ndarray, rate: float = 0.0) -> float:
    """The squared velocity error the Lyapunov condition alone forces on the data, for a given P:
    ``mean_n max(0, x_n^T P xdot_n + rate x_n^T P x_n)^2 / |P x_n|^2`` (each term is the squared Euclidean
    distance from ``xdot_n`` to the half-space ``{f : x_n^T P f <= -rate x_n^T P x_n}`` that every field with
    contraction rate ``rate`` lies in), divided by ``mean_n |xdot_n|^2``. Independent of P's scale."""
    PX = Xn @ P
    r = np.maximum((PX * Vn).sum(axis=1) + rate * (PX * Xn).sum(axis=1), 0.0)
    return float((r * r / np.maximum((PX * PX).sum(axis=1), 1e-300)).mean() / max((Vn * Vn).sum(axis=1).mean(),
                                                                                    1e-300))


def _p_loss(theta: np.ndarray, X: np.ndarray, V: np.ndarray, rate: float, reg: float) -> tuple[float, np.ndarray]:
    """:func:`fit_p`'s objective ``p_objective(P) + reg mean(log eig P)^2`` at ``P = P(theta)``
    (:func:`_p_from_params`) and its analytic gradient over theta."""
    d = X.shape[1]
    rows, cols = np.tril_indices(d)
    diag = rows == cols
    t = theta.copy()
    t[diag] -= t[diag].mean()
    L = np.zeros((d, d))
    L[rows, cols] = np.where(diag, np.exp(t), t)
    P = L @ L.T
    PX = X @ P
    r = np.maximum((PX * V).sum(axis=1) + rate * (PX * X).sum(axis=1), 0.0)
    q = np.maximum((PX * PX).sum(axis=1), 1e-300)
    v2 = max(float((V * V).sum(axis=1).mean()), 1e-300)
    lam, E = np.linalg.eigh(P)
    loglam = np.log(lam)
    f = float((r * r / q).mean() / v2 + reg * (loglam ** 2).mean())
    # d(r^2/q) = 2 r/q dr - r^2/q^2 dq with dr = x^T dP (v + rate x), dq = 2 x^T P dP x (dP symmetric)
    a, b = 2.0 * r / q, r * r / (q * q)
    Wr = (a[:, None] * X).T @ (V + rate * X)
    Wq = (b[:, None] * PX).T @ X
    GP = (0.5 * (Wr + Wr.T) - (Wq + Wq.T)) / (len(X) * v2) + (E * (2.0 * reg * loglam / (lam * d))) @ E.T
    GL = 2.0 * GP @ L  # dP = dL L^T + L dL^T
    g = GL[rows, cols]
    g[diag] *= np.exp(t[diag])
    g[diag] -= g[diag].mean()  # through the centring of the log diagonal
    return f, g


def fit_p(Xn: np.ndarray, Vn: np.ndarray, rate: float = 0.0, reg: float = 1e-3, n_starts: int = 24,
          seed: int = 0) -> np.ndarray:
    """Lyapunov matrix P (``det P = 1``) that forces the least velocity error on the demonstrations.

    Minimises :func:`p_objective` (with the fit's contraction ``rate``, normalised units)
    ``+ reg mean(log eig(P))^2`` over the Cholesky factor of P (log diagonal in [-3, 3]) with L-BFGS from
    the identity and ``n_starts`` random factors (seeded), keeping the best; the small regulariser keeps P
    well conditioned where the demonstrations do not constrain it.
    """
    from scipy.optimize import minimize

    d = Xn.shape[1]
    keep = (np.linalg.norm(Xn, axis=1) > 1e-3) & (np.linalg.norm(Vn, axis=1) > 1e-3)
    if d == 1 or keep.sum() < d + 1:
        return np.eye(d)
    Xk, Vk = Xn[keep], Vn[keep]

    def J(theta: np.ndarray) -> tuple[float, np.ndarray]:
        return _p_loss(theta, Xk, Vk, rate, reg)

    n = d * (d + 1) // 2
    rng = np.random.default_rng(seed)
    starts = [np.zeros(n)] + [rng.uniform(-1.5, 1.5, n) for _ in range(int(n_starts))]
    # Screen every start, refine the best few.
    scored = sorted(starts, key=lambda th: J(th)[0])[:4]
    best, best_J = np.zeros(n), J(np.zeros(n))[0]
    for t0 in scored:
        res = minimize(J, t0, jac=True, method="L-BFGS-B", bounds=[(-3.0, 3.0)] * n, options={"maxiter": 200})
        if np.isfinite(res.fun) and res.fun < best_J - 1e-12:
            best, best_J = res.x, float(res.fun)
    return _p_from_params(best, d)


def _project(W: np.ndarray, K: int, d: int, c: float, m: float, s: float) -> np.ndarray:
    """Euclidean projection of the stacked ``A'_k^T`` (K d, d) onto ``c <= -eig(sym A'_k) <= m``,
    ``|skew A'_k|_F <= sqrt(2) s`` (the spectral bound ``s`` for d <= 3; conservative beyond)."""
    A = np.transpose(W.reshape(K, d, d), (0, 2, 1))
    sym = 0.5 * (A + np.transpose(A, (0, 2, 1)))
    skew = 0.5 * (A - np.transpose(A, (0, 2, 1)))
    lam, V = np.linalg.eigh(sym)
    lam = np.clip(lam, -m, -c)
    sym = (V * lam[:, None, :]) @ np.transpose(V, (0, 2, 1))
    nrm = np.sqrt((skew * skew).sum(axis=(1, 2)))
    lim = np.sqrt(2.0) * s
    skew = skew * np.minimum(1.0, lim / np.maximum(nrm, 1e-300))[:, None, None]
    return np.transpose(sym + skew, (0, 2, 1)).reshape(K * d, d)


def solve_dynamics(
    Xn: np.ndarray,
    Vn: np.ndarray,
    H: np.ndarray,
    P: np.ndarray,
    c: float,
    m: float,
    s: float,
    *,
    ridge: float = 1e-4,
    max_iter: int = 3000,
    tol: float = 1e-6,
    sample_weight: np.ndarray | None = None,
) -> tuple[np.ndarray, int]:
    """The A_k (normalised units) minimising ``1/(2N) sum_n |sum_k h_nk A_k x_n - xdot_n|^2 +
    ridge/2 sum_k |A'_k + I|^2`` subject to the constraints of the module docstring, by FISTA with restarts.

    Args:
        Xn, Vn: positions and velocities (N, d), normalised.
        H: responsibilities (N, K).
        P: Lyapunov matrix (d, d).
        c, m, s: rate, stiffness and skew bounds (normalised units, 0 < c <= m).
        ridge: pull towards ``A'_k = -I`` (the data's own rate), relative to the features' scale; it only
            matters for components with little data.
        sample_weight: per-sample factors (N,) on the residuals (the squared error of sample n counts
            ``sample_weight[n]^2`` times); None: all 1.

    Returns:
        A (K, d, d) in x coordinates, and the iterations used.
    """
    N, d = Xn.shape
    K = H.shape[1]
    R, Ri = _sqrtm_spd(P)
    Y = Xn @ R
    Z = (H[:, :, None] * Y[:, None, :]).reshape(N, K * d)
    Vw = Vn
    if sample_weight is not None:
        Z = Z * sample_weight[:, None]
        Vw = Vn * sample_weight[:, None]
    G = Z.T @ Z / N
    C = Z.T @ Vw / N
    lam_r = float(ridge * np.trace(G) / (K * d))
    W0 = np.tile(-np.eye(d), (K, 1))
    Ri2 = Ri @ Ri
    Lip = float(np.linalg.eigvalsh(G).max()) * float(np.linalg.eigvalsh(Ri2).max()) + lam_r

    def grad(W: np.ndarray) -> np.ndarray:
        return G @ W @ Ri2 - C @ Ri + lam_r * (W - W0)

    def obj(W: np.ndarray) -> float:
        return float(0.5 * np.einsum("ij,ij->", W, G @ W @ Ri2) - np.einsum("ij,ij->", W, C @ Ri)
                     + 0.5 * lam_r * ((W - W0) ** 2).sum())

    # Start: unconstrained least squares, projected.
    # vec(G W Ri2) = (Ri2 kron G) vec(W), column-major vec.
    M = np.kron(Ri2, G) + lam_r * np.eye(K * d * d)
    try:
        Wls = np.linalg.solve(M, (C @ Ri + lam_r * W0).ravel(order="F")).reshape(K * d, d, order="F")
    except np.linalg.LinAlgError:
        Wls = W0
    W = _project(Wls, K, d, c, m, s)
    Yv, t, f_prev = W.copy(), 1.0, obj(W)
    it = 0
    for it in range(1, int(max_iter) + 1):  # noqa: B007
        Wn = _project(Yv - grad(Yv) / Lip, K, d, c, m, s)
        f = obj(Wn)
        if f > f_prev:  # restart the momentum
            t, Yv = 1.0, W.copy()
            continue
        tn = 0.5 * (1.0 + np.sqrt(1.0 + 4.0 * t * t))
        step = Wn - W
        Yv = Wn + ((t - 1.0) / tn) * step
        W, t = Wn, tn
        done = float(np.abs(step).max()) <= tol * (1.0 + float(np.abs(W).max()))
        f_prev = f
        if done:
            break
    Ap = np.transpose(W.reshape(K, d, d), (0, 2, 1))
    return Ri @ Ap @ R, it


def _field_n(gmm: GaussianMixture, An: np.ndarray, X: np.ndarray, vmax: float | None) -> np.ndarray:
    """``sum_k h_k(x) A_k x`` (normalised units), capped at ``vmax``: the fitted field before it is a model."""
    V = np.einsum("nk,kij,nj->ni", gmm.predict_proba(X), An, X)
    return V if vmax is None else cap_speed(V, vmax)


def rollout_corrections(
    gmm: GaussianMixture,
    An: np.ndarray,
    Xn: np.ndarray,
    Vn: np.ndarray,
    rng: np.random.Generator,
    *,
    max_speed: float | None = None,
    width: float = 0.15,
    horizon: float = 0.5,
    n_starts: int = 200,
    n_steps: int = 20,
    gain: float = 1.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Corrective samples on the field's own rollouts (data aggregation in the manner of DAgger, Ross et al.
    2011): where the fitted field actually takes the state near the demonstrations, which velocity leads
    back onto them.

    ``n_starts`` training samples are drawn (seeded ``rng``), displaced by Gaussian noise of standard deviation
    ``width``, and rolled out by forward Euler for ``horizon`` (``n_steps`` steps). Each visited state ``x`` is
    matched to a demonstration sample ``j`` by *monotone progress* along the stacked samples: from the
    rollout's origin sample, each step moves ``j`` forward to the nearest sample within the arc length the
    state can travel in that step (3 x the fastest speed times the step, at most 64 samples; never backwards,
    and never across the jump from one demonstration's end to the next one's start), so a rollout that cuts a
    corner or drifts towards a neighbouring stroke keeps its own stroke's correspondence (nearest-sample
    matching in space taught such fields to cut the corner). Its target velocity is ``xdot_j + gain (x_j - x)``:
    the demonstration's velocity plus the tube's pull back onto it.

    Args:
        gmm: the gating (normalised positions).
        An: the current linear systems (K, d, d), normalised units.
        Xn, Vn: training positions and velocities in their stacked order (N, d), normalised.
        max_speed: the field's speed cap (normalised; None: none).
        width, horizon: start displacement (relative to rms|x|) and rollout duration (in units of
            ``rms|x| / rms|xdot|``).

    Returns:
        states (n_starts n_steps, d), their target velocities (same shape), and the matched sample indices.
    """
    N, d = Xn.shape
    M = min(int(n_starts), N)
    idx = rng.choice(N, size=M, replace=False)
    x = Xn[idx] + float(width) * rng.standard_normal((M, d))
    dt = float(horizon) / int(n_steps)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(Xn, axis=0), axis=1))])
    vtop = float(np.linalg.norm(Vn, axis=1).max()) if max_speed is None else float(max_speed)
    reach = 3.0 * dt * vtop
    offsets = np.arange(64)
    j = idx.copy()
    states, matches = [], []
    for _ in range(int(n_steps)):
        x = x + dt * _field_n(gmm, An, x, max_speed)
        cand = np.minimum(j[:, None] + offsets[None, :], N - 1)
        dist = np.linalg.norm(Xn[cand] - x[:, None, :], axis=2)
        dist[(arc[cand] - arc[j][:, None]) > reach] = np.inf
        j = cand[np.arange(M), dist.argmin(axis=1)]
        states.append(x)
        matches.append(j)
    S, J = np.vstack(states), np.concatenate(matches)
    return S, Vn[J] + float(gain) * (Xn[J] - S), J


def fit_lpvds(
    X: npt.ArrayLike,
    Xd: npt.ArrayLike,
    K: int | None = None,
    *,
    gating: str = "pc",
    k_max: int = 15,
    seed: int = 0,
    margin: float = DEFAULT_MARGIN,
    min_rate: float | None = None,
    max_rate: float | None = DEFAULT_MAX_RATE,
    speed_factor: float | None = DEFAULT_SPEED_FACTOR,
    learn_p: bool = True,
    direction_weight: float = DEFAULT_DIRECTION_WEIGHT,
    bic_subsample: int = DEFAULT_BIC_SUBSAMPLE,
    attractor: npt.ArrayLike | None = None,
    max_iter: int = 3000,
    tube: float = DEFAULT_TUBE,
    tube_gain: float = 1.0,
    n_tube: int = 2,
    n_init: int = DEFAULT_GATING_INITS,
    em_tol: float = DEFAULT_GATING_TOL,
    refine: int = DEFAULT_REFINE,
    refine_weight: float = DEFAULT_REFINE_WEIGHT,
    refine_width: float = DEFAULT_REFINE_WIDTH,
    refine_horizon: float = DEFAULT_REFINE_HORIZON,
    refine_starts: int = 200,
    damm_options: dict[str, Any] | None = None,
) -> LPVDSResult:
    """Fit an LPV-DS with a learned quadratic Lyapunov function.

    Args:
        X: positions relative to the target (target at the origin), shape (N, d), data units.
        Xd: velocities, shape (N, d), data units per second.
        K: number of components (default: BIC over 1..``k_max`` on the gating features).
        gating: "pc" (positions + heading, default) or "em" (positions only); see the module docstring;
            "damm": the Dirichlet-process mixture of :mod:`lfd.learn.damm` (K inferred, no BIC).
        seed: seeds the gating EM.
        margin: contraction rate ``c`` relative to ``rms|xdot| / rms|x|`` (as SEDS's margin).
        min_rate: minimum contraction rate [1/s]: ``c = max(margin rate, min_rate)`` (physical units).
        max_rate: stiffness bound ``m = s`` relative to ``rms|xdot| / rms|x|`` (None: unbounded); it must be
            at least the rate ``c``.
        speed_factor: speed cap as a multiple of the fastest training speed (None: no cap).
        learn_p: learn P (else ``P = I``: the SEDS condition ``A_k + A_k^T < 0``).
        direction_weight: weight ``w`` of the heading in the ``pc`` gating features (positions have rms 1).
        bic_subsample: gating EM and BIC on every n-th sample (see :func:`fit_gating`).
        n_init: EM initialisations per K of the gating, the most likely kept (see :func:`fit_gating`).
        em_tol: relative EM tolerance of the gating.
        attractor: target in the data frame, shape (d,) (stored in the model; default origin).
        max_iter: FISTA iterations at most.
        tube: the A_k are fitted to the samples and to ``n_tube`` copies displaced by Gaussian noise ``e`` of
            standard deviation ``tube`` (relative to rms|x|) whose velocity is ``xdot_n - tube_gain r e`` (``r``
            the data's rate ``rms|xdot| / rms|x|``): beside the demonstrations the field then moves along them
            and back towards them at ``tube_gain`` times the data's rate, instead of whatever the nearest
            component extrapolates. 0: the samples alone. Costs a bias of order ``tube^2`` on exactly linear
            data. The noise is seeded by ``seed``.
        refine: rounds of rollout refinement: the A_k are refitted (same convex problem, same constraints, so
            stability still holds by construction) to the samples plus corrective samples on the current
            field's own rollouts (:func:`rollout_corrections`: ``refine_starts`` rollouts of ``refine_horizon``
            from training samples displaced by ``refine_width``; each state's target is the velocity of the
            demonstration sample it has progressed to plus ``tube_gain`` times the pull back onto it). The tube
            teaches the field beside the demonstrations where noise puts the state; this teaches it where the
            field itself goes (cutting corners, drifting off at starts outside the demonstrations). 0: none.
        refine_weight: total weight of the corrections relative to the samples'.
        damm_options: keyword arguments of :func:`lfd.learn.damm.fit_damm_gating` (``gating="damm"`` only).

    Returns:
        an :class:`LPVDSResult` whose model has passed :meth:`LPVDSModel.check_stability`.
    """
    X = check_array(X, "X", (None, None))
    Xd = check_array(Xd, "Xd", X.shape)
    n_samples, d = X.shape
    if n_samples < 2 * d + 2:
        raise TrainingError(f"LPV-DS: too few samples ({n_samples}) for d = {d}")
    if gating not in GATINGS:
        raise InvalidInputError(f"gating: expected one of {list(GATINGS)}, got {gating!r}")
    eps = check_positive(margin, "margin")
    if tube < 0:
        raise InvalidInputError(f"tube: expected >= 0, got {tube}")
    if refine < 0 or refine_weight < 0:
        raise InvalidInputError(f"refine and refine_weight: expected >= 0, got {refine}, {refine_weight}")
    cap = None if speed_factor is None else check_positive(speed_factor, "speed_factor")
    t0 = time.perf_counter()
    sx, sv = _scales(X, Xd)
    if min_rate is not None:
        eps = max(eps, check_positive(min_rate, "min_rate") * sx / sv)
    if max_rate is None:
        m = s = np.inf
    else:
        m = s = check_positive(max_rate, "max_rate")
        if m < eps:
            raise InvalidInputError(f"max_rate ({max_rate}) is below the contraction rate ({eps:.4g}, relative); "
                                    "raise max_rate or lower margin/min_rate")
    Xn, Vn = X / sx, Xd / sv
    gmm = fit_gating(Xn, Vn, K, gating=gating, k_max=k_max, seed=seed, direction_weight=direction_weight,
                     bic_subsample=bic_subsample, n_init=n_init, em_tol=em_tol, damm_options=damm_options)
    P = fit_p(Xn, Vn, eps) if learn_p else np.eye(d)
    Xs, Vs = Xn, Vn
    if tube > 0:
        rng = np.random.default_rng(seed)
        E = rng.standard_normal((int(n_tube), n_samples, d)) * tube
        Xs = np.vstack([Xn, *(Xn + e for e in E)])
        Vs = np.vstack([Vn, *(Vn - tube_gain * e for e in E)])
    H = gmm.predict_proba(Xs)
    An, iters = solve_dynamics(Xs, Vs, H, P, eps, m, s, max_iter=max_iter)
    if refine > 0 and refine_weight > 0:
        vmax_n = None if cap is None else cap * float(np.linalg.norm(Vn, axis=1).max())
        rng_r = np.random.default_rng(seed + 1)
        for _ in range(int(refine)):
            Xr, Vr, _ = rollout_corrections(gmm, An, Xn, Vn, rng_r, max_speed=vmax_n, width=refine_width,
                                            horizon=refine_horizon, n_starts=refine_starts, gain=tube_gain)
            w = np.concatenate([np.ones(len(Xs)), np.full(len(Xr), np.sqrt(refine_weight * len(Xs) / len(Xr)))])
            Xa = np.vstack([Xs, Xr])
            An, iters = solve_dynamics(Xa, np.vstack([Vs, Vr]), gmm.predict_proba(Xa), P, eps, m, s,
                                       max_iter=max_iter, sample_weight=w)
    A = (sv / sx) * An
    vmax = None if cap is None else cap * float(np.linalg.norm(Xd, axis=1).max())
    att = np.zeros(d) if attractor is None else check_array(attractor, "attractor", (d,))
    elapsed = time.perf_counter() - t0
    lam_p = np.linalg.eigvalsh(P)
    stiff = float(np.sqrt(lam_p.max() / lam_p.min()) * (m + s) * sv / sx)
    viol = float(np.mean(np.einsum("ij,jk,ik->i", X, P, Xd) > 0))
    meta: dict[str, Any] = {"gating": gating, "seed": int(seed), "time_s": elapsed, "margin": eps,
                            "scale_x": sx, "scale_v": sv, "contraction_rate": eps * sv / sx,
                            "max_rate": -1.0 if max_rate is None else float(max_rate),
                            "stiffness_bound": stiff, "speed_factor": -1.0 if speed_factor is None else
                            float(speed_factor), "direction_weight": float(direction_weight),
                            "learn_p": bool(learn_p), "p_violation": viol, "iterations": iters,
                            "refine": int(refine), "refine_weight": float(refine_weight)}
    if min_rate is not None:
        meta["min_rate"] = float(min_rate)
    model = LPVDSModel(gmm.priors, sx * gmm.means, sx * sx * gmm.covariances, A, P, att, vmax, meta)
    max_eig = model.check_stability()
    v = model.velocity(X + att)
    rmse = float(np.sqrt(((v - Xd) ** 2).mean(axis=1)).mean())
    model.metadata["rmse_train"] = rmse
    return LPVDSResult(model=model, K=gmm.n_components, seed=int(seed), gating=gating, rmse=rmse,
                       time_s=elapsed, max_eig=max_eig, contraction_rate=eps * sv / sx, stiffness_bound=stiff,
                       p_violation=viol, iterations=iters)


__all__ = [
    "DEFAULT_BIC_SUBSAMPLE",
    "DEFAULT_DIRECTION_WEIGHT",
    "DEFAULT_GATING_INITS",
    "DEFAULT_GATING_TOL",
    "DEFAULT_MARGIN",
    "DEFAULT_MAX_RATE",
    "DEFAULT_REFINE",
    "DEFAULT_REFINE_HORIZON",
    "DEFAULT_REFINE_WEIGHT",
    "DEFAULT_REFINE_WIDTH",
    "DEFAULT_SPEED_FACTOR",
    "DEFAULT_TUBE",
    "GATINGS",
    "SCHEMA",
    "LPVDSModel",
    "LPVDSResult",
    "fit_gating",
    "fit_lpvds",
    "fit_p",
    "p_objective",
    "rollout_corrections",
    "solve_dynamics",
]
