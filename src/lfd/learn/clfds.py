"""CLF-DS: an LPV-DS whose stability comes from a richer Lyapunov function than one quadratic.

    f(x) = c(x) (g(x) - u(x) grad V(x)),   u(x) = max(0, grad V . g + rho |x| |grad V|) / |grad V|^2,

with ``g(x) = sum_k h_k(x) A_k (x - x*)`` the mixture field (gating of :mod:`lfd.learn.damm` or BIC, A_k from
the same convex solve as :mod:`lfd.learn.lpvds`, constrained only in stiffness: ``-m <= eig sym A'_k <= m``),
``V`` a :class:`lfd.learn.lyapunov_wsaqf.WSAQF` fitted so the demonstrations decrease it, ``rho`` a rate
[1/s] and ``c(x) = min(1, max_speed / |...|)`` the speed cap. Away from the data, ``g`` is blended into
``-r x`` (:meth:`CLFDSModel.mixture_field`), a field that decreases any WSAQF since ``x . grad V > 0``.
``u`` is the smallest correction along ``grad V`` that makes ``grad V . f <= -rho |x| |grad V|`` (the speed
down V's gradient at least ``rho |x|``): the projection of ``g`` onto that half-space, as in the
control-Lyapunov-function correction of Khansari-Zadeh & Billard 2014, so wherever the data already
decrease ``V`` the field is the mixture's own.

Guarantee: ``dV/dt = c grad V . (g - u grad V) <= -c rho |x| |grad V| < 0`` for every ``x != x*``; with ``V``
positive definite, radially unbounded and with no critical point but the target (WSAQF properties), the target is
globally asymptotically stable. ``f`` is continuous (``u`` and ``grad V`` are) and ``f(x*) = 0``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError, TrainingError
from lfd.learn.dynamical_system import Rollout, box_grid, cap_speed, euler_rollout, register_ds
from lfd.learn.gmm import GaussianMixture
from lfd.learn.lpvds import linear_field_gmr
from lfd.learn.lyapunov_warp import WarpedQuadratic, fit_warp
from lfd.learn.lyapunov_wsaqf import WSAQF, fit_wsaqf
from lfd.validation import check_array, check_positive

SCHEMA = "lfd.clfds/1"
#: Default number of asymmetric terms of the WSAQF.
DEFAULT_N_ASYM = 3
#: Default rate of the field away from the data, relative to the data's rate (0: off).
DEFAULT_FAR_RATE = 1.0
#: Default density level (relative to the median at the samples) below which the field turns to the target.
DEFAULT_DENSITY_FLOOR = 1e-3
#: Default decrease rate ``rho`` relative to the data's rate ``rms|xdot| / rms|x|``.
DEFAULT_CLF_RATE = 0.03
#: Default integration step [s] the field is made for: bounds the condition number of V's quadratic part by
#: ``1 / (rollout_dt r)`` (``r`` the data's rate), so that V's valleys stay wider than one step.
DEFAULT_ROLLOUT_DT = 0.01


@register_ds(SCHEMA)
class CLFDSModel:
    """The field of the module docstring. Satisfies :class:`lfd.learn.dynamical_system.DynamicalSystem`.

    Args:
        priors, means, covariances: gating (means relative to the attractor), shapes (K,), (K, d), (K, d, d).
        A: linear systems (K, d, d) [1/s].
        lyapunov: ``V``, a :class:`WSAQF` or a :class:`lfd.learn.lyapunov_warp.WarpedQuadratic` (data units,
            relative to the attractor).
        rate: ``rho`` [1/s] (> 0).
        attractor: the target (d,).
        max_speed: speed cap [units/s] (None: none).
        metadata: training information.
    """

    def __init__(self, priors: npt.ArrayLike, means: npt.ArrayLike, covariances: npt.ArrayLike, A: npt.ArrayLike,
                 lyapunov: WSAQF | WarpedQuadratic, rate: float, attractor: npt.ArrayLike | None = None,
                 max_speed: float | None = None, metadata: dict[str, Any] | None = None, *,
                 far_rate: float = 0.0, log_density_floor: float = -np.inf) -> None:
        mu = check_array(means, "means", (None, None))
        K, d = mu.shape
        self.priors = check_array(priors, "priors", (K,))
        self.means = mu
        self.covariances = check_array(covariances, "covariances", (K, d, d))
        self.A = check_array(A, "A", (K, d, d))
        if lyapunov.dim != d:
            raise InvalidInputError(f"lyapunov: expected dimension {d}, got {lyapunov.dim}")
        self.lyapunov = lyapunov
        self.rate = check_positive(rate, "rate")
        self.attractor = np.zeros(d) if attractor is None else check_array(attractor, "attractor", (d,))
        self.max_speed = None if max_speed is None else check_positive(max_speed, "max_speed")
        self.metadata: dict[str, Any] = dict(metadata or {})
        self.far_rate = float(far_rate)
        self.log_density_floor = float(log_density_floor)
        if self.far_rate < 0:
            raise InvalidInputError(f"far_rate: expected >= 0, got {far_rate}")
        self._gate = GaussianMixture(self.priors, mu, self.covariances)
        self.d, self.n_components = d, K
        self._gmr = linear_field_gmr(self.priors, mu, self.covariances, self.A)  # sum_k h_k A_k x, as LPV-DS

    def mixture_field(self, Xrel: np.ndarray) -> np.ndarray:
        """The field before the correction, on positions relative to the attractor (N, d): the mixture's
        ``sum_k h_k A_k x``, blended away from the data into ``-far_rate x`` with the weight
        ``w = 1 / (1 + exp(log_density_floor - log p(x)))`` (``p`` the gating density)."""
        g = self._gmr._mean(Xrel)
        if self.far_rate > 0 and np.isfinite(self.log_density_floor):
            w = 1.0 / (1.0 + np.exp(np.clip(self.log_density_floor - self._gate.score_samples(Xrel), -50, 50)))
            g = w[:, None] * g - ((1.0 - w) * self.far_rate)[:, None] * Xrel
        return g

    def _projected(self, Xrel: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The corrected field before the speed cap ``g - u grad V``, and ``V``, ``grad V`` at ``Xrel`` (N, d)."""
        g = self.mixture_field(Xrel)
        V, G = self.lyapunov.value_and_grad(Xrel)
        gg = np.einsum("ij,ij->i", G, G)
        need = self.rate * np.sqrt(np.einsum("ij,ij->i", Xrel, Xrel) * gg)
        u = np.maximum(np.einsum("ij,ij->i", G, g) + need, 0.0) / np.maximum(gg, 1e-300)
        return g - u[:, None] * G, V, G

    def _field(self, Xrel: np.ndarray) -> np.ndarray:
        """Batch field on positions relative to the attractor (N, d) -> (N, d)."""
        return cap_speed(self._projected(Xrel)[0], self.max_speed)

    def velocity(self, X: npt.ArrayLike) -> np.ndarray:
        """Velocities at positions ``X`` (N, d), data frame -> (N, d) [units/s]."""
        X = check_array(X, "X", (None, self.d))
        return self._field(X - self.attractor)

    def velocity_one(self, x: np.ndarray) -> np.ndarray:
        """One query (d,) -> (d,) (no validation)."""
        return self._field((x - self.attractor)[None])[0]

    def rollout(self, x0: npt.ArrayLike, dt: float = 0.01, max_steps: int = 20_000, tol: float = 1.0,
                keep_paths: bool = True) -> Rollout:
        """Forward-Euler simulation from one (d,) or many (M, d) starts (data frame)."""
        return euler_rollout(self._field, self.attractor, x0, dt, max_steps, tol, keep_paths)

    def decrease_on(self, X: npt.ArrayLike) -> np.ndarray:
        """``(grad V . f + c rho |x| |grad V|) / (|x| |grad V|)`` at positions ``X`` (N, d) (data frame, off the
        target), ``c`` the speed
        cap's factor: <= 0 (up to rounding) is the condition the construction guarantees."""
        X = check_array(X, "X", (None, self.d))
        h, V, G = self._projected(X - self.attractor)
        f = cap_speed(h.copy(), self.max_speed)
        c = np.linalg.norm(f, axis=1) / np.maximum(np.linalg.norm(h, axis=1), 1e-300)
        scale = np.maximum(np.linalg.norm(X - self.attractor, axis=1) * np.linalg.norm(G, axis=1), 1e-300)
        return np.einsum("ij,ij->i", G, f) / scale + c * self.rate

    def check_stability(self, raise_on_fail: bool = True, points: npt.ArrayLike | None = None) -> float:
        """``-rho`` when V's structure holds (WSAQF: P_0 > 0, P_l >= 0; warped quadratic: P > 0, warp Lipschitz
        constant < 1) and the decrease condition holds on ``points``
        (default: the stored box corners' grid, else none) and ``V``'s values; else the violation (>= 0).

        Raises:
            TrainingError: when the certificate fails and ``raise_on_fail``.
        """
        e0, el = self.lyapunov.min_eigs()
        ok = e0 > 0 and el >= -1e-9 * max(1.0, e0) and np.isfinite(self.A).all()
        worst = -self.rate
        if ok and points is not None:
            Xs = check_array(points, "points", (None, self.d))
            far = np.linalg.norm(Xs - self.attractor, axis=1) > 1e-6
            if far.any():
                dec = self.decrease_on(Xs[far])
                ok = bool(np.all(np.isfinite(dec)) and dec.max() <= 1e-8)
        if not ok:
            worst = float("nan")
            if raise_on_fail:
                raise TrainingError(f"CLF-DS stability check failed: P_0 min eig {e0:.3g} (> 0), P_l min eig (WSAQF) "
                                    f"or 1 - warp Lipschitz bound {el:.3g} (>= 0), or the decrease condition does "
                                    "not hold on the samples")
        return worst

    def save(self, path: str | Path) -> Path:
        """Write the model (HDF5, ``model = "lfd.clfds/1"``). Refuses a model failing its check."""
        from lfd.model_files import write_model_h5

        max_eig = self.check_stability()
        attrs: dict[str, Any] = {"model": SCHEMA, "attractor": self.attractor, "d": self.d, "K": self.n_components,
                                 "rate": self.rate, "max_eig": max_eig, "max_speed": self.max_speed,
                                 "far_rate": self.far_rate, "log_density_floor": self.log_density_floor}
        for key, value in self.metadata.items():
            if key not in attrs and isinstance(value, str | int | float | bool | np.ndarray):
                attrs[key] = value
        data = {"priors": self.priors, "means": self.means, "covariances": self.covariances, "A": self.A}
        V = self.lyapunov
        if isinstance(V, WarpedQuadratic):
            attrs.update({"lyapunov": "warp", "warp_width": V.width})
            data.update({"warp_P": V.P, "warp_centres": V.centres, "warp_weights": V.weights})
        else:
            attrs["lyapunov"] = "wsaqf"
            data.update({"P0": V.P0, "P": V.P, "mu": V.mu})
        return write_model_h5(path, data, attrs)

    @classmethod
    def load(cls, path: str | Path) -> CLFDSModel:
        """Read a model written by :meth:`save` and check it.

        Raises:
            DataFileError: missing file or datasets, wrong tag, bad shapes.
            TrainingError: the stored Lyapunov function is not valid.
        """
        from lfd.errors import DataFileError
        from lfd.model_files import read_model_h5

        data, attrs = read_model_h5(path, ("priors", "means", "covariances", "A"))
        if attrs.get("model", "") != SCHEMA:
            raise DataFileError(f"{path}: model tag {attrs.get('model', '')!r}, expected {SCHEMA!r}")
        kind = str(attrs.pop("lyapunov", "wsaqf"))
        need = {"wsaqf": ("P0", "P", "mu"), "warp": ("warp_P", "warp_centres", "warp_weights")}.get(kind)
        if need is None:
            raise DataFileError(f"{path}: Lyapunov function kind {kind!r}, expected 'wsaqf' or 'warp'")
        if any(k not in data for k in need):
            missing = [k for k in need if k not in data]
            raise DataFileError(f"{path}: missing dataset(s) {missing}; found {sorted(data)}")
        att = np.atleast_1d(attrs.pop("attractor"))
        vmax = attrs.pop("max_speed", None)
        rate = float(attrs.pop("rate"))
        far = {"far_rate": float(attrs.pop("far_rate", 0.0)),
               "log_density_floor": float(attrs.pop("log_density_floor", -np.inf))}
        try:
            V: WSAQF | WarpedQuadratic
            if kind == "warp":
                V = WarpedQuadratic(data["warp_P"], data["warp_centres"].reshape(-1, data["warp_P"].shape[0]),
                                    data["warp_weights"].reshape(-1, data["warp_P"].shape[0]),
                                    float(attrs.pop("warp_width")))
            else:
                P = data["P"].reshape(-1, *data["P0"].shape)
                V = WSAQF(data["P0"], P, data["mu"].reshape(len(P), -1))
            model = cls(data["priors"], data["means"], data["covariances"], data["A"], V,
                        rate, att, None if vmax is None else float(vmax), attrs, **far)
        except InvalidInputError as exc:
            raise DataFileError(f"{path}: {exc}") from None
        model.check_stability()
        return model


@dataclass(frozen=True)
class CLFDSResult:
    """One CLF-DS fit: the model, K, wall time [s] of the whole fit, training RMSE, the fraction of training
    samples the correction changes (``u > 0``), and the WSAQF objective (forced relative squared error)."""

    model: CLFDSModel
    K: int
    time_s: float
    rmse: float
    corrected_fraction: float
    lyapunov_objective: float


def fit_clfds(
    X: npt.ArrayLike,
    Xd: npt.ArrayLike,
    *,
    gating: str = "damm",
    seed: int = 0,
    n_asym: int = DEFAULT_N_ASYM,
    rate: float = DEFAULT_CLF_RATE,
    max_rate: float = 10.0,
    max_expansion: float | None = None,
    speed_factor: float | None = 1.5,
    tube: float = 0.05,
    n_tube: int = 2,
    attractor: npt.ArrayLike | None = None,
    far_rate: float = DEFAULT_FAR_RATE,
    density_floor: float = DEFAULT_DENSITY_FLOOR,
    damm_options: dict[str, Any] | None = None,
    wsaqf_options: dict[str, Any] | None = None,
    rollout_dt: float | None = DEFAULT_ROLLOUT_DT,
    lyapunov: str = "wsaqf",
) -> CLFDSResult:
    """Fit a CLF-DS (positions ``X`` relative to the target (N, d), velocities ``Xd`` (N, d), data units).

    Gating by :func:`lfd.learn.lpvds.fit_gating` (``gating``: "damm" by default, or "pc"/"em" with K by BIC); V
    by :func:`lfd.learn.lyapunov_wsaqf.fit_wsaqf` from the P-QLF ``P`` (:func:`lfd.learn.lpvds.fit_p`); the A_k
    by :func:`lfd.learn.lpvds.solve_dynamics` on the samples and a tube of virtual samples (``tube``, as in
    :func:`lfd.learn.lpvds.fit_lpvds`), with only the stiffness bound ``max_rate`` (relative); ``rate``: rho
    relative to the data's rate; ``max_expansion``: upper bound on the eigenvalues of ``sym A_k`` (relative; default
    ``max_rate``; 0: every A_k non-expanding); ``speed_factor``: cap as a multiple of the fastest training speed;
    ``far_rate``, ``density_floor``: away from the data (gating density below ``density_floor`` times its median
    at the samples) the field turns into ``-far_rate r x`` (``r`` the data's rate; 0: off);
    ``damm_options`` / ``wsaqf_options``: keyword arguments of the gating and of the WSAQF fit;
    ``rollout_dt``: the integration step [s] the field is made for (None: no bound): the condition number of
    ``P_0`` is bounded by ``1 / (rollout_dt r)``. Why: along the weak axis of ``x^T P_0 x`` the decrease is
    enforced only within ``|x| / cond(P_0)`` of the valley floor (elsewhere ``grad V`` points across the
    valley), while an Euler step moves about ``rollout_dt r |x|``; with a narrower valley the steps jump across
    it and the field's own component along the valley, which the correction leaves alone, decides where the
    rollout goes (it can stall or drift out); ``lyapunov``: "wsaqf" (default) or "warp", a learned diffeomorphism
    of the P-QLF quadratic (:func:`lfd.learn.lyapunov_warp.fit_warp`, ``wsaqf_options`` then its options; no
    condition bound).
    """
    from lfd.learn.lpvds import _scales, fit_gating, fit_p, solve_dynamics

    X = check_array(X, "X", (None, None))
    Xd = check_array(Xd, "Xd", X.shape)
    n, d = X.shape
    t0 = time.perf_counter()
    sx, sv = _scales(X, Xd)
    rho = check_positive(rate, "rate")
    m = check_positive(max_rate, "max_rate")
    Xn, Vn = X / sx, Xd / sv
    gmm = fit_gating(Xn, Vn, None, gating=gating, seed=seed, damm_options=damm_options)
    P = fit_p(Xn, Vn, rho)
    wopts = dict(wsaqf_options or {})
    V: WSAQF | WarpedQuadratic
    if lyapunov == "warp":
        V = fit_warp(Xn, Vn, rate=rho, P0=P, **wopts)
    elif lyapunov == "wsaqf":
        if rollout_dt is not None:
            wopts.setdefault("max_condition", max(1.0 / (check_positive(rollout_dt, "rollout_dt") * sv / sx), 2.0))
        V = fit_wsaqf(Xn, Vn, n_asym=n_asym, rate=rho, P0=P, seed=seed, **wopts)
    else:
        raise InvalidInputError(f"lyapunov: expected 'wsaqf' or 'warp', got {lyapunov!r}")
    Xs, Vs = Xn, Vn
    if tube > 0:
        rng = np.random.default_rng(seed)
        E = rng.standard_normal((int(n_tube), n, d)) * tube
        Xs = np.vstack([Xn, *(Xn + e for e in E)])
        Vs = np.vstack([Vn, *(Vn - e for e in E)])
    grow = m if max_expansion is None else float(max_expansion)
    if not -m <= grow:
        raise InvalidInputError(f"max_expansion: expected >= -max_rate ({-m}), got {max_expansion}")
    An, _ = solve_dynamics(Xs, Vs, gmm.predict_proba(Xs), np.eye(d), -grow, m, m)
    # Back to data units: V(x) = V_n(x / sx) is a WSAQF with P0 / sx^2, P_l / sx^2 and mu_l sx.
    Vd = V.scaled(sx) if isinstance(V, WarpedQuadratic) else WSAQF(V.P0 / sx ** 2, V.P / sx ** 2, V.mu * sx)
    vmax = None if speed_factor is None else check_positive(speed_factor, "speed_factor") * float(
        np.linalg.norm(Xd, axis=1).max())
    att = np.zeros(d) if attractor is None else check_array(attractor, "attractor", (d,))
    elapsed = time.perf_counter() - t0
    from lfd.learn.lyapunov_warp import warp_objective
    from lfd.learn.lyapunov_wsaqf import wsaqf_objective

    meta = {"gating": gating, "seed": int(seed), "time_s": elapsed, "n_asym": int(n_asym), "scale_x": sx,
            "scale_v": sv, "max_condition": float(wopts.get("max_condition") or np.inf)}
    floor = -np.inf
    if far_rate > 0 and density_floor > 0:  # log of density_floor times the median density at the samples
        floor = float(np.median(gmm.score_samples(Xn)) + np.log(density_floor) - d * np.log(sx))
    model = CLFDSModel(gmm.priors, sx * gmm.means, sx * sx * gmm.covariances, (sv / sx) * An, Vd, rho * sv / sx,
                       att, vmax, meta, far_rate=far_rate * sv / sx, log_density_floor=floor)
    model.check_stability(points=box_grid(X + att, 0.2, 41))
    v = model.velocity(X + att)
    g = model.mixture_field(X)
    rmse = float(np.sqrt(((v - Xd) ** 2).mean(axis=1)).mean())
    corrected = float(np.mean(np.linalg.norm(v - cap_speed(g.copy(), vmax), axis=1) > 1e-9 * sv))
    objective = warp_objective(V, Xn, Vn, rho) if isinstance(V, WarpedQuadratic) else wsaqf_objective(V, Xn, Vn, rho)
    return CLFDSResult(model, gmm.n_components, elapsed, rmse, corrected, objective)


__all__ = ["DEFAULT_CLF_RATE", "DEFAULT_N_ASYM", "DEFAULT_ROLLOUT_DT", "SCHEMA", "CLFDSModel", "CLFDSResult",
           "fit_clfds"]
