"""Stable-DS learners behind one interface, chosen by name: ``fit_ds(method, X, Xd, attractor, options)``.

A learner turns stacked demonstrations (positions ``X`` and velocities ``Xd``, (N, d), data units) into a
stability-checked :class:`~lfd.learn.dynamical_system.DynamicalSystem` and a flat dict of its training
figures. :data:`LEARNERS` maps the method names ``lfd train-seds --method`` accepts to learners; a new learner
is one class with ``name``, ``label``, ``check`` and ``fit``, registered there. The options are one
:class:`DSTrainOptions` for every learner: each reads the fields it uses, and ``check`` refuses the settings
it cannot honour (its messages name the fields as the ``lfd train-seds`` flags).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from lfd.errors import InvalidInputError
from lfd.learn.dynamical_system import DynamicalSystem
from lfd.validation import check_choice


@dataclass(frozen=True)
class DSTrainOptions:
    """Training settings of every learner (relative margins and rates are in units of the data's rate
    ``rms|xdot| / rms|x|``; ``min_rate`` in [1/s]).

    Attributes:
        K: number of Gaussians; None: chosen by ``select_k`` (BIC or AIC).
        seed: seed of the initialisation (SEDS trial ``i`` uses ``seed + i``).
        margin: contraction margin (relative). min_rate: minimum contraction rate [1/s] or None.
        speed_factor: speed cap as a multiple of the fastest demonstrated speed; 0: no cap; None: the learner's
            default (SEDS: no cap; LPV-DS: :data:`lfd.learn.lpvds.DEFAULT_SPEED_FACTOR`).
        select_k: ``bic`` or ``aic``.
        objective, max_iter, trials: SEDS's objective (``mse`` / ``likelihood``), L-BFGS iterations and random
            initialisations (the best is kept).
        gating, max_rate, direction_weight: the gating mixture of LPV-DS and CLF-DS (``pc`` positions + heading,
            ``em`` positions, ``damm`` a Dirichlet-process mixture over position and heading with K inferred;
            None: LPV-DS ``pc``, CLF-DS ``damm``), the stiffness bound (relative) and the heading weight of ``pc``.
    """

    K: int | None = None
    seed: int = 0
    margin: float = 0.05
    min_rate: float | None = None
    speed_factor: float | None = None
    select_k: str = "bic"
    objective: str = "mse"
    max_iter: int = 300
    trials: int = 1
    gating: str | None = None
    max_rate: float = 10.0
    direction_weight: float = 0.5


@dataclass(frozen=True)
class DSFit:
    """One learner's result.

    Attributes:
        method: the learner's name. model: the stability-checked DS (data units).
        K: number of Gaussians used. metrics: the training figures (JSON-ready values).
        summary: one line for the user (errors, stability certificate, time).
    """

    method: str
    model: DynamicalSystem
    K: int
    metrics: dict[str, Any]
    summary: str


#: ``report(line)`` receives progress lines (a trial finished, K chosen) while a learner runs.
Report = Callable[[str], None]


class DSLearner(Protocol):
    """A stable-DS learner: ``name`` (the ``--method`` value), ``label`` (for titles), its option check and fit."""

    name: str
    label: str

    def check(self, options: DSTrainOptions) -> None:
        """Refuse settings this learner cannot honour (:class:`InvalidInputError`), before any work."""
        ...

    def fit(self, X: np.ndarray, Xd: np.ndarray, attractor: np.ndarray, options: DSTrainOptions, *,
            report: Report | None = None) -> DSFit:
        """Fit on positions ``X`` and velocities ``Xd`` (N, d) towards ``attractor`` (d,)."""
        ...


def _check_gating(o: DSTrainOptions) -> None:
    """The gating mixtures LPV-DS and CLF-DS accept (None: the learner's default)."""
    from lfd.learn.lpvds import GATINGS

    if o.gating is not None:
        check_choice(o.gating, GATINGS, "--gating", plural="gatings")


def _check_common(o: DSTrainOptions) -> None:
    """Refusals shared by every learner (a typo in an option another learner reads is still refused)."""
    from lfd.learn.seds import OBJECTIVES

    check_choice(o.objective, OBJECTIVES, "--objective", plural="objectives")
    check_choice(o.select_k, ("bic", "aic"), "--select-k", plural="criteria")
    if o.trials < 1:
        raise InvalidInputError(f"--trials: expected >= 1, got {o.trials}")
    if o.speed_factor is not None and not (o.speed_factor >= 0 and math.isfinite(o.speed_factor)):
        raise InvalidInputError(f"--speed-factor: expected >= 0 (0: no cap), got {o.speed_factor}")


class SEDSLearner:
    """SEDS: a GMM over ``[x; xdot]`` with ``A_k + A_k^T < 0`` (:func:`lfd.learn.seds.fit_seds`), ``trials``
    random initialisations, the lowest final error kept."""

    name = "seds"
    label = "SEDS"

    def check(self, options: DSTrainOptions) -> None:
        _check_common(options)

    def fit(self, X: np.ndarray, Xd: np.ndarray, attractor: np.ndarray, options: DSTrainOptions, *,
            report: Report | None = None) -> DSFit:
        from lfd.learn.seds import choose_k, fit_seds

        o = options
        speed_factor = o.speed_factor or 0.0
        K = o.K
        if K is None:
            K = choose_k(X, Xd, k_max=15, criterion=o.select_k, seed=o.seed)
            if report:
                report(f"K = {K} (GMM-{o.select_k.upper()})")
        runs = []
        for i in range(o.trials):
            r = fit_seds(X, Xd, K, objective=o.objective, max_iter=o.max_iter, seed=o.seed + i, margin=o.margin,
                         attractor=attractor, min_rate=o.min_rate, speed_factor=speed_factor or None)
            runs.append(r)
            if report:
                report(f"trial {i + 1}/{o.trials} (seed {o.seed + i}): final error {r.final_error:.6g} "
                       f"rmse {r.rmse:.4g} iterations {r.iterations} time {r.time_s:.2f}s")
        best = min(runs, key=lambda r: r.final_error)
        model = best.model
        model.metadata["trials"] = o.trials
        metrics = {"method": self.name, "K": K, "objective": o.objective, "seed": best.seed,
                   "final_error": best.final_error, "rmse_train": best.rmse, "iterations": best.iterations,
                   "time_s": best.time_s, "max_eig": best.max_eig, "margin": o.margin, "min_rate": o.min_rate,
                   "contraction_rate_per_s": best.contraction_rate, "speed_factor": speed_factor,
                   "max_speed": model.max_speed, "trial_errors": [r.final_error for r in runs]}
        summary = (f"best trial seed {best.seed}: final error {best.final_error:.6g}, max eig {best.max_eig:.4g}, "
                   f"guaranteed contraction rate {best.contraction_rate:.4g} /s")
        return DSFit(self.name, model, K, metrics, summary)


class LPVDSLearner:
    """LPV-DS with a learned Lyapunov matrix ``P`` (``A_k^T P + P A_k < 0``; :func:`lfd.learn.lpvds.fit_lpvds`):
    K by BIC inside the learner when not given; one convex solve, so one trial."""

    name = "lpvds"
    label = "LPV-DS"

    def check(self, options: DSTrainOptions) -> None:
        _check_common(options)
        if options.select_k != "bic":
            raise InvalidInputError(f"--select-k: --method lpvds chooses K by bic only, got {options.select_k!r}")
        _check_gating(options)
        for name, val in (("--max-rate", options.max_rate), ("--direction-weight", options.direction_weight)):
            if not val > 0:
                raise InvalidInputError(f"{name}: expected a positive number, got {val}")

    def fit(self, X: np.ndarray, Xd: np.ndarray, attractor: np.ndarray, options: DSTrainOptions, *,
            report: Report | None = None) -> DSFit:
        from lfd.learn.lpvds import DEFAULT_SPEED_FACTOR, fit_lpvds

        o = options
        speed_factor = DEFAULT_SPEED_FACTOR if o.speed_factor is None else o.speed_factor
        gating = o.gating or "pc"
        r = fit_lpvds(X, Xd, o.K, gating=gating, seed=o.seed, margin=o.margin, min_rate=o.min_rate,
                      max_rate=o.max_rate, speed_factor=speed_factor or None, direction_weight=o.direction_weight,
                      attractor=attractor)
        model = r.model
        metrics = {"method": self.name, "K": r.K, "gating": gating, "seed": o.seed, "rmse_train": r.rmse,
                   "time_s": r.time_s, "max_eig": r.max_eig, "margin": o.margin, "min_rate": o.min_rate,
                   "contraction_rate_per_s": r.contraction_rate, "max_rate": o.max_rate,
                   "stiffness_bound_per_s": r.stiffness_bound, "speed_factor": speed_factor,
                   "max_speed": model.max_speed, "p_violation": r.p_violation, "P": model.P.tolist(),
                   "direction_weight": o.direction_weight}
        summary = (f"LPV-DS K = {r.K}: rmse {r.rmse:.4g}, max eig {r.max_eig:.4g}, guaranteed contraction rate "
                   f"{r.contraction_rate:.4g} /s, |f(x)| <= {r.stiffness_bound:.4g} /s * |x - x*|, "
                   f"time {r.time_s:.2f}s")
        return DSFit(self.name, model, r.K, metrics, summary)


class CLFDSLearner:
    """CLF-DS: a mixture field (the gating, by default a Dirichlet-process mixture with K inferred, and A_k from
    LPV-DS's convex solve) corrected so that a learned weighted sum of asymmetric quadratics (WSAQF) decreases
    everywhere (:func:`lfd.learn.clfds.fit_clfds`). ``K``, ``margin`` and ``min_rate`` are not used: the number of
    components comes from the gating, the decrease rate from the CLF."""

    name = "clfds"
    label = "CLF-DS"

    def check(self, options: DSTrainOptions) -> None:
        _check_common(options)
        _check_gating(options)
        if not options.max_rate > 0:
            raise InvalidInputError(f"--max-rate: expected a positive number, got {options.max_rate}")

    def fit(self, X: np.ndarray, Xd: np.ndarray, attractor: np.ndarray, options: DSTrainOptions, *,
            report: Report | None = None) -> DSFit:
        from lfd.learn.clfds import fit_clfds
        from lfd.learn.lpvds import DEFAULT_SPEED_FACTOR

        o = options
        speed_factor = DEFAULT_SPEED_FACTOR if o.speed_factor is None else o.speed_factor
        gating = o.gating or "damm"
        r = fit_clfds(X, Xd, gating=gating, seed=o.seed, max_rate=o.max_rate, speed_factor=speed_factor or None,
                      attractor=attractor)
        model = r.model
        max_eig = model.check_stability(raise_on_fail=False)
        metrics = {"method": self.name, "K": r.K, "gating": gating, "seed": o.seed, "rmse_train": r.rmse,
                   "time_s": r.time_s, "max_eig": max_eig, "corrected_fraction": r.corrected_fraction,
                   "max_rate": o.max_rate, "speed_factor": speed_factor, "max_speed": model.max_speed}
        summary = (f"CLF-DS K = {r.K} ({gating} gating): rmse {r.rmse:.4g}, field corrected on "
                   f"{r.corrected_fraction * 100:.0f} % of the samples, stability value {max_eig:.4g}, "
                   f"time {r.time_s:.2f}s")
        return DSFit(self.name, model, r.K, metrics, summary)


#: The learners by method name (``lfd train-seds --method``).
LEARNERS: dict[str, DSLearner] = {learner.name: learner for learner in (SEDSLearner(), LPVDSLearner(),
                                                                         CLFDSLearner())}
#: The method names, in the order the CLI lists them.
METHODS = tuple(LEARNERS)


def get_learner(method: str) -> DSLearner:
    """The learner registered as ``method``; raises :class:`InvalidInputError` naming every method."""
    return LEARNERS[check_choice(method, METHODS, "--method", plural="methods")]


def fit_ds(method: str, X: np.ndarray, Xd: np.ndarray, attractor: np.ndarray, options: DSTrainOptions, *,
           report: Report | None = None) -> DSFit:
    """Check ``options`` for the learner ``method`` and fit it (see :class:`DSLearner`)."""
    learner = get_learner(method)
    learner.check(options)
    return learner.fit(X, Xd, attractor, options, report=report)


__all__ = ["LEARNERS", "METHODS", "CLFDSLearner", "DSFit", "DSLearner", "DSTrainOptions", "LPVDSLearner",
           "SEDSLearner", "fit_ds", "get_learner"]
