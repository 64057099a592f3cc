"""A push-effect prior for an object no model has seen, learned from other objects' pushes and their shapes.

The universal model's one-hot columns cannot name a new object. :class:`ShapePrior` replaces them by what the
cameras measure of any object: shape features ``f`` (footprint [m], height [m], aspect; see
:mod:`lfd.perception.object_shape`), centred on the training objects' mean and scaled by :data:`SHAPE_SCALE`
to ``z``. Its weights are linear in ``z``:

    W(z) = A0 + z1 A1 + z2 A2 + z3 A3

so the design of a push is ``[phi, z1 phi, z2 phi, z3 phi]`` for the linear model's push features ``phi``
(push-frame with the push length: 8 columns). It is fitted by least squares on the pooled pushes of the
training objects, each row with its object's ``z``, with a ridge penalty ``ridge`` (per push) on ``A1..A3``
only: ``ridge -> inf`` is the pooled model of all training objects, whatever the shape. :meth:`ShapePrior.at`
gives the one-object :class:`~lfd.learn.push_regression.LinearPushModel` of a measured shape, which
:class:`~lfd.learn.push_learning.PushLearner` updates like any other prior. :func:`leave_one_object_out`
scores a ridge by predicting each training object from the others (the use the prior is for).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError, TrainingError
from lfd.learn.push_effect import DISTANCE_RANGE_META
from lfd.learn.push_regression import LinearPushModel, check_inputs, targets, to_push_frame

#: Scale of the shape features (footprint [m], height [m], aspect) in the interaction columns.
SHAPE_SCALE = np.array([0.05, 0.05, 1.0])


def _check_shapes(shape: npt.ArrayLike, n: int) -> np.ndarray:
    f = np.atleast_2d(np.asarray(shape, dtype=float))
    if f.shape[0] == 1 and n > 1:
        f = np.repeat(f, n, axis=0)
    if f.shape != (n, len(SHAPE_SCALE)) or not np.all(np.isfinite(f)):
        raise InvalidInputError(f"shape features: expected {n} finite rows of (footprint [m], height [m], aspect), "
                                f"got shape {f.shape}")
    return f


@dataclass
class ShapePrior:
    """A linear push model whose weights depend linearly on the object's measured shape (see the module doc).

    Attributes:
        base: a linear model of the push features (its ``features``/``uses_distance`` give ``phi``).
        coef: weights (D (1 + F), 2): blocks ``A0, A1, ..`` of :attr:`base`'s D columns.
        shape_mean: (F,) mean shape features of the training objects.
        ridge: the penalty on the shape blocks (per push).
        objects: the training objects' names and shape features (for the record).
        distance_range: push lengths of the training pushes [m].
    """

    base: LinearPushModel
    coef: np.ndarray
    shape_mean: np.ndarray
    ridge: float
    objects: dict[str, list[float]]
    distance_range: tuple[float, float]

    def _design(self, s: np.ndarray, t: np.ndarray, d: np.ndarray, shape: np.ndarray) -> np.ndarray:
        phi = self.base.design(s, t, d)
        z = (shape - self.shape_mean) / SHAPE_SCALE
        return np.hstack([phi] + [phi * z[:, j:j + 1] for j in range(z.shape[1])])

    @classmethod
    def fit(cls, start_xy: npt.ArrayLike, theta: npt.ArrayLike, distance: npt.ArrayLike, end_xy: npt.ArrayLike,
            shape: npt.ArrayLike, objects: npt.ArrayLike, *, ridge: float = 1.0,
            features: str = "push-frame") -> ShapePrior:
        """Fit on pooled pushes (starts (N, 2), directions (N,), lengths (N,), ends (N, 2) [m, world]), each
        row's object shape features ``shape`` (N, 3) and object name ``objects`` (N,).

        Raises:
            InvalidInputError: shapes disagree, or ``ridge`` is negative or not a number.
            TrainingError: no pushes.
        """
        s, t, d, _ = check_inputs(start_xy, theta, distance)
        e = np.atleast_2d(np.asarray(end_xy, dtype=float))[:, :2]
        if len(e) != len(s):
            raise InvalidInputError(f"end_xy: expected {len(s)} end points, got {len(e)}")
        f = _check_shapes(shape, len(s))
        names = np.asarray(objects, dtype=str)
        if names.shape != (len(s),):
            raise InvalidInputError(f"objects: expected {len(s)} names, got shape {names.shape}")
        if not (np.isfinite(ridge) or ridge == np.inf) or ridge < 0:
            raise InvalidInputError(f"ridge {ridge}: expected a penalty >= 0 (inf: the pooled model)")
        if len(s) == 0:
            raise TrainingError("shape prior: no training pushes")
        per_object = {str(o): f[names == o].mean(axis=0) for o in sorted(set(names.tolist()))}
        mean = np.mean(np.array(list(per_object.values())), axis=0)
        base = LinearPushModel(features, np.zeros((0, 2)), uses_distance=True)
        prior = cls(base, np.zeros((0, 2)), mean, float(ridge), {o: v.tolist() for o, v in per_object.items()},
                    (float(d.min()), float(d.max())))
        y = targets(features, s, e, t)
        dim = base.design(s[:1], t[:1], d[:1]).shape[1]
        if ridge == np.inf:  # the pooled model: shape blocks zero
            w0 = np.linalg.lstsq(base.design(s, t, d), y, rcond=None)[0]
            prior.coef = np.vstack([w0, np.zeros((dim * len(SHAPE_SCALE), 2))])
        else:
            x = prior._design(s, t, d, f)
            pen = np.zeros(x.shape[1])
            pen[dim:] = ridge * len(s)
            prior.coef = np.linalg.lstsq(np.vstack([x, np.diag(np.sqrt(pen))]),
                                         np.vstack([y, np.zeros((len(pen), 2))]), rcond=None)[0]
        prior.base.mean_travel = float(np.mean(to_push_frame(s, e, t)[:, 0]))
        return prior

    def at(self, shape: npt.ArrayLike, name: str = "shape-prior") -> LinearPushModel:
        """The one-object linear model for an object of measured shape features ``shape`` (3,)."""
        f = _check_shapes(shape, 1)[0]
        z = (f - self.shape_mean) / SHAPE_SCALE
        blocks = self.coef.reshape(1 + len(z), -1, 2)
        coef = blocks[0] + np.tensordot(z, blocks[1:], axes=1)
        # the mean travel for the planners: the prior's own prediction over its training lengths
        mid = 0.5 * (self.distance_range[0] + self.distance_range[1])
        travel = float((self.base.design(np.zeros((1, 2)), np.zeros(1), np.array([mid])) @ coef[:, 0])[0])
        return LinearPushModel(self.base.features, coef, uses_distance=True, mean_travel=max(travel, 1e-3),
                               name=name, extra={DISTANCE_RANGE_META: list(self.distance_range), "prior": "shape",
                                                 "shape_features": f.tolist(), "shape_ridge": self.ridge,
                                                 "shape_trained_on": sorted(self.objects)})


def leave_one_object_out(start_xy: npt.ArrayLike, theta: npt.ArrayLike, distance: npt.ArrayLike,
                         end_xy: npt.ArrayLike, shape: npt.ArrayLike, objects: npt.ArrayLike, ridge: float
                         ) -> dict[str, float]:
    """End-point RMSE [m] of each training object predicted by the shape prior fitted on the others.

    Raises:
        InvalidInputError: fewer than two objects.
    """
    s, t, d, _ = check_inputs(start_xy, theta, distance)
    e = np.atleast_2d(np.asarray(end_xy, dtype=float))[:, :2]
    f = _check_shapes(shape, len(s))
    names = np.asarray(objects, dtype=str)
    kinds = sorted(set(names.tolist()))
    if len(kinds) < 2:
        raise InvalidInputError(f"leave-one-object-out needs two objects or more, got {kinds}")
    out = {}
    for o in kinds:
        tr, te = names != o, names == o
        prior = ShapePrior.fit(s[tr], t[tr], d[tr], e[tr], f[tr], names[tr], ridge=ridge)
        pred = prior.at(f[te].mean(axis=0)).predict(s[te], t[te], d[te])
        out[o] = float(np.sqrt(np.mean(np.sum((pred - e[te]) ** 2, axis=1))))
    return out


__all__ = ["SHAPE_SCALE", "ShapePrior", "leave_one_object_out"]
