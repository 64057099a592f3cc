"""The push-effect model interface: where an object ends up after one push.

Every baseline, regressor and the planners meet here. Frames and units: positions are on the table in
the **world** frame [m]; ``theta`` is the push direction about the vertical [rad] (0 = world +x);
``distance`` is the commanded push length [m] (the tool's travel past the object's start centre; the
study's 10 cm; negative: the tool stops that far *before* the centre, so it moves the object by less than
its radius). A model that does not use the push length ignores it.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

#: The study's push length [m].
DEFAULT_PUSH_DISTANCE = 0.10
#: The shortest commanded push [m]: the tool stops 6 cm before the object's centre (it meets an object of
#: radius r at about -r; shorter commands only nudge it). The push line from 10 cm behind stays >= 4 cm.
MIN_PUSH_DISTANCE = -0.06
#: key of a trained model's metadata (``model.extra``) holding the [min, max] push length of its training data [m]
DISTANCE_RANGE_META = "distance_range_m"


@runtime_checkable
class PushEffectModel(Protocol):
    """A forward push model ``(start_xy, theta[, distance]) -> end_xy``.

    Attributes:
        name: short label used in tables and figures (``"linear-phi3"``, ``"extrapolation"``, ...).
        uses_distance: True if the prediction depends on ``distance`` (planners may then vary it).
    """

    name: str
    uses_distance: bool

    def predict(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike,
                distance: npt.ArrayLike | None = None) -> np.ndarray:
        """End positions (N, 2) [m, world] for starts (N, 2) [m, world], directions (N,) [rad] and
        push lengths (N,) [m] (None = :data:`DEFAULT_PUSH_DISTANCE`). A single start (2,) with a scalar
        theta gives (2,)."""
        ...

    def predict_std(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike,
                    distance: npt.ArrayLike | None = None) -> np.ndarray | None:
        """Predictive standard deviation (N, 2) [m] of the end position, or None if the model has none."""
        ...


def trained_distance_range(model: object) -> tuple[float, float] | None:
    """The [min, max] commanded push length [m] of ``model``'s training data, if its metadata records it
    (:data:`DISTANCE_RANGE_META` in ``model.extra``), else None."""
    extra = getattr(model, "extra", None)
    rng = extra.get(DISTANCE_RANGE_META) if isinstance(extra, dict) else None
    if rng is None:
        return None
    lo, hi = (float(v) for v in rng)
    return (lo, hi) if np.isfinite(lo) and np.isfinite(hi) and lo <= hi else None


__all__ = ["DEFAULT_PUSH_DISTANCE", "DISTANCE_RANGE_META", "MIN_PUSH_DISTANCE", "PushEffectModel",
           "trained_distance_range"]
