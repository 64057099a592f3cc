"""An object's yaw on the table from its segmented points (pure numpy, no MuJoCo).

The yaw is the direction of the principal (long) axis of the points' xy footprint [rad, world frame,
about +z, 0 = world +x]: the eigenvector of the largest eigenvalue of the xy covariance. What the
axis can tell depends on the object's symmetry (:data:`OBJECT_SYMMETRY`):

* ``"pi"`` (brick): a box looks the same turned by pi; yaw wrapped to [-pi/2, pi/2).
* ``"skew"`` (duck): head and tail are told apart by the skew of the points along the axis (the
  third central moment of the projections): the axis is oriented so that the skew is **positive**
  (the long tail of the distribution lies on +axis); yaw in [-pi, pi). This fixes a direction on the
  object, not necessarily its body x-axis: the yaw differs from the simulator's body yaw by a constant.
* ``"round"`` (ball): no yaw; NaN.

A footprint that is not elongated (eigenvalue ratio below ``min_elongation``) or has fewer than
``min_points`` points gives NaN too.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError

#: symmetry of each push-study object's footprint (see the module docstring)
OBJECT_SYMMETRY = {"brick": "pi", "duck": "skew", "ball": "round", "can": "round", "slab": "pi"}
SYMMETRIES = ("pi", "skew", "round")


def symmetry_of(object_name: str) -> str:
    """The footprint symmetry of ``object_name`` (``round`` for an unknown object: no yaw)."""
    return OBJECT_SYMMETRY.get(str(object_name), "round")


def principal_axis(points: npt.ArrayLike) -> tuple[float, float, float]:
    """Direction [rad] of the xy principal axis (in [-pi/2, pi/2)), the eigenvalue ratio
    (major / minor, >= 1) and the skew of the points along the axis (dimensionless).

    Raises:
        InvalidInputError: not an (N, >=2) array.
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] < 2:
        raise InvalidInputError(f"points: expected shape (N, 2) or (N, 3), got {p.shape}")
    xy = p[np.all(np.isfinite(p[:, :2]), axis=1), :2]
    if len(xy) < 3:
        return float("nan"), float("nan"), float("nan")
    c = xy - xy.mean(axis=0)
    w, v = np.linalg.eigh(c.T @ c / len(c))
    a = v[:, 1]
    yaw = float((np.arctan2(a[1], a[0]) + np.pi / 2) % np.pi - np.pi / 2)
    a = np.array([np.cos(yaw), np.sin(yaw)])
    proj = c @ a
    m2 = float(np.mean(proj ** 2))
    skew = float(np.mean(proj ** 3) / m2 ** 1.5) if m2 > 0 else 0.0
    ratio = float(w[1] / w[0]) if w[0] > 0 else float("inf")
    return yaw, ratio, skew


def object_yaw(points: npt.ArrayLike, symmetry: str, *, min_points: int = 20,
               min_elongation: float = 1.2) -> float:
    """The object's yaw [rad, world] from its points (N, 2 or 3) [m, world] under ``symmetry``
    (``pi``: in [-pi/2, pi/2); ``skew``: in [-pi, pi); ``round``: NaN); NaN if too few points or a
    footprint with eigenvalue ratio below ``min_elongation``.

    Raises:
        InvalidInputError: unknown symmetry or malformed points.
    """
    if symmetry not in SYMMETRIES:
        raise InvalidInputError(f"symmetry: {symmetry!r} is not one of {', '.join(SYMMETRIES)}")
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] < 2:
        raise InvalidInputError(f"points: expected shape (N, 2) or (N, 3), got {p.shape}")
    if symmetry == "round" or len(p) < min_points:
        return float("nan")
    yaw, ratio, skew = principal_axis(p)
    if not np.isfinite(yaw) or ratio < min_elongation:
        return float("nan")
    if symmetry == "skew" and skew < 0:
        yaw += np.pi
    return float((yaw + np.pi) % (2 * np.pi) - np.pi) if symmetry == "skew" else yaw


def yaw_resolved(symmetry: str) -> bool:
    """Whether a yaw under ``symmetry`` tells head from tail (a full turn, not modulo pi)."""
    return symmetry == "skew"


__all__ = ["OBJECT_SYMMETRY", "SYMMETRIES", "object_yaw", "principal_axis", "symmetry_of", "yaw_resolved"]
