"""Obstacles found by the depth cameras: static geometry on the table that is not the object.

From the merged, pass-through cloud of the four cameras (:meth:`~lfd.perception.pointcloud.VisionSystem.capture`,
world frame [m]):

1. keep the points more than ``min_height`` above the table (the table itself, and the depth noise on it, go);
2. drop the points the object's colour filter passes, and every point within ``object_radius + margin`` of
   the object's position by vision (its edges and any part of another colour);
3. rasterise the rest on a ``cell_m`` grid, join touching cells (8-connected) into clusters and drop those
   with fewer than ``min_points`` points (stray points);
4. each cluster's footprint is its minimum-area oriented rectangle (over the directions of its convex hull's
   edges), of the robust extent of its points (the ``1``st..``99``th percentile along each side), with its
   top (98th percentile of z).

Nothing here knows where an obstacle is: the footprints come from the cloud alone. They include anything
fixed on the table that is not the object (parked objects, the frame's pillars in the corners).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.ndimage import label
from scipy.spatial import ConvexHull, QhullError

from lfd.perception.color_filter import RGBThreshold
from lfd.perception.pointcloud import PointCloud
from lfd.plan.obstacle_clearance import Footprint


@dataclass(frozen=True)
class ObstacleSensing:
    """Settings of :func:`find_obstacles`. Lengths [m].

    Attributes:
        min_height: points below this above the table are the table.
        cell_m: grid step of the clustering.
        min_points: smaller clusters are stray points.
        margin: points within the object's radius plus this of its position are the object.
        percentile: the footprint's sides are at this percentile and 100 minus it of the points.
    """

    min_height: float = 0.015
    cell_m: float = 0.01
    min_points: int = 30
    margin: float = 0.03
    percentile: float = 1.0


def min_area_rectangle(points_xy: npt.ArrayLike, percentile: float = 1.0) -> Footprint:
    """The minimum-area oriented rectangle (a :class:`Footprint`) of the points (N, 2) [m]: tried along the
    direction of every edge of their convex hull, its sides at the ``percentile`` and ``100 - percentile``
    of the points along each axis (robust to stray points)."""
    p = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    try:
        hull = p[ConvexHull(p).vertices]
        e = np.diff(np.vstack([hull, hull[:1]]), axis=0)
        angles = np.unique(np.mod(np.arctan2(e[:, 1], e[:, 0]), np.pi / 2))
    except (QhullError, ValueError):  # collinear or too few points: axis-aligned
        angles = np.array([0.0])
    best: tuple[float, float, np.ndarray, np.ndarray] | None = None
    for a in angles:
        c, s = np.cos(a), np.sin(a)
        local = np.column_stack([c * p[:, 0] + s * p[:, 1], -s * p[:, 0] + c * p[:, 1]])
        lo = np.percentile(local, percentile, axis=0)
        hi = np.percentile(local, 100.0 - percentile, axis=0)
        area = float(np.prod(hi - lo))
        if best is None or area < best[0]:
            best = (area, float(a), lo, hi)
    assert best is not None
    _, a, lo, hi = best
    mid = (lo + hi) / 2.0
    c, s = np.cos(a), np.sin(a)
    centre = (float(c * mid[0] - s * mid[1]), float(s * mid[0] + c * mid[1]))
    half = (float((hi[0] - lo[0]) / 2.0), float((hi[1] - lo[1]) / 2.0))
    return Footprint(centre, half, a)


def find_obstacles(cloud: PointCloud, *, table_z: float, object_threshold: RGBThreshold,
                   object_xy: npt.ArrayLike | None, object_radius: float,
                   settings: ObstacleSensing | None = None) -> tuple[Footprint, ...]:
    """The obstacles' footprints [m, world] in a pass-through ``cloud`` (see the module doc). ``object_xy``:
    the object's position by vision (None: not seen, only its colour is removed)."""
    st = settings or ObstacleSensing()
    pts = cloud.points.astype(float)
    keep = pts[:, 2] > table_z + st.min_height
    keep &= ~object_threshold.mask(cloud.colors)
    if object_xy is not None:
        o = np.asarray(object_xy, dtype=float).reshape(-1)[:2]
        if np.all(np.isfinite(o)):
            keep &= np.linalg.norm(pts[:, :2] - o, axis=1) > object_radius + st.margin
    p = pts[keep]
    if len(p) < st.min_points:
        return ()
    ij = np.floor(p[:, :2] / st.cell_m).astype(np.int64)
    lo = ij.min(axis=0)
    ij -= lo
    grid = np.zeros(tuple(ij.max(axis=0) + 1), dtype=bool)
    grid[ij[:, 0], ij[:, 1]] = True
    labels, n = label(grid, structure=np.ones((3, 3), dtype=int))
    of_point = labels[ij[:, 0], ij[:, 1]]
    out = []
    for k in range(1, n + 1):
        q = p[of_point == k]
        if len(q) < st.min_points:
            continue
        f = min_area_rectangle(q[:, :2], st.percentile)
        top = float(np.percentile(q[:, 2], 98.0)) - table_z
        out.append(Footprint(f.centre, f.half, f.yaw, top))
    return tuple(sorted(out, key=lambda f: (f.centre[0], f.centre[1])))


__all__ = ["ObstacleSensing", "find_obstacles", "min_area_rectangle"]
