"""Push-effect baselines: what a model has to beat (all implement :class:`~lfd.learn.push_effect.PushEffectModel`).

* :class:`RandomBaseline`: an end point drawn uniformly over the pushable region (the study's "random").
* :class:`NoMotionBaseline`: the object stays where it is.
* :class:`ExtrapolationBaseline`: start + push length along theta (the study's linear extrapolation,
  10 cm for its fixed pushes).
* :class:`MeanTravelBaseline`: start + the object's mean travel along theta, measured on training pushes
  (a stronger, honest baseline: it knows how far this object goes, but nothing else).

Positions [m, world], theta [rad] (0 = world +x), distance [m].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError, TrainingError
from lfd.learn.push_regression import check_inputs, push_frame, to_push_frame


@dataclass
class RandomBaseline:
    """Uniform end points over the pushable region: the disc of ``radius`` [m] about ``centre`` (2,)
    [m, world] minus the disc of ``exclude_radius`` about ``exclude_centre`` (the arm's axis).

    Deterministic by ``seed``: each :meth:`predict` call draws from a fresh ``default_rng(seed)``, so
    the same inputs give the same draws.
    """

    centre: tuple[float, float] = (0.0, 0.0)
    radius: float = 0.6
    exclude_centre: tuple[float, float] = (0.0, 0.0)
    exclude_radius: float = 0.0
    seed: int = 0
    name: str = "random"
    uses_distance: bool = False

    def __post_init__(self) -> None:
        if not self.radius > 0 or self.exclude_radius < 0:
            raise InvalidInputError(f"RandomBaseline: expected radius > 0 and exclude_radius >= 0 [m], got "
                                    f"{self.radius}, {self.exclude_radius}")
        if np.linalg.norm(np.subtract(self.exclude_centre, self.centre)) + self.radius <= self.exclude_radius:
            raise InvalidInputError("RandomBaseline: the excluded disc covers the whole region")

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` points (n, 2) uniform over the region (rejection sampling from the disc)."""
        out = np.empty((0, 2))
        c, e = np.asarray(self.centre, float), np.asarray(self.exclude_centre, float)
        while len(out) < n:
            m = max(2 * (n - len(out)), 16)
            r = self.radius * np.sqrt(rng.uniform(size=m))
            a = rng.uniform(-np.pi, np.pi, size=m)
            p = c + np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
            p = p[np.linalg.norm(p - e, axis=1) >= self.exclude_radius]
            out = np.vstack([out, p])
        return out[:n]

    def predict(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike,
                distance: npt.ArrayLike | None = None) -> np.ndarray:
        s, _, _, single = check_inputs(start_xy, theta, distance)
        out = self.sample(len(s), np.random.default_rng(self.seed))
        return out[0] if single else out

    def predict_std(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike,
                    distance: npt.ArrayLike | None = None) -> np.ndarray | None:
        return None


@dataclass
class NoMotionBaseline:
    """The object does not move: end = start."""

    name: str = "no-motion"
    uses_distance: bool = False

    def predict(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike,
                distance: npt.ArrayLike | None = None) -> np.ndarray:
        s, _, _, single = check_inputs(start_xy, theta, distance)
        return s[0].copy() if single else s.copy()

    def predict_std(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike,
                    distance: npt.ArrayLike | None = None) -> np.ndarray | None:
        return None


@dataclass
class ExtrapolationBaseline:
    """The study's linear extrapolation: end = start + distance (u = (cos theta, sin theta)); the
    default distance is the study's 10 cm."""

    name: str = "extrapolation"
    uses_distance: bool = True

    def predict(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike,
                distance: npt.ArrayLike | None = None) -> np.ndarray:
        s, t, d, single = check_inputs(start_xy, theta, distance)
        out = s + d[:, None] * push_frame(t)[0]
        return out[0] if single else out

    def predict_std(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike,
                    distance: npt.ArrayLike | None = None) -> np.ndarray | None:
        return None


@dataclass
class MeanTravelBaseline:
    """End = start + ``mean_travel`` [m] along theta.

    With ``per_metre`` set (fitted on pushes of several lengths), the travel is
    ``mean_travel + per_metre * (distance - reference_distance)``.
    """

    mean_travel: float
    per_metre: float | None = None
    reference_distance: float = 0.10
    name: str = "mean-travel"
    uses_distance: bool = False
    extra: dict[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.uses_distance = self.per_metre is not None

    @classmethod
    def fit(cls, start_xy: npt.ArrayLike, theta: npt.ArrayLike, end_xy: npt.ArrayLike,
            distance: npt.ArrayLike | None = None) -> MeanTravelBaseline:
        """Mean displacement along the push of training pushes; if their lengths vary (spread > 1 mm),
        also the slope of travel against push length."""
        s, t, d, _ = check_inputs(start_xy, theta, distance)
        e = np.atleast_2d(np.asarray(end_xy, dtype=float))[:, :2]
        if len(s) == 0:
            raise TrainingError("mean-travel baseline: no training pushes")
        if len(e) != len(s):
            raise InvalidInputError(f"end_xy: expected {len(s)} end points, got {len(e)}")
        along = to_push_frame(s, e, t)[:, 0]
        if np.ptp(d) > 1e-3:
            ref = float(np.mean(d))
            slope, icpt = np.polyfit(d - ref, along, 1)
            return cls(float(icpt), float(slope), ref)
        return cls(float(np.mean(along)), None, float(np.mean(d)))

    def travel(self, distance: np.ndarray) -> np.ndarray:
        """Predicted travel (N,) [m] for push lengths (N,) [m]."""
        if self.per_metre is None:
            return np.full(len(distance), self.mean_travel)
        return self.mean_travel + self.per_metre * (distance - self.reference_distance)

    def predict(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike,
                distance: npt.ArrayLike | None = None) -> np.ndarray:
        s, t, d, single = check_inputs(start_xy, theta, distance)
        out = s + self.travel(d)[:, None] * push_frame(t)[0]
        return out[0] if single else out

    def predict_std(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike,
                    distance: npt.ArrayLike | None = None) -> np.ndarray | None:
        return None


BASELINE_NAMES = ("random", "no-motion", "extrapolation", "mean-travel")

__all__ = [
    "BASELINE_NAMES",
    "ExtrapolationBaseline",
    "MeanTravelBaseline",
    "NoMotionBaseline",
    "RandomBaseline",
]
