"""Non-linear push-effect regressors from scikit-learn: k-nearest neighbours, gradient boosting and a
Gaussian process with a predictive standard deviation.

Inputs are the columns of a feature set of :mod:`lfd.learn.push_regression` (without its constant
column), plus the one-hot object/surface columns for a universal model; targets are the world end point
(phi0..phi3) or the push-frame displacement (``push-frame``, ``push-frame-yaw``), one estimator per
target coordinate.
Settings are fixed once (no tuning on test data):

* ``knn``: standardised inputs, 5 neighbours, uniform weights.
* ``gbr``: 200 trees of depth 2, learning rate 0.05, subsample 0.8 (seeded).
* ``gp``: standardised inputs and targets, kernel ``C * RBF(ARD) + White``, 2 optimiser restarts (seeded).

Positions [m, world], theta [rad].
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError, TrainingError
from lfd.learn.push_effect import DEFAULT_PUSH_DISTANCE
from lfd.learn.push_regression import (
    YAW_SETS,
    Categories,
    PushRegressorBase,
    check_inputs,
    feature_names,
    targets,
    to_push_frame,
)

SKLEARN_KINDS = ("knn", "gbr", "gp")
MODEL_KINDS = ("linear", *SKLEARN_KINDS)


def make_estimator(kind: str, n_inputs: int, seed: int = 0) -> Any:
    """A fresh, unfitted scikit-learn estimator of ``kind`` (one target coordinate)."""
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    if kind == "knn":
        from sklearn.neighbors import KNeighborsRegressor

        return make_pipeline(StandardScaler(), KNeighborsRegressor(n_neighbors=5))
    if kind == "gbr":
        from sklearn.ensemble import GradientBoostingRegressor

        return GradientBoostingRegressor(n_estimators=200, max_depth=2, learning_rate=0.05, subsample=0.8,
                                         random_state=seed)
    if kind == "gp":
        from sklearn.gaussian_process import GaussianProcessRegressor
        from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

        kernel = (ConstantKernel(1.0, (1e-3, 1e3)) * RBF(np.ones(n_inputs), (1e-2, 1e3))
                  + WhiteKernel(0.1, (1e-6, 1e1)))
        return make_pipeline(StandardScaler(), GaussianProcessRegressor(
            kernel, normalize_y=True, n_restarts_optimizer=2, random_state=seed))
    raise InvalidInputError(f"model: unknown kind {kind!r}; choose one of {', '.join(MODEL_KINDS)}")


@dataclass
class SklearnPushModel(PushRegressorBase):
    """A scikit-learn push-effect model (``kind`` in :data:`SKLEARN_KINDS`), one estimator per target.

    Attributes:
        kind: ``knn``, ``gbr`` or ``gp``.
        features: the input feature set (and the target: world end point or push-frame displacement).
        estimators: two fitted estimators (Xf, Yf) or (along, side).
        uses_distance, mean_travel, categories, context, extra: as :class:`~lfd.learn.push_regression.LinearPushModel`.
    """

    kind: str
    features: str
    estimators: list[Any]
    uses_distance: bool = False
    mean_travel: float = DEFAULT_PUSH_DISTANCE
    categories: Categories | None = None
    context: tuple[str, str] | None = None
    seed: int = 0
    extra: dict[str, object] = field(default_factory=dict)
    name: str = ""
    _drop_constant: bool = True
    yaw_resolved: bool = False

    def __post_init__(self) -> None:
        self.name = self.name or f"{self.kind}-{self.features}" + ("-universal" if self.categories else "")

    @classmethod
    def fit(cls, kind: str, features: str, start_xy: npt.ArrayLike, theta: npt.ArrayLike, end_xy: npt.ArrayLike,
            distance: npt.ArrayLike | None = None, uses_distance: bool = False, seed: int = 0,
            objects: npt.ArrayLike | None = None, surfaces: npt.ArrayLike | None = None, *,
            object_yaw: npt.ArrayLike | None = None, yaw_resolved: bool = False) -> SklearnPushModel:
        """Fit on training pushes (see :meth:`LinearPushModel.fit <lfd.learn.push_regression.LinearPushModel.fit>`)."""
        if kind not in SKLEARN_KINDS:
            raise InvalidInputError(f"model: unknown kind {kind!r}; choose one of {', '.join(SKLEARN_KINDS)}")
        feature_names(features)
        s, t, d, _ = check_inputs(start_xy, theta, distance)
        e = np.atleast_2d(np.asarray(end_xy, dtype=float))[:, :2]
        if len(e) != len(s):
            raise InvalidInputError(f"end_xy: expected {len(s)} end points, got {len(e)}")
        min_n = 6 if kind == "knn" else 3
        if len(s) < min_n:
            raise TrainingError(f"{kind} push model: {len(s)} training pushes, need at least {min_n}")
        cats = None if objects is None or surfaces is None else Categories.from_rows(objects, surfaces)
        model = cls(kind, features, [], uses_distance, categories=cats, seed=seed,
                    yaw_resolved=bool(yaw_resolved and features in YAW_SETS))
        o = None if objects is None else np.asarray(objects, dtype=str)
        f = None if surfaces is None else np.asarray(surfaces, dtype=str)
        x = model.design(s, t, d, o, f, object_yaw)
        y = targets(features, s, e, t)
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise TrainingError(f"{kind} push model: NaN or inf in the training data")
        from sklearn.exceptions import ConvergenceWarning
        from threadpoolctl import threadpool_limits

        # tens to hundreds of rows: BLAS threads only cost (10x slower on a loaded 2-core machine)
        with warnings.catch_warnings(), threadpool_limits(limits=1):
            warnings.simplefilter("ignore", ConvergenceWarning)
            model.estimators = [make_estimator(kind, x.shape[1], seed).fit(x, y[:, k]) for k in range(2)]
        model.mean_travel = float(np.mean(to_push_frame(s, e, t)[:, 0]))
        return model

    def _raw(self, x: np.ndarray) -> np.ndarray:
        gp = self._gp()
        if gp is not None:
            return np.stack([g.mean(x) for g in gp], axis=1)
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=1):
            return np.stack([np.asarray(est.predict(x), dtype=float) for est in self.estimators], axis=1)

    def _raw_std(self, x: np.ndarray) -> np.ndarray | None:
        if self.kind != "gp":
            return None
        gp = self._gp()
        if gp is not None:
            return np.stack([g.std(x) for g in gp], axis=1)
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=1):
            return np.stack([np.asarray(est.predict(x, return_std=True)[1], dtype=float)
                             for est in self.estimators], axis=1)

    def _gp(self) -> list[_GPArrays] | None:
        """The fitted GPs as plain arrays (:class:`_GPArrays`, made once), or None if not of the fixed form."""
        if self.kind != "gp":
            return None
        cached = self.__dict__.get("_gp_cache")
        if cached is None:
            cached = [_GPArrays.of(est) for est in self.estimators]
            self.__dict__["_gp_cache"] = cached
        return None if any(g is None for g in cached) else cached


@dataclass(frozen=True)
class _GPArrays:
    """A fitted ``gp`` pipeline (scaler + ``C * RBF(ARD) + White``, normalised targets) as arrays: the same
    predictive mean and standard deviation as scikit-learn's ``predict``, in plain numpy (a planner asks for
    thousands of small batches; the pipeline's per-call overhead dominated)."""

    shift: np.ndarray
    scale: np.ndarray
    x_train: np.ndarray
    alpha: np.ndarray
    k_inv: np.ndarray
    amplitude: float
    noise: float
    y_mean: float
    y_std: float

    @classmethod
    def of(cls, pipeline: Any) -> _GPArrays | None:
        try:
            scaler, gpr = pipeline[0], pipeline[-1]
            k = gpr.kernel_
            amp, ls, noise = float(k.k1.k1.constant_value), np.asarray(k.k1.k2.length_scale, dtype=float), \
                float(k.k2.noise_level)
            lower = np.asarray(gpr.L_, dtype=float)
            eye = np.eye(len(lower))
            l_inv = np.linalg.solve(lower, eye)
            return cls(np.asarray(scaler.mean_, dtype=float), np.asarray(scaler.scale_, dtype=float) * ls,
                       np.asarray(gpr.X_train_, dtype=float) / ls, np.asarray(gpr.alpha_, dtype=float).reshape(-1),
                       l_inv.T @ l_inv, amp, noise, float(np.asarray(gpr._y_train_mean).reshape(-1)[0]),
                       float(np.asarray(gpr._y_train_std).reshape(-1)[0]))
        except (AttributeError, IndexError, TypeError, ValueError, np.linalg.LinAlgError):
            return None

    def _k(self, x: np.ndarray) -> np.ndarray:
        z = (np.asarray(x, dtype=float) - self.shift) / self.scale
        d2 = (np.sum(z * z, axis=1)[:, None] + np.sum(self.x_train ** 2, axis=1)[None, :]
              - 2.0 * z @ self.x_train.T)
        return self.amplitude * np.exp(-0.5 * np.maximum(d2, 0.0))

    def mean(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(self._k(x) @ self.alpha * self.y_std + self.y_mean)

    def std(self, x: np.ndarray) -> np.ndarray:
        ks = self._k(x)
        var = self.amplitude + self.noise - np.einsum("ij,jk,ik->i", ks, self.k_inv, ks)
        return np.asarray(np.sqrt(np.maximum(var, 0.0)) * self.y_std)


__all__ = ["MODEL_KINDS", "SKLEARN_KINDS", "SklearnPushModel", "make_estimator"]
