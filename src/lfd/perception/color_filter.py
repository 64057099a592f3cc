"""Per-object RGB pass-through filters (the UR-10 study's hand-tuned thresholds, its figure 9).

A threshold keeps a point when every channel lies strictly inside its open interval
``(low, high)``; ``None`` means unbounded on that side. Colours are 8-bit RGB (0..255).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError

Bound = tuple[float | None, float | None]


@dataclass(frozen=True)
class RGBThreshold:
    """Open intervals on the red, green and blue channels [0..255]."""

    red: Bound = (None, None)
    green: Bound = (None, None)
    blue: Bound = (None, None)

    def mask(self, colors: npt.ArrayLike) -> np.ndarray:
        """Boolean mask (N,) of the colours (N, 3) uint8/float that pass all three bounds."""
        c = np.asarray(colors)
        if c.ndim != 2 or c.shape[1] != 3:
            raise InvalidInputError(f"colors: expected shape (*, 3), got {c.shape}")
        c = c.astype(np.int16, copy=False)
        keep = np.ones(c.shape[0], dtype=bool)
        for ch, (lo, hi) in enumerate((self.red, self.green, self.blue)):
            if lo is not None:
                keep &= c[:, ch] > lo
            if hi is not None:
                keep &= c[:, ch] < hi
        return keep

    def describe(self) -> str:
        """Human-readable form, e.g. ``R > 60, G < 75, B < 20``."""
        parts = []
        for label, (lo, hi) in zip("RGB", (self.red, self.green, self.blue), strict=True):
            if lo is not None:
                parts.append(f"{label} > {lo:g}")
            if hi is not None:
                parts.append(f"{label} < {hi:g}")
        return ", ".join(parts) or "any colour"


#: The study's thresholds: red ball, blue duck, yellow lego block ("brick"); and those of the two new objects.
STUDY_THRESHOLDS: dict[str, RGBThreshold] = {
    "ball": RGBThreshold(red=(60, None), green=(None, 75), blue=(None, 20)),
    "duck": RGBThreshold(red=(None, 75), green=(None, 75), blue=(75, None)),
    "brick": RGBThreshold(red=(100, None), green=(100, None), blue=(None, 75)),
    # not in the study: the green can and the cyan slab
    "can": RGBThreshold(red=(None, 80), green=(90, None), blue=(None, 100)),
    "slab": RGBThreshold(red=(None, 60), green=(90, None), blue=(120, None)),
}


def threshold_for(name: str) -> RGBThreshold:
    """The study's threshold for an object name; raises naming the known objects."""
    try:
        return STUDY_THRESHOLDS[name]
    except KeyError:
        raise InvalidInputError(
            f"no colour threshold for object '{name}'. Known objects: {sorted(STUDY_THRESHOLDS)}") from None


__all__ = ["STUDY_THRESHOLDS", "RGBThreshold", "threshold_for"]
