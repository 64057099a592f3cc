"""Keeping pushes clear of obstacles on the table (pure numpy, no MuJoCo).

An obstacle is a :class:`Footprint`: an oriented rectangle on the table [m, world] (centre, half sides, yaw).
:func:`footprint_distance` is the exact distance of points to the nearest footprint (0 inside),
:func:`segment_clearance` the smallest such distance along straight segments (sampled every ``step``).

:func:`obstacle_feasibility` wraps a planner's :data:`~lfd.plan.push_graph.Feasibility`: a push is allowed if

- the object's predicted path, the segment from its start to the model's predicted end, keeps
  ``object_radius + clearance + spread_k * spread`` from every footprint, where ``spread`` is the model's
  predictive standard deviation of that push's end (the larger of its two axes; 0 for a model without one).
  A start already closer than that (a push landed near an obstacle) may only be left by a push that gets no
  closer than the start already is;
- the tool's line, from the pre-push pose ``approach_offset`` behind the object to ``distance`` past its
  centre, extended back by ``tool_behind`` (the gripper's body behind the tool point, low enough to hit an
  obstacle), keeps ``tool_radius + tool_clearance`` from every footprint (the tool descends vertically at the
  pre-push pose and retreats straight up, so this line is all of its path near the table);
- with ``end_room``, the predicted end keeps that much from every footprint (room for the gripper's next
  push), unless it is at the goal or the start is already closer (then no closer than the start).

:func:`goal_clearance_reason` names why a goal is refused: inside an obstacle or too close to one for the
object to rest there.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from lfd.learn.push_effect import PushEffectModel
from lfd.plan.push_graph import Feasibility


@dataclass(frozen=True)
class Footprint:
    """An obstacle's footprint on the table: an oriented rectangle.

    Attributes:
        centre: (x, y) [m, world].
        half: half side lengths (along its own x, along its own y) [m].
        yaw: rotation of its own x axis from the world x axis [rad].
        top: the height of its top above the table [m] (NaN if unknown).
    """

    centre: tuple[float, float]
    half: tuple[float, float]
    yaw: float
    top: float = float("nan")

    def corners(self) -> np.ndarray:
        """The four corners (4, 2) [m, world], counter-clockwise."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        hx, hy = self.half
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        return local @ np.array([[c, s], [-s, c]]) + np.asarray(self.centre)

    def as_dict(self) -> dict[str, object]:
        return {"centre": [float(v) for v in self.centre], "half": [float(v) for v in self.half],
                "yaw": float(self.yaw), "top": float(self.top)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Footprint:
        """The footprint of :meth:`as_dict` (as a trial's ``obstacles_sensed`` stores it)."""
        c, h = d["centre"], d["half"]
        return cls((float(c[0]), float(c[1])), (float(h[0]), float(h[1])), float(d["yaw"]),
                   float(d.get("top", float("nan"))))


def footprint_distance(points_xy: npt.ArrayLike, footprints: Sequence[Footprint]) -> np.ndarray:
    """Distance (N,) [m] of each point (N, 2) [m, world] to the nearest footprint (0 inside one; inf if
    there are none)."""
    p = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    out = np.full(len(p), np.inf)
    for f in footprints:
        c, s = np.cos(f.yaw), np.sin(f.yaw)
        d = p - np.asarray(f.centre)
        local = np.abs(np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]]))
        gap = np.maximum(local - np.asarray(f.half), 0.0)
        out = np.minimum(out, np.hypot(gap[:, 0], gap[:, 1]))
    return out


def segment_clearance(a_xy: npt.ArrayLike, b_xy: npt.ArrayLike, footprints: Sequence[Footprint], *,
                      step: float = 0.005) -> np.ndarray:
    """Smallest distance (N,) [m] to the footprints along each segment from ``a_xy`` (N, 2) to ``b_xy``
    (N, 2) [m, world], sampled every ``step`` [m] or finer (both ends included)."""
    a = np.asarray(a_xy, dtype=float).reshape(-1, 2)
    b = np.asarray(b_xy, dtype=float).reshape(-1, 2)
    if not footprints or len(a) == 0:
        return np.full(len(a), np.inf)
    length = float(np.max(np.linalg.norm(b - a, axis=1), initial=0.0))
    n = max(2, int(np.ceil(length / step)) + 1)
    t = np.linspace(0.0, 1.0, n)
    pts = a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]
    return footprint_distance(pts.reshape(-1, 2), footprints).reshape(len(a), n).min(axis=1)


@dataclass(frozen=True)
class ClearanceSettings:
    """How far pushes keep from obstacles [m].

    Attributes:
        object_radius: the object's footprint radius.
        clearance: the free band beyond the object's own extent.
        spread_k: the band grows by this many predictive standard deviations of the push's end.
        tool_radius: half the width of the gripper seen from above, across the push.
        approach_offset: the pre-push pose's distance behind the object's centre.
        tool_behind: how far the gripper's body reaches behind the tool point, below the obstacles' tops.
        tool_clearance: the free band beyond the gripper's extent (its path is commanded, not predicted).
        end_room: a push's predicted end keeps this much from every footprint (0: no such test), so that the
            gripper has room to push the object on from there, unless the end is within ``goal_tolerance``
            of ``goal`` (where the object stays).
        goal: the goal (x, y) [m, world] for ``end_room`` (None: every end keeps it).
        goal_tolerance: [m].
    """

    object_radius: float
    clearance: float = 0.02
    spread_k: float = 1.0
    tool_radius: float = 0.06
    approach_offset: float = 0.10
    tool_behind: float = 0.06
    tool_clearance: float = 0.015
    end_room: float = 0.0
    goal: tuple[float, float] | None = None
    goal_tolerance: float = 0.03

    @property
    def object_band(self) -> float:
        """The band without the spread [m]: what a goal must keep from every obstacle."""
        return self.object_radius + self.clearance


def push_spread(model: PushEffectModel, start_xy: np.ndarray, theta: np.ndarray, distance: np.ndarray) -> np.ndarray:
    """The larger axis (N,) [m] of the model's predictive standard deviation of each push's end (0 if none)."""
    std = model.predict_std(start_xy, theta, distance if model.uses_distance else None)
    if std is None:
        return np.zeros(len(start_xy))
    return np.asarray(std, dtype=float).reshape(len(start_xy), -1).max(axis=1)


def tool_line_clear(start_xy: npt.ArrayLike, theta: npt.ArrayLike, distance: npt.ArrayLike,
                    footprints: Sequence[Footprint], settings: ClearanceSettings) -> np.ndarray:
    """Whether each push's tool line keeps ``tool_radius + tool_clearance`` from every footprint (N,) bool: the
    line from ``approach_offset + tool_behind`` behind the start (N, 2) [m, world] to ``distance`` (N,) [m]
    past it along ``theta`` (N,) [rad] (see the module doc). The object's path is not tested."""
    s = np.atleast_2d(np.asarray(start_xy, dtype=float))[:, :2]
    th = np.broadcast_to(np.asarray(theta, dtype=float), (len(s),))
    d = np.broadcast_to(np.asarray(distance, dtype=float), (len(s),))
    st = settings
    u = np.column_stack([np.cos(th), np.sin(th)])
    back = st.approach_offset + st.tool_behind
    return np.asarray(segment_clearance(s - back * u, s + d[:, None] * u, tuple(footprints))
                      >= st.tool_radius + st.tool_clearance)


def obstacle_feasibility(base: Feasibility, model: PushEffectModel, footprints: Sequence[Footprint],
                         settings: ClearanceSettings) -> Feasibility:
    """``base``, and every push keeps the object's swept band and the tool's line clear of ``footprints``
    (see the module doc). With no footprints this is ``base``."""
    fps = tuple(footprints)
    if not fps:
        return base
    st = settings

    def feasible(start_xy: np.ndarray, theta: np.ndarray, distance: np.ndarray) -> np.ndarray:
        s = np.atleast_2d(np.asarray(start_xy, dtype=float))[:, :2]
        th = np.broadcast_to(np.asarray(theta, dtype=float), (len(s),))
        d = np.broadcast_to(np.asarray(distance, dtype=float), (len(s),))
        if len(s) == 0:
            return np.zeros(0, dtype=bool)
        # the obstacles first: cheaper than most bases (the kinematic screen), which then see fewer pushes
        ok = tool_line_clear(s, th, d, fps, st)
        if ok.any():
            idx = np.flatnonzero(ok)
            si, ti, di = s[idx], th[idx], d[idx]
            end = np.asarray(model.predict(si, ti, di if model.uses_distance else None), dtype=float).reshape(-1, 2)
            need = st.object_band + st.spread_k * push_spread(model, si, ti, di)
            here = footprint_distance(si, fps)
            ok[idx] = segment_clearance(si, end, fps) >= np.minimum(need, here - 1e-3)
            if st.end_room > 0:
                room = footprint_distance(end, fps) >= np.minimum(st.end_room, here - 1e-3)
                if st.goal is not None:
                    room |= np.linalg.norm(end - np.asarray(st.goal), axis=1) <= st.goal_tolerance
                ok[idx] &= room
        if ok.any():
            ok[ok] = np.asarray(base(s[ok], th[ok], d[ok]), dtype=bool)
        return ok
    return feasible


def goal_clearance_reason(goal_xy: npt.ArrayLike, footprints: Sequence[Footprint], band: float) -> str:
    """Why ``goal_xy`` (2,) [m, world] cannot be a goal with these obstacles (``""`` if it can): inside
    one, or nearer than ``band`` [m] (the object's radius plus the clearance) to one."""
    if not footprints:
        return ""
    g = np.asarray(goal_xy, dtype=float).reshape(1, 2)
    dist = footprint_distance(g, footprints)[0]
    near = min(footprints, key=lambda f: float(footprint_distance(g, [f])[0]))
    at = f"({near.centre[0]:.3f}, {near.centre[1]:.3f})"
    if dist <= 0.0:
        return f"the goal is inside the obstacle sensed at {at}"
    if dist < band:
        return (f"the goal is {dist * 100:.1f} cm from the obstacle sensed at {at}; the object needs "
                f"{band * 100:.1f} cm (its radius plus the clearance)")
    return ""


def shortest_free_path(start_xy: npt.ArrayLike, goal_xy: npt.ArrayLike, footprints: Sequence[Footprint],
                       band: float, free: Callable[[np.ndarray], np.ndarray], *, step: float = 0.01,
                       half_extent: float = 0.65) -> float:
    """Length [m] of the shortest path of the object's centre from ``start_xy`` to ``goal_xy`` (2,) [m, world]
    that keeps ``band`` [m] from every footprint and where ``free`` (points (N, 2) -> bool (N,)) holds: Dijkstra
    over a 16-connected grid (within 3 % of the true length) of ``step`` [m] covering
    +-``half_extent`` (inf if there is none). The start's and goal's own cells count as free."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    g = np.arange(-half_extent, half_extent + 1e-9, step)
    n = len(g)
    xx, yy = np.meshgrid(g, g, indexing="ij")
    pts = np.column_stack([xx.ravel(), yy.ravel()])
    ok = (footprint_distance(pts, footprints) >= band) & np.asarray(free(pts), dtype=bool)

    def index(p: np.ndarray) -> int:
        i, j = (int(np.clip(round((v + half_extent) / step), 0, n - 1)) for v in p)
        return i * n + j

    a = np.asarray(start_xy, dtype=float).reshape(2)
    b = np.asarray(goal_xy, dtype=float).reshape(2)
    ia, ib = index(a), index(b)
    ok[[ia, ib]] = True
    grid = ok.reshape(n, n)
    rows, cols, w = [], [], []
    for di, dj in ((0, 1), (1, 0), (1, 1), (1, -1), (1, 2), (2, 1), (2, -1), (1, -2)):
        src = grid[max(0, -di):n - max(0, di), max(0, -dj):n - max(0, dj)]
        dst = grid[max(0, di):n - max(0, -di) or None, max(0, dj):n - max(0, -dj) or None]
        both = src & dst
        i, j = np.nonzero(both)
        i0, j0 = i + max(0, -di), j + max(0, -dj)
        rows.append(i0 * n + j0)
        cols.append((i0 + di) * n + (j0 + dj))
        w.append(np.full(len(i), step * np.hypot(di, dj)))
    r, c, ww = np.concatenate(rows), np.concatenate(cols), np.concatenate(w)
    graph = coo_matrix((ww, (r, c)), shape=(n * n, n * n)).tocsr()
    dist = dijkstra(graph, directed=False, indices=ia)
    d = float(dist[ib])
    if not np.isfinite(d):
        return float("inf")
    # the grid path runs between cell centres: add the ends' offsets from their cells
    return d + float(np.linalg.norm(a - pts[ia]) + np.linalg.norm(b - pts[ib]))


__all__ = [
    "ClearanceSettings",
    "Footprint",
    "footprint_distance",
    "goal_clearance_reason",
    "obstacle_feasibility",
    "push_spread",
    "segment_clearance",
    "shortest_free_path",
    "tool_line_clear",
]
