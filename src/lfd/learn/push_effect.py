"""The push-effect model interface: where an object ends up after one push.

Every baseline, regressor and the planners meet here. Frames and units: positions are on the table in
the **world** frame [m]; ``theta`` is the push direction about the vertical [rad] (0 = world +x);
``distance`` is the commanded push length [m] (the tool's travel past the object's start centre; the
study's 10 cm). A model that does not use the push length ignores it.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

#: The study's push length [m].
DEFAULT_PUSH_DISTANCE = 0.10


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


__all__ = ["DEFAULT_PUSH_DISTANCE", "PushEffectModel"]
