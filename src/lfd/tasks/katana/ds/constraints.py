"""Where the DS reference may go: convex constraints that keep a stable DS convergent.

The DS reference is projected, every control step, onto convex sets that hold the target (see
:class:`ReferenceProjection`): a floor above the table, the largest-margin half-space separating the
motion from a keep-out region (:func:`katana_keep_out`: the Katana's top-down reach hole and the
pedestal grown by the gripper) and the outer reach limit (:class:`ReachLimit`). Projecting onto a convex
set holding the target never moves the reference away from it, so the DS still converges.

Frames: the arm's base frame (that of the demonstrations) [m]; yaws [rad, world].
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt

from lfd.robots.ik import top_down_rotation
from lfd.robots.spec import ArmSpec
from lfd.sim.base_frame import base2world
from lfd.sim.cell import Cell
from lfd.validation import check_array


@dataclass(frozen=True)
class ReachLimit:
    """The convex solid of revolution about the base z axis the arm can reach: the points whose
    distance ``r`` from the axis and height ``z`` [m, base frame] satisfy ``normals @ (r, z) >= offsets``
    (a convex polygon of the meridian plane, e.g. ``r <= r_max(z)`` with a concave ``r_max``)."""

    normals: np.ndarray
    offsets: np.ndarray

    def contains(self, x: np.ndarray, tol: float = 1e-9) -> bool:
        rz = np.array([np.hypot(x[0], x[1]), x[2]])
        return bool(np.all(self.normals @ rz >= self.offsets - tol))

    def project(self, x: np.ndarray) -> np.ndarray:
        """Euclidean projection of ``x`` (3,) onto the solid (it stays in the meridian half-plane of ``x``)."""
        r = float(np.hypot(x[0], x[1]))
        rz = project_halfspaces(np.array([r, x[2]]), self.normals, self.offsets)
        u = x[:2] / r if r > 1e-12 else np.array([1.0, 0.0])
        return np.array([*(max(rz[0], 0.0) * u), rz[1]])


@dataclass(frozen=True)
class KeepOut:
    """Where the DS reference must not go: a region given by sample points whose convex hull covers it
    (e.g. near the base), and optionally the outer reach limit.

    Attributes:
        points: (N, 3) [m, base frame]; the region is (at most) their convex hull.
        description: what the points stand for (for metrics and messages).
        reach: the reference must also stay inside this convex solid (None: no outer limit).
    """

    points: np.ndarray
    description: str = ""
    reach: ReachLimit | None = None


@dataclass(frozen=True)
class HalfSpace:
    """``{x : normal . x >= offset}`` [m, base frame]; ``margin``: distance of the start and the target
    from its boundary plane when it was built [m] (the keep-out lies on the other side, as far away)."""

    normal: np.ndarray
    offset: float
    margin: float


def separating_halfspace(points: npt.ArrayLike, a: npt.ArrayLike, b: npt.ArrayLike,
                         min_margin: float = 0.0) -> HalfSpace | None:
    """The half-space holding ``a`` and ``b`` (3,) [m] with all ``points`` (N, 3) on the other side, with
    the largest margin (linear programme, normal bounded in the max-norm, then normalised); None if the
    segment ``[a, b]`` meets the points' convex hull or the margin is below ``min_margin`` [m]."""
    from scipy.optimize import linprog

    pts = check_array(points, "points", (None, 3))
    pa, pb = check_array(a, "a", (3,)), check_array(b, "b", (3,))
    # variables (n (3), c, m): maximise m s.t. n.p <= c, n.a >= c + m, n.b >= c + m, |n_i| <= 1
    a_ub = np.vstack([np.hstack([pts, -np.ones((len(pts), 1)), np.zeros((len(pts), 1))]),
                      [[*(-pa), 1.0, 1.0]], [[*(-pb), 1.0, 1.0]]])
    res = linprog([0, 0, 0, 0, -1.0], A_ub=a_ub, b_ub=np.zeros(len(a_ub)),
                  bounds=[(-1, 1)] * 3 + [(None, None), (None, 1.0)], method="highs")
    if res.status != 0 or res.x[4] <= 0:
        return None
    n, c, m = res.x[:3], float(res.x[3]), float(res.x[4])
    scale = float(np.linalg.norm(n))
    if m / scale < min_margin:
        return None
    return HalfSpace(n / scale, c / scale, m / scale)


def project_halfspaces(x: np.ndarray, normals: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Euclidean projection of ``x`` (d,) onto the (non-empty) polyhedron ``{y : normals @ y >= offsets}``,
    exact: the closest feasible point over every active set of at most d constraints (for a few
    constraints in 2-D or 3-D)."""
    if np.all(normals @ x >= offsets - 1e-12):
        return x
    from itertools import combinations

    best, best_d = x, np.inf
    for k in range(1, min(len(x), len(offsets)) + 1):
        for idx in combinations(range(len(offsets)), k):
            a, b = normals[list(idx)], offsets[list(idx)]
            try:
                lam = np.linalg.solve(a @ a.T, b - a @ x)
            except np.linalg.LinAlgError:
                continue
            if np.any(lam < -1e-12):
                continue
            y = x + a.T @ lam
            if np.all(normals @ y >= offsets - 1e-9) and (d := float(np.linalg.norm(y - x))) < best_d:
                best, best_d = y, d
    return best


class ReferenceProjection:
    """Keeps the DS reference in **convex** sets that contain the target: the half-space above
    ``min(floor_z, target z)`` and, with a ``keep_out`` region, the largest-margin half-space holding
    the reference and the target with the keep-out region on the other side (rebuilt when the target
    moves), and the keep-out's outer reach limit (if it holds the target). Projecting onto a convex
    set that contains the target never increases the distance to the target, and neither does a
    sequence of such projections (the half-spaces exactly, then the reach solid, a few rounds), so
    SEDS's Lyapunov function |x - target|^2 still decreases and the DS still converges.
    """

    rounds = 4

    def __init__(self, floor_z: float | None = None, keep_out: KeepOut | None = None) -> None:
        self.floor_z = floor_z
        self.keep_out = keep_out
        self.normals = np.zeros((0, 3))
        self.offsets = np.zeros(0)
        self.halfspaces: list[HalfSpace | None] = []

    def retarget(self, x: np.ndarray, target: np.ndarray) -> None:
        """Build the constraints for a motion from ``x`` to ``target`` (3,) [m, base frame]."""
        normals: list[Any] = []
        offsets: list[float] = []
        if self.floor_z is not None:
            normals.append([0.0, 0.0, 1.0])
            offsets.append(min(float(self.floor_z), float(target[2])))
        if self.keep_out is not None:
            hs = separating_halfspace(self.keep_out.points, x, target)
            self.halfspaces.append(hs)
            if hs is not None:
                normals.append(hs.normal)
                offsets.append(hs.offset)
        self.normals = np.asarray(normals, dtype=float).reshape(-1, 3)
        self.offsets = np.asarray(offsets, dtype=float)
        reach = None if self.keep_out is None else self.keep_out.reach
        self.reach = reach if reach is not None and reach.contains(target) else None
        self.reach_skipped = reach is not None and self.reach is None

    def __call__(self, x: np.ndarray) -> np.ndarray:
        if len(self.offsets):
            x = project_halfspaces(x, self.normals, self.offsets)
        if self.reach is None:
            return x
        for _ in range(self.rounds):
            if self.reach.contains(x):
                break
            x = project_halfspaces(self.reach.project(x), self.normals, self.offsets)
        return x

    def info(self) -> dict[str, Any]:
        """What was built, for the run's metrics."""
        out: dict[str, Any] = {"floor_z": self.floor_z}
        if self.keep_out is not None:
            out["keep_out"] = self.keep_out.description
            out["keep_out_halfspaces"] = [None if h is None else {"normal": h.normal, "offset": h.offset,
                                                                   "margin_m": h.margin}
                                          for h in self.halfspaces]
            out["reach_limit"] = self.keep_out.reach is not None and not self.reach_skipped
        return out


@lru_cache(maxsize=1)
def katana_reach_table(dz: float = 0.005, dr: float = 0.0025) -> tuple[tuple[float, float, float], ...]:
    """The Katana's top-down reach table: ``(z, r_min, r_max)`` [m, base frame] per height ``z`` from the
    closed-form top-down IK (:func:`~lfd.robots.katana.top_down_candidates`, reaching forward, any yaw);
    heights with no top-down pose are left out."""
    from lfd.robots.katana import top_down_candidates

    rows = []
    for z in np.arange(-0.2, 0.3 + 1e-9, dz):
        ok = [r for r in np.arange(0.0, 0.4, dr)
              if any(abs(q[0]) < np.pi / 2 for q in top_down_candidates(np.array([r, 0.0, z]), 0.0, symmetric=True))]
        if ok:
            rows.append((float(z), float(min(ok)), float(max(ok))))
    return tuple(rows)


def katana_keep_out(cell: Cell, spec: ArmSpec, yaw: float, *, clearance: float = 0.01,
                    reach_clearance: float = 0.005, table_z_world: float = 0.0) -> KeepOut:
    """Where the Katana's tool point must not go with the gripper pointing down at world ``yaw`` [rad]:

    - the inner hole of the top-down reach table (:func:`katana_reach_table`) grown by
      ``reach_clearance`` [m], above the table top (the arm cannot point the gripper down there);
    - around every obstacle body of ``spec`` that stands above the table top (the pedestal; the table
      itself is kept off by the floor): the tool positions where the gripper (its collision geoms, at
      the current finger opening, turned to ``yaw``) would come within ``clearance`` [m] of it.

    Returns sample points in the base frame (their convex hull covers the region).
    """
    m, d = cell.model, cell.data
    mujoco.mj_kinematics(m, d)
    b_pos, b_rot = base2world(cell, spec.base_body)
    table_z = to_base_z(cell, spec, table_z_world)
    rows = [r for r in katana_reach_table() if r[0] >= table_z - 1e-9]
    az = np.linspace(-np.pi, np.pi, 24, endpoint=False)
    ring = np.column_stack([np.cos(az), np.sin(az)])
    pts = [np.column_stack([(r0 + reach_clearance) * ring, np.full(len(az), z)]) for z, r0, _ in rows if r0 > 0]

    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, spec.tool_site)
    tool_body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.site_bodyid[site]))
    tool2world_rot = d.site_xmat[site].reshape(3, 3)
    down2base = b_rot.T @ top_down_rotation(yaw)
    gripper = [g for g in cell.body_geoms([tool_body]) if m.geom_contype[g] or m.geom_conaffinity[g]]
    # gripper corners relative to the tool point, in the base frame, with the tool pointing down at yaw
    offsets = np.vstack([((cell.geom_box_corners(g) - d.site_xpos[site]) @ tool2world_rot) @ down2base.T
                         for g in gripper])
    obstacles = cell.body_geoms(list(spec.obstacle_bodies), subtree=False) if spec.obstacle_bodies else set()
    n_obst = 0
    for g in sorted(obstacles):
        c = (cell.geom_box_corners(g) - b_pos) @ b_rot
        if c[:, 2].max() <= table_z + 1e-6:
            continue  # the table top and what is under it: the floor keeps the reference above them
        lo, hi = c.min(axis=0) - clearance, c.max(axis=0) + clearance
        box = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        pts.append((box[:, None, :] - offsets[None, :, :]).reshape(-1, 3))  # Minkowski sum box (-) gripper
        n_obst += 1
    return KeepOut(np.vstack(pts), f"top-down reach hole (+{reach_clearance * 1000:.0f} mm) and {n_obst} obstacle "
                                   f"geom(s) grown by the gripper (+{clearance * 1000:.0f} mm), yaw {yaw:.3f} rad; "
                                   f"outer reach -{reach_clearance * 1000:.0f} mm",
                   reach=_outer_reach_limit(rows, reach_clearance))


def _outer_reach_limit(rows: list[tuple[float, float, float]], clearance: float) -> ReachLimit:
    """``r <= r_max(z) - clearance`` between the lowest and highest rows (z, r_min, r_max) as a convex
    meridian polygon: the upper concave hull of the sampled outer radii (it exceeds them only by the
    sampling step's wiggle, far less than ``clearance``)."""
    z = np.array([r[0] for r in rows])
    r_out = np.array([r[2] for r in rows]) - clearance
    hull: list[int] = []  # upper hull of (z, r_out), z increasing (monotone chain)
    for i in range(len(z)):
        while len(hull) >= 2:
            a, b = hull[-2], hull[-1]
            if (z[b] - z[a]) * (r_out[i] - r_out[a]) - (r_out[b] - r_out[a]) * (z[i] - z[a]) >= 0:
                hull.pop()  # b lies below the chord a-i
            else:
                break
        hull.append(i)
    normals, offsets = [[0.0, 1.0], [0.0, -1.0]], [float(z[0]), -float(z[-1])]
    for a, b in zip(hull[:-1], hull[1:], strict=True):
        slope = (r_out[b] - r_out[a]) / (z[b] - z[a])  # r <= r_a + slope (z - z_a)
        normals.append([-1.0, slope])
        offsets.append(float(-r_out[a] + slope * z[a]))
    return ReachLimit(np.asarray(normals), np.asarray(offsets))


def table_floor(cell: Cell, spec: ArmSpec, clearance: float = 0.02, table_z_world: float = 0.0) -> float:
    """Base-frame height ``clearance`` [m] above a table top at world height ``table_z_world``."""
    return float(to_base_z(cell, spec, table_z_world) + clearance)


def to_base_z(cell: Cell, spec: ArmSpec, z_world: float) -> float:
    b_pos, b_rot = base2world(cell, spec.base_body)
    return float(((np.array([b_pos[0], b_pos[1], z_world]) - b_pos) @ b_rot)[2])


__all__ = [
    "HalfSpace",
    "KeepOut",
    "ReachLimit",
    "ReferenceProjection",
    "katana_keep_out",
    "katana_reach_table",
    "project_halfspaces",
    "separating_halfspace",
    "table_floor",
    "to_base_z",
]
