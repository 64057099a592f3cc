"""Online correction of a push-effect model from the pushes a closed loop has just made.

A trained model's error is partly systematic for a given place and push: a brick that slid 5 cm to the left of
its prediction from here, pushed this way, will likely slide again. :class:`LocalResidualCorrection` keeps the
residuals (observed minus predicted end) of the pushes executed so far, in each push's own frame (``along`` the
push, ``side`` to its left), and :class:`CorrectedPushModel` adds their kernel-weighted mean to the base model's
prediction, shrunk toward zero by a prior weight: one observed push of the same kind corrects by
``1 / (1 + prior)`` of its residual, several by more. Far from every observed push (position, direction or
length) the base model is unchanged.

Frames and units: start/end positions on the table [m, world], ``theta`` [rad], ``distance`` [m] (the
commanded push length, as :class:`~lfd.learn.push_effect.PushEffectModel`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from lfd.learn.push_effect import DEFAULT_PUSH_DISTANCE, PushEffectModel
from lfd.learn.push_regression import check_inputs, from_push_frame, to_push_frame, wrap_angle


@dataclass
class LocalResidualCorrection:
    """Residuals of executed pushes and the kernel that spreads them.

    Attributes:
        position_scale: kernel width over the start position [m].
        direction_scale: kernel width over the push direction [rad].
        distance_scale: kernel width over the push length [m].
        prior: weight of the zero correction (shrinkage), in units of one identical observed push.
    """

    position_scale: float = 0.05
    direction_scale: float = np.deg2rad(20.0)
    distance_scale: float = 0.03
    prior: float = 1.0
    starts: list[np.ndarray] = field(default_factory=list)
    thetas: list[float] = field(default_factory=list)
    distances: list[float] = field(default_factory=list)
    residuals: list[np.ndarray] = field(default_factory=list)

    def add(self, start_xy: npt.ArrayLike, theta: float, distance: float, predicted_xy: npt.ArrayLike,
            observed_xy: npt.ArrayLike) -> None:
        """Record one executed push: its start, direction, length, the end the base model predicted and the end
        observed (all world frame, [m], [rad]); non-finite observations are ignored."""
        s = np.asarray(start_xy, dtype=float).reshape(-1)[:2]
        p = np.asarray(predicted_xy, dtype=float).reshape(-1)[:2]
        o = np.asarray(observed_xy, dtype=float).reshape(-1)[:2]
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(p)) and np.all(np.isfinite(o))
                and np.isfinite(theta) and np.isfinite(distance)):
            return
        t = np.array([float(theta)])
        self.starts.append(s)
        self.thetas.append(float(theta))
        self.distances.append(float(distance))
        self.residuals.append(to_push_frame(p[None], o[None], t)[0])

    def __len__(self) -> int:
        return len(self.residuals)

    def correction(self, start_xy: np.ndarray, theta: np.ndarray, distance: np.ndarray) -> np.ndarray:
        """The (along, side) corrections (N, 2) [m] of pushes (N,) in their own frames."""
        if not self.residuals:
            return np.zeros((len(start_xy), 2))
        s0, t0 = np.asarray(self.starts), np.asarray(self.thetas)
        d0, r0 = np.asarray(self.distances), np.asarray(self.residuals)
        dp = np.linalg.norm(start_xy[:, None, :] - s0[None], axis=2) / self.position_scale
        dt = wrap_angle(theta[:, None] - t0[None]) / self.direction_scale
        dd = (distance[:, None] - d0[None]) / self.distance_scale
        w = np.exp(-0.5 * (dp ** 2 + dt ** 2 + dd ** 2))  # (N, M)
        return (w @ r0) / (self.prior + w.sum(axis=1))[:, None]


@dataclass
class CorrectedPushModel:
    """``base`` plus the :class:`LocalResidualCorrection` of the pushes seen so far (a
    :class:`~lfd.learn.push_effect.PushEffectModel`; not affine in the start once it has residuals, so the
    inverse planner solves it numerically)."""

    base: PushEffectModel
    residual: LocalResidualCorrection = field(default_factory=LocalResidualCorrection)
    name: str = field(init=False)
    uses_distance: bool = field(init=False)
    extra: dict = field(init=False)

    def __post_init__(self) -> None:  # the base model's, as the planners read them
        self.name = str(self.base.name)
        self.uses_distance = bool(self.base.uses_distance)
        self.extra = dict(getattr(self.base, "extra", {}) or {})  # e.g. the training length range

    def predict(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike,
                distance: npt.ArrayLike | None = None) -> np.ndarray:
        single = np.asarray(start_xy).ndim == 1
        s, t, d, _ = check_inputs(start_xy, theta, distance)
        end = np.atleast_2d(np.asarray(self.base.predict(s, t, d if self.uses_distance else None), dtype=float))
        if len(self.residual):
            dd = d if self.uses_distance else np.full(len(s), DEFAULT_PUSH_DISTANCE)
            end = end + from_push_frame(np.zeros_like(s), self.residual.correction(s, t, dd), t)
        return end[0] if single else end

    def predict_std(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike,
                    distance: npt.ArrayLike | None = None) -> np.ndarray | None:
        return self.base.predict_std(start_xy, theta, distance)


__all__ = ["CorrectedPushModel", "LocalResidualCorrection"]
