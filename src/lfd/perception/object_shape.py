"""An object's size on the table from its segmented points (pure numpy, no MuJoCo).

What the depth cameras can measure of an object without knowing which it is: the extents of its footprint
along the principal axes of its xy points (``length`` >= ``width`` [m]), its height above the table [m] and the
footprint's aspect (length / width). Extents are the 2nd-98th percentile spans of the points projected on each
axis (robust to a few stray points); the height is the 98th percentile of z above ``table_z``. The cameras see the
sides and the top, so a footprint's span is close to the object's own; a ball's is its diameter.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError

#: Fewer points than this give no shape.
MIN_SHAPE_POINTS = 20


@dataclass(frozen=True)
class ObjectShape:
    """The measured size of an object on the table.

    Attributes:
        length: footprint extent along its long axis [m].
        width: footprint extent across it [m] (<= length).
        height: top above the table [m].
    """

    length: float
    width: float
    height: float

    @property
    def footprint(self) -> float:
        """Footprint size: the mean of length and width [m]."""
        return 0.5 * (self.length + self.width)

    @property
    def aspect(self) -> float:
        """Footprint aspect, length / width (>= 1)."""
        return self.length / self.width if self.width > 0 else float("inf")

    def features(self) -> np.ndarray:
        """The shape features (3,) a prior maps through: footprint [m], height [m], aspect."""
        return np.array([self.footprint, self.height, self.aspect])

    def as_dict(self) -> dict[str, float]:
        return {"length_m": self.length, "width_m": self.width, "height_m": self.height,
                "footprint_m": self.footprint, "aspect": self.aspect}


#: Names of :meth:`ObjectShape.features`.
SHAPE_FEATURES = ("footprint_m", "height_m", "aspect")


def measure_shape(points: npt.ArrayLike, *, table_z: float = 0.0) -> ObjectShape:
    """The shape of an object from its segmented points (N, 3) [m, world] (see the module doc).

    Raises:
        InvalidInputError: not an (N, 3) array, or fewer than :data:`MIN_SHAPE_POINTS` finite points.
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise InvalidInputError(f"points: expected shape (N, 3) [m, world], got {p.shape}")
    p = p[np.all(np.isfinite(p), axis=1)]
    if len(p) < MIN_SHAPE_POINTS:
        raise InvalidInputError(f"points: {len(p)} finite points, need {MIN_SHAPE_POINTS} to measure a shape")
    xy = p[:, :2] - p[:, :2].mean(axis=0)
    _, vecs = np.linalg.eigh(xy.T @ xy / len(xy))
    proj = xy @ vecs  # columns: minor axis, major axis
    span = np.percentile(proj, 98.0, axis=0) - np.percentile(proj, 2.0, axis=0)
    height = float(np.percentile(p[:, 2], 98.0) - table_z)
    return ObjectShape(float(max(span)), float(min(span)), height)


def median_shape(shapes: list[ObjectShape]) -> ObjectShape:
    """The element-wise median of several measurements of one object.

    Raises:
        InvalidInputError: no measurements.
    """
    if not shapes:
        raise InvalidInputError("median_shape: no shape measurements")
    a = np.array([[s.length, s.width, s.height] for s in shapes])
    m = np.median(a, axis=0)
    return ObjectShape(float(m[0]), float(m[1]), float(m[2]))


__all__ = ["MIN_SHAPE_POINTS", "SHAPE_FEATURES", "ObjectShape", "measure_shape", "median_shape"]
