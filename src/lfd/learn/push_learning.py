"""Learning a linear push-effect model by doing: a prior model updated with each executed push.

The update is Bayesian linear regression with the prior model as the prior mean. The prior counts as
``strength`` pushes: its precision is ``strength`` times the mean design outer product ``G0`` of pushes drawn
over the region (positions [m, world], directions, lengths in the model's range), so the posterior weights are

    W = (X^T X + k G0)^-1 (X^T Y + k G0 W0)

for the executed pushes' design ``X`` and targets ``Y`` (:func:`~lfd.learn.push_regression.targets`). This is
the least-squares fit to the real pushes plus ``k`` pushes predicted by the prior. With no pushes it is the
prior; as pushes come it tends to their least-squares fit. It is a refit from the running sums
(``X^T X``, ``X^T Y``: a D x D solve, D = 8 for push-frame with the length), microseconds a push.

"Nothing" as a prior (:func:`travel_prior`): the object moves the commanded length along the push and stays on
the push line, fitted as a linear model of the same features.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError
from lfd.learn.push_effect import DISTANCE_RANGE_META
from lfd.learn.push_regression import LinearPushModel, check_inputs, targets, to_push_frame

#: Pushes drawn to build the prior's precision ``G0`` (and the travel prior's fit); fixed seed.
PRIOR_SAMPLES = 512
#: The square over which those pushes start: |x|, |y| <= this [m, world] (the push table's region).
PRIOR_HALF_WIDTH = 0.6


def prior_pushes(distance_range: tuple[float, float], n: int = PRIOR_SAMPLES, seed: int = 0
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n`` seeded pushes (starts (n, 2) [m, world], directions (n,) [rad], lengths (n,) [m]) over the region."""
    lo, hi = float(distance_range[0]), float(distance_range[1])
    if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
        raise InvalidInputError(f"distance range ({lo}, {hi}): expected two finite lengths [m], low <= high")
    rng = np.random.default_rng(seed)
    return (rng.uniform(-PRIOR_HALF_WIDTH, PRIOR_HALF_WIDTH, (n, 2)), rng.uniform(-np.pi, np.pi, n),
            rng.uniform(lo, hi, n))


def travel_prior(distance_range: tuple[float, float], features: str = "push-frame") -> LinearPushModel:
    """The model of no experience: the object ends the commanded length along the push from its start.

    Fitted as a :class:`LinearPushModel` of ``features`` with the length as an input, so it updates as any
    linear model does. ``distance_range``: the lengths the planner may use [m]."""
    s, t, d = prior_pushes(distance_range)
    ends = s + d[:, None] * np.column_stack([np.cos(t), np.sin(t)])
    model = LinearPushModel.fit(features, s, t, ends, distance=d, uses_distance=True)
    model.name = f"travel-prior-{features}"
    model.extra = {DISTANCE_RANGE_META: [float(distance_range[0]), float(distance_range[1])],
                   "prior": "travel"}
    return model


@dataclass
class PushLearner:
    """A linear model learning from pushes as they come (see the module doc).

    Attributes:
        prior: the model before any push (its features, length input and categories are kept).
        strength: how many pushes the prior counts as (> 0).
        n: pushes learned so far.
    """

    prior: LinearPushModel
    strength: float = 10.0
    n: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.prior, LinearPushModel) or self.prior.categories is not None:
            raise InvalidInputError(f"learning by doing needs a one-object linear push model, got "
                                    f"{getattr(self.prior, 'name', type(self.prior).__name__)!r}; train one with "
                                    "lfd train-push --model linear")
        if not (np.isfinite(self.strength) and self.strength > 0):
            raise InvalidInputError(f"prior strength {self.strength}: expected a number of pushes > 0")
        rng_meta = self.prior.extra.get(DISTANCE_RANGE_META)
        lengths = (float(rng_meta[0]), float(rng_meta[1])) if isinstance(rng_meta, list | tuple) else (0.02, 0.12)
        s, t, d = prior_pushes(lengths)
        x0 = self.prior.design(s, t, d)
        dim = x0.shape[1]
        self._g0 = self.strength * (x0.T @ x0) / len(x0)
        self._xtx = np.zeros((dim, dim))
        self._xty = np.zeros((dim, 2))
        self._along_sum = 0.0

    def add(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike, distance: npt.ArrayLike, end_xy: npt.ArrayLike
            ) -> None:
        """Learn from pushes: starts (N, 2), directions (N,), lengths (N,), ends (N, 2) [m, world, by vision].

        Raises:
            InvalidInputError: shapes disagree, or NaN/inf in a push.
        """
        s, t, d, _ = check_inputs(start_xy, theta, distance)
        e = np.atleast_2d(np.asarray(end_xy, dtype=float))
        if e.shape != s.shape or d is None:
            raise InvalidInputError(f"end_xy: expected shape {s.shape} and the lengths, got {e.shape}")
        if not np.all(np.isfinite(e)):
            raise InvalidInputError("end_xy: NaN or inf in a push's end (not seen?)")
        x = self.prior.design(s, t, d)
        self._xtx += x.T @ x
        self._xty += x.T @ targets(self.prior.features, s, e, t)
        self._along_sum += float(np.sum(to_push_frame(s, e, t)[:, 0]))
        self.n += len(s)

    def with_prior(self, prior: LinearPushModel) -> PushLearner:
        """A learner from ``prior`` (same features and length input) that has learned the same pushes.

        Raises:
            InvalidInputError: ``prior`` has other design columns.
        """
        out = PushLearner(prior, self.strength)
        if out._xtx.shape != self._xtx.shape:
            raise InvalidInputError(f"prior {prior.name!r}: {out._xtx.shape[0]} design columns, the pushes learned "
                                    f"so far have {self._xtx.shape[0]}")
        out._xtx, out._xty, out._along_sum, out.n = self._xtx.copy(), self._xty.copy(), self._along_sum, self.n
        return out

    def model(self) -> LinearPushModel:
        """The posterior model (the prior itself before any push)."""
        if self.n == 0:
            return self.prior
        lhs = self._xtx + self._g0
        coef = np.linalg.solve(lhs, self._xty + self._g0 @ self.prior.coef)
        k = self.strength
        travel = (k * self.prior.mean_travel + self._along_sum) / (k + self.n)
        extra = {**self.prior.extra, "learned_pushes": self.n, "prior_strength": k,
                 "prior_model": self.prior.name}
        return replace(self.prior, coef=coef, mean_travel=travel, extra=extra,
                       name=f"{self.prior.name.removesuffix('+learned')}+learned")


__all__ = ["PRIOR_SAMPLES", "PushLearner", "prior_pushes", "travel_prior"]
