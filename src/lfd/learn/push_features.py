"""Push features the cameras can see: computed from the object's segmented points before the push (pure numpy).

The points are the vision's own (``object_start/points`` of a push dataset: the object's filtered depth points
[m, world]); the push is the commanded one, a straight line along ``theta`` through the vision centre. In the
push frame (``+x`` along the push, ``+y`` to its left, origin at the vision centre) the features are:

* ``yaw``: the push direction relative to the object's vision yaw, ``phi = theta - yaw``, as ``cos 2phi, sin
  2phi`` (the brick's pi symmetry; zeros where the yaw is unknown);
* ``contact``: where the push line meets the sensed outline: ``depth``, how far behind the centre the first
  points inside the pusher's strip (``|y| <= half_width``) lie (the 2nd percentile of their ``x``, so one noisy
  point does not decide) [m]; and ``side``, the mean ``y`` of the strip's points within 5 mm of that first
  touch [m] (the side of the push line the tool meets first: what turns the object);
* ``face``: the slope of the sensed back outline across the strip, ``tan`` of the angle between the contact
  face and the pusher's face (a least-squares line through the rearmost point of each of 8 bins in ``y``
  across ``|y| <= 2 cm``) [dimensionless];
* ``footprint``: the sensed extent along and across the push (2nd to 98th percentile of ``x`` and ``y``) [m];
* ``length``: the commanded push length [m] (constant in a fixed-length dataset, so it adds nothing there).

A push whose points are missing or too few (< 20) gets NaN features; :func:`fill_missing` replaces them by the
training means.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError

#: the feature groups and their columns
FEATURE_GROUPS: dict[str, tuple[str, ...]] = {
    "yaw": ("cos 2phi", "sin 2phi"),
    "contact": ("contact depth", "contact side"),
    "face": ("face slope",),
    "footprint": ("extent along", "extent across"),
    "length": ("push length",),
}
#: how far across the push line the pusher's face reaches [m] (the finger pads: 2.2 cm wide)
PUSHER_HALF_WIDTH = 0.011
_MIN_POINTS = 20


def to_push_frame_points(points: npt.ArrayLike, centre: npt.ArrayLike, theta: float) -> np.ndarray:
    """Points (M, 2) in the push frame [m] from points (M, >= 2) [m, world], the push through ``centre`` (2,)
    along ``theta`` [rad]."""
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] < 2:
        raise InvalidInputError(f"points: expected shape (M, 2) or (M, 3), got {p.shape}")
    d = p[:, :2] - np.asarray(centre, dtype=float)[:2]
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([d[:, 0] * c + d[:, 1] * s, -d[:, 0] * s + d[:, 1] * c], axis=1)


def camera_features(points: npt.ArrayLike | None, centre: npt.ArrayLike, theta: float, distance: float,
                    yaw: float = float("nan"), *, half_width: float = PUSHER_HALF_WIDTH) -> dict[str, float]:
    """Every column of :data:`FEATURE_GROUPS` for one push (module docstring): NaN where the points cannot
    tell (the yaw columns are 0 for an unknown yaw)."""
    phi = theta - yaw
    out = {"cos 2phi": float(np.cos(2 * phi)) if np.isfinite(phi) else 0.0,
           "sin 2phi": float(np.sin(2 * phi)) if np.isfinite(phi) else 0.0,
           "push length": float(distance)}
    nan = float("nan")
    out.update({"contact depth": nan, "contact side": nan, "face slope": nan, "extent along": nan,
                "extent across": nan})
    if points is None or len(np.asarray(points)) < _MIN_POINTS:
        return out
    q = to_push_frame_points(points, centre, theta)
    q = q[np.all(np.isfinite(q), axis=1)]
    if len(q) < _MIN_POINTS:
        return out
    lo, hi = np.percentile(q, [2, 98], axis=0)
    out["extent along"], out["extent across"] = float(hi[0] - lo[0]), float(hi[1] - lo[1])
    strip = q[np.abs(q[:, 1]) <= half_width]
    if len(strip) >= 3:
        first = float(np.percentile(strip[:, 0], 2))
        out["contact depth"] = -first
        near = strip[strip[:, 0] <= first + 0.005]
        out["contact side"] = float(np.mean(near[:, 1])) if len(near) else nan
    edges = np.linspace(-0.02, 0.02, 9)
    ys, xs = [], []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        sel = q[(q[:, 1] >= a) & (q[:, 1] < b)]
        if len(sel):
            ys.append(0.5 * (a + b))
            xs.append(float(sel[:, 0].min()))
    if len(ys) >= 3:
        out["face slope"] = float(np.polyfit(ys, xs, 1)[0])
    return out


def feature_matrix(rows: list[dict[str, float]], groups: tuple[str, ...]) -> np.ndarray:
    """(N, D) columns of the ``groups`` (names of :data:`FEATURE_GROUPS`) from per-push feature dicts."""
    cols = []
    for g in groups:
        if g not in FEATURE_GROUPS:
            raise InvalidInputError(f"feature group {g!r}; available: {', '.join(FEATURE_GROUPS)}")
        cols += list(FEATURE_GROUPS[g])
    return np.array([[r[c] for c in cols] for r in rows], dtype=float).reshape(len(rows), len(cols))


def fill_missing(train: np.ndarray, test: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Copies of ``train`` and ``test`` (N, D) with NaN replaced by the training column means (0 if a whole
    column is NaN)."""
    mean = np.zeros(train.shape[1])
    for j in range(train.shape[1]):
        ok = np.isfinite(train[:, j])
        mean[j] = float(np.mean(train[ok, j])) if np.any(ok) else 0.0
    return (np.where(np.isnan(train), mean, train), np.where(np.isnan(test), mean, test))


__all__ = ["FEATURE_GROUPS", "PUSHER_HALF_WIDTH", "camera_features", "feature_matrix", "fill_missing",
           "to_push_frame_points"]
