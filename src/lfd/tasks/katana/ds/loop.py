"""Execute a learned SEDS motion on the arm through IK (the practical's DSTest, section 3.2.3).

At every 10 ms control step:

1. the DS gives a velocity at the current reference ``x`` relative to the target,
   ``xdot = f(x - target)`` (the model was trained on positions relative to each demonstration's
   target, so any target works and the DS converges to it);
2. the reference moves by ``xdot * dt`` (speed clipped to ``max_speed``);
3. mink IK (warm-started from the last command) turns the reference into joint set-points with the
   gripper pointing straight down at a fixed yaw (falling back to "axis down" and then to position
   only when a pose cannot be held, e.g. high above the table);
4. the position servos get the set-points for one control period.

The reference is the DS state; it is reset to the measured tool position when the arm lags more
than ``resync_m`` behind (a perturbation), so the DS always "re-plans" from where the arm is. Moving
the target during the motion just changes ``target`` in step 1: nothing is re-planned.

Frames: the DS works in the arm's **base frame** (that of the demonstrations, e.g. ``katana_base``);
IK targets are converted to the world frame. Units: m, s, rad.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError, UnreachableError
from lfd.learn.seds import SEDSModel
from lfd.robots.arm import Arm
from lfd.robots.ik import IKResult, IKSolver, top_down_rotation
from lfd.robots.spec import ArmSpec
from lfd.sim.cell import Cell
from lfd.sim.transforms import matrix_to_quat
from lfd.tasks.katana.demo_recording import TeachingSetup, base2world, to_world
from lfd.validation import check_array

Observer = Callable[[Cell], None]


@dataclass(frozen=True)
class DSRun:
    """One execution of a DS on the arm; arrays sampled every control step (100 Hz), base frame.

    Attributes:
        t: time since the start (T,) [s].
        pos: measured tool positions (T, 3) [m]; ref: the DS reference (T, 3) [m].
        joints: measured joints (T, dof) [rad]; quat: tool orientation (T, 4) (w, x, y, z).
        target_t: the target in force at each step (T, 3) [m] (changes if the target was moved).
        target: the final target (3,) [m]; frame: frame name.
        converged: the reference reached the target and the arm came to rest within ``max_time``.
        final_error_m: measured tool distance to the final target after settling [m].
        duration_s: time until convergence was declared (or ``max_time``) [s].
        joint_limit_violations: control steps where a measured joint was beyond its range (+1e-3 rad).
        max_limit_excess_rad: largest excess beyond a joint limit [rad] (0 if none).
        contact_steps: control steps with a contact between the arm and its obstacles (table, pedestal).
        ik_fallbacks: steps where the top-down pose could not be held exactly (axis or position only).
        ik_failures: steps where no IK solution was found (the last command was kept).
        resyncs: times the reference was reset to the measured position.
    """

    t: np.ndarray
    pos: np.ndarray
    ref: np.ndarray
    joints: np.ndarray
    quat: np.ndarray
    target_t: np.ndarray
    target: np.ndarray
    frame: str
    converged: bool
    final_error_m: float
    duration_s: float
    joint_limit_violations: int
    max_limit_excess_rad: float
    contact_steps: int
    ik_fallbacks: int
    ik_failures: int
    resyncs: int
    reason: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def metrics(self) -> dict[str, Any]:
        """The figures of ``metrics.json``."""
        return {
            "converged": self.converged, "final_error_mm": self.final_error_m * 1000.0,
            "duration_s": self.duration_s, "joint_limit_violations": self.joint_limit_violations,
            "max_limit_excess_rad": self.max_limit_excess_rad, "arm_table_contact_steps": self.contact_steps,
            "ik_fallback_steps": self.ik_fallbacks, "ik_failure_steps": self.ik_failures,
            "resyncs": self.resyncs, "start": self.pos[0], "target": self.target, "frame": self.frame,
            "reason": self.reason, **self.extra,
        }


# ------------------------------------------------------------------ reachability
def reach_check(cell: Cell, spec: ArmSpec, ik: IKSolver, target_base: npt.ArrayLike, yaw: float) -> IKResult:
    """Top-down IK at ``target_base`` [m, base frame] with tool yaw ``yaw`` [rad, world].

    Raises:
        UnreachableError: no top-down solution (the message says where and why).
    """
    p_base = check_array(target_base, "target", (3,))
    p_world = to_world(cell, spec, p_base)
    res: IKResult | None = None
    if spec.name == "katana":  # closed-form seeds make the Katana's check exact
        from lfd.robots.katana import solve_top_down

        res = solve_top_down(ik, p_world, yaw, cell=cell)
    if res is None or not res.success:
        res = ik.solve(p_world, top_down_rotation(yaw), restarts=4)
    if not res.success:
        raise UnreachableError(
            f"target {np.round(p_base, 4).tolist()} m ({spec.base_body} frame) cannot be reached with the "
            f"gripper pointing down: {res.reason}. Refused before moving.")
    return res


# ------------------------------------------------------------------ the DS alone
def ds_velocity(model: SEDSModel, x: np.ndarray, target: np.ndarray) -> np.ndarray:
    """``f(x - target)`` [m/s] for a model trained on positions relative to the target."""
    return model.velocity_one(x - target + model.attractor)


def simulate_ds(model: SEDSModel, x0: npt.ArrayLike, target: npt.ArrayLike, *, dt: float = 0.01,
                max_time: float = 20.0, stop_tol: float = 0.001, max_speed: float = 0.3,
                move_target_at: float | None = None, new_target: npt.ArrayLike | None = None,
                floor_z: float | None = None, keep_out: KeepOut | None = None) -> np.ndarray:
    """The model's own reproduction (forward Euler, same clipping, projection (floor, keep-out) and
    stop rule as :func:`run_ds`): positions (T, 3) [m] from ``x0`` to ``target`` (the "simulation" of
    the practical's exercise 3)."""
    x = check_array(x0, "x0", (3,)).copy()
    tgt = check_array(target, "target", (3,)).copy()
    proj = ReferenceProjection(floor_z, keep_out)
    proj.retarget(x, tgt)
    out = [x.copy()]
    for k in range(1, int(round(max_time / dt)) + 1):
        if move_target_at is not None and new_target is not None and k * dt >= move_target_at \
                and not np.array_equal(tgt, new_target):
            tgt = np.asarray(new_target, dtype=float)
            proj.retarget(x, tgt)
        v = ds_velocity(model, x, tgt)
        s = float(np.linalg.norm(v))
        if s > max_speed:
            v *= max_speed / s
        x = proj(x + dt * v)
        out.append(x.copy())
        if np.linalg.norm(x - tgt) < stop_tol and (move_target_at is None or k * dt >= move_target_at):
            break
    return np.asarray(out)


# ------------------------------------------------------------------ kinematic feasibility of the reference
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
    b_pos, b_rot = base2world(cell, spec)
    table_z = to_base_z(cell, spec, table_z_world)
    rows = [r for r in katana_reach_table() if r[0] >= table_z - 1e-9]
    az = np.linspace(-np.pi, np.pi, 24, endpoint=False)
    ring = np.column_stack([np.cos(az), np.sin(az)])
    pts = [np.column_stack([(r0 + reach_clearance) * ring, np.full(len(az), z)]) for z, r0, _ in rows if r0 > 0]

    def corners(g: int) -> np.ndarray:  # world corners of a geom's bounding box
        c, h = m.geom_aabb[g, :3], m.geom_aabb[g, 3:]
        local = c + h * np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return local @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g]

    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, spec.tool_site)
    tool_body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.site_bodyid[site]))
    tool2world_rot = d.site_xmat[site].reshape(3, 3)
    down2base = b_rot.T @ top_down_rotation(yaw)
    gripper = [g for g in cell.body_geoms([tool_body]) if m.geom_contype[g] or m.geom_conaffinity[g]]
    # gripper corners relative to the tool point, in the base frame, with the tool pointing down at yaw
    offsets = np.vstack([((corners(g) - d.site_xpos[site]) @ tool2world_rot) @ down2base.T for g in gripper])
    obstacles = cell.body_geoms(list(spec.obstacle_bodies), subtree=False) if spec.obstacle_bodies else set()
    n_obst = 0
    for g in sorted(obstacles):
        c = (corners(g) - b_pos) @ b_rot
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


# ------------------------------------------------------------------ execution
def _ik_step(ik: IKSolver, p_world: np.ndarray, rot: np.ndarray, q0: np.ndarray) -> tuple[IKResult | None, int]:
    """Pose, then axis-down, then position-only; returns (result or None, 0 exact / 1 fallback)."""
    res = ik.solve(p_world, rot, q0=q0, max_iterations=25, restarts=0)
    if res.success:
        return res, 0
    res = ik.solve(p_world, axis=rot[:, 0], q0=q0, max_iterations=25, restarts=0)
    if res.success:
        return res, 1
    res = ik.solve(p_world, q0=q0, max_iterations=25, restarts=0)
    return (res, 1) if res.position_error_m < 0.002 else (None, 1)


def current_yaw(arm: Arm) -> float:
    """World yaw [rad] of the tool, as :func:`~lfd.robots.ik.top_down_rotation` defines it."""
    rot = arm.tool_pose()[1]
    return float(np.arctan2(rot[1, 2], rot[0, 2]))  # tool z = (cos yaw, sin yaw, 0) when pointing down


def run_ds(
    cell: Cell,
    spec: ArmSpec,
    model: SEDSModel,
    target: npt.ArrayLike,
    *,
    ik: IKSolver | None = None,
    yaw: float | None = None,
    move_target_at: float | None = None,
    new_target: npt.ArrayLike | None = None,
    control_dt: float = 0.01,
    max_time: float = 20.0,
    stop_tol: float = 0.001,
    rest_speed: float = 0.005,
    settle_s: float = 0.3,
    max_speed: float = 0.3,
    resync_m: float = 0.03,
    floor_z: float | None = None,
    keep_out: KeepOut | None = None,
    check_reach: bool = True,
    observer: Observer | None = None,
) -> DSRun:
    """Drive the arm from its current state to ``target`` [m, base frame] with the DS ``model``.

    Args:
        yaw: tool yaw about the vertical [rad, world]; default: the tool's current yaw.
        move_target_at, new_target: at ``move_target_at`` [s] the target jumps to ``new_target``.
        stop_tol: convergence is declared once the reference is within ``stop_tol`` [m] of the target
            and the tool slower than ``rest_speed`` [m/s]; the DS and the servos then run ``settle_s``
            [s] more before the final error is measured.
        floor_z: lowest reference height [m, base frame] (e.g. 2 cm above the table top, so the fingers
            stay clear of it); a target below it lowers the floor to the target. None = no floor.
        keep_out: region the reference must stay out of (e.g. :func:`katana_keep_out`: where the
            gripper cannot point down or would touch the pedestal). The reference is projected onto
            the largest-margin half-space that holds it and the target, with the region on the other
            side (see :class:`ReferenceProjection`: the DS still converges); if there is none (start
            or target inside the region), only the floor applies and ``extra`` says so.
        check_reach: refuse (``UnreachableError``) targets with no top-down IK solution, before moving.

    Raises:
        UnreachableError: a target cannot be reached with the gripper pointing down.
    """
    tgt = check_array(target, "target", (3,)).copy()
    new_tgt = None if new_target is None else check_array(new_target, "new_target", (3,))
    if (move_target_at is None) != (new_tgt is None):
        raise InvalidInputError("move_target_at and new_target go together")
    if model.d != 3:
        raise InvalidInputError(f"the DS must be 3-D (tool position); this one is {model.d}-D")
    arm = Arm(cell, spec)
    ik = ik or IKSolver(cell, spec)
    m, d = cell.model, cell.data
    mujoco.mj_forward(m, d)
    yaw = current_yaw(arm) if yaw is None else float(yaw)
    rot = top_down_rotation(yaw)
    if check_reach:
        reach_check(cell, spec, ik, tgt, yaw)
        if new_tgt is not None:
            reach_check(cell, spec, ik, new_tgt, yaw)
    b_pos, b_rot = base2world(cell, spec)
    site = arm.tool_site_id
    n_sub = max(1, int(round(control_dt / cell.timestep)))

    def tool_base() -> np.ndarray:
        return (d.site_xpos[site] - b_pos) @ b_rot

    x_ref = tool_base()
    proj = ReferenceProjection(floor_z, keep_out)
    proj.retarget(x_ref, tgt)
    q_cmd = arm.q
    ts, ps, refs, qs, quats, tg = [], [], [], [], [], []
    violations = contacts = fallbacks = failures = resyncs = 0
    max_excess = 0.0
    vstep = arm.max_velocity * control_dt

    def record(t: float) -> None:
        nonlocal violations, max_excess, contacts
        mujoco.mj_kinematics(m, d)
        q = arm.q
        excess = float(max(np.max(arm.lower - q), np.max(q - arm.upper), 0.0))
        max_excess = max(max_excess, excess)
        violations += excess > 1e-3
        contacts += bool(arm.arm_contacts()) if arm.obstacle_geoms else 0
        ts.append(t)
        ps.append(tool_base())
        refs.append(x_ref.copy())
        qs.append(q)
        quats.append(matrix_to_quat(b_rot.T @ d.site_xmat[site].reshape(3, 3)))
        tg.append(tgt.copy())

    record(0.0)
    converged = False
    duration = max_time
    k = 0
    n_max = int(round(max_time / control_dt))
    n_end = n_max + int(round(settle_s / control_dt))
    while k < n_end:
        t = (k + 1) * control_dt
        if new_tgt is not None and move_target_at is not None and t >= move_target_at \
                and not np.array_equal(tgt, new_tgt):
            tgt = new_tgt.copy()
            proj.retarget(x_ref, tgt)
        if np.linalg.norm(ps[-1] - x_ref) > resync_m:
            x_ref = ps[-1].copy()
            resyncs += 1
        v = ds_velocity(model, x_ref, tgt)
        s = float(np.linalg.norm(v))
        if s > max_speed:
            v *= max_speed / s
        x_ref = proj(x_ref + control_dt * v)
        res, fb = _ik_step(ik, x_ref @ b_rot.T + b_pos, rot, q_cmd)
        fallbacks += fb
        if res is None:
            failures += 1
        else:
            q_cmd = q_cmd + np.clip(res.q - q_cmd, -vstep, vstep)
        arm.set_command(q_cmd)
        cell.step(n_sub)
        if observer is not None:
            observer(cell)
        k += 1
        record(t)
        speed = float(np.linalg.norm(ps[-1] - ps[-2])) / control_dt
        moved = move_target_at is None or t >= move_target_at
        if (not converged and k <= n_max and moved and np.linalg.norm(x_ref - tgt) < stop_tol
                and speed < rest_speed):
            # converged; the DS keeps running while the servos settle for settle_s
            converged, duration = True, t
            n_end = k + int(round(settle_s / control_dt))
    final_error = float(np.linalg.norm(ps[-1] - tgt))
    reason = "" if converged else f"not converged within {max_time:.1f} s (error {final_error * 1000:.1f} mm)"
    return DSRun(t=np.asarray(ts), pos=np.asarray(ps), ref=np.asarray(refs), joints=np.asarray(qs),
                 quat=np.asarray(quats), target_t=np.asarray(tg), target=tgt, frame=spec.base_body,
                 converged=converged, final_error_m=final_error, duration_s=duration,
                 joint_limit_violations=int(violations), max_limit_excess_rad=max_excess,
                 contact_steps=int(contacts), ik_fallbacks=fallbacks, ik_failures=failures, resyncs=resyncs,
                 reason=reason, extra={"yaw": yaw, **proj.info()})


# ------------------------------------------------------------------ initial postures
def table_floor(cell: Cell, spec: ArmSpec, clearance: float = 0.02, table_z_world: float = 0.0) -> float:
    """Base-frame height ``clearance`` [m] above a table top at world height ``table_z_world``."""
    return float(to_base_z(cell, spec, table_z_world) + clearance)


def to_base_z(cell: Cell, spec: ArmSpec, z_world: float) -> float:
    b_pos, b_rot = base2world(cell, spec)
    return float(((np.array([b_pos[0], b_pos[1], z_world]) - b_pos) @ b_rot)[2])


def initial_posture(cell: Cell, spec: ArmSpec, ik: IKSolver, setup: TeachingSetup, target_base: npt.ArrayLike,
                    rng: np.random.Generator, tries: int = 40) -> np.ndarray:
    """A random initial posture for a motion to ``target_base`` drawn as in the demonstrations
    (the setup's start box, relative to the target or absolute), gripper pointing down; joints (dof,)."""
    tgt = check_array(target_base, "target", (3,))
    down = np.array([0.0, 0.0, -1.0])
    for _ in range(tries):
        start = rng.uniform(setup.start_low, setup.start_high)
        if setup.start_relative:
            start = start + tgt
        if np.linalg.norm(start - tgt) < setup.min_distance:
            continue
        res = ik.solve(to_world(cell, spec, start), axis=down if setup.point_down else None, restarts=3)
        if res.success:
            return res.q
    raise UnreachableError(f"no reachable initial posture found for target {np.round(tgt, 3).tolist()}")


# ------------------------------------------------------------------ outputs
def save_run_h5(run: DSRun, path: str | Path, task: str = "") -> Path:
    """The executed trajectory as an ``lfd.demos/1`` file (one group ``demo_000``; extra datasets
    ``ref`` (the DS reference) and ``target_t`` (target in force))."""
    import h5py

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with h5py.File(path, "w") as f:
        f.attrs["lfd_schema"] = "lfd.demos/1"
        f.attrs["task"] = task
        f.attrs["frame"] = run.frame
        f.attrs["units"] = "m"
        f.attrs["generator"] = "lfd run-ds (executed trajectory)"
        g = f.create_group("demo_000")
        g.create_dataset("t", data=run.t)
        g.create_dataset("pos", data=run.pos)
        g.create_dataset("vel", data=np.gradient(run.pos, run.t, axis=0))
        g.create_dataset("joints", data=run.joints)
        g.create_dataset("quat", data=run.quat)
        g.create_dataset("ref", data=run.ref)
        g.create_dataset("target_t", data=run.target_t)
        g.attrs["target"] = run.target
    return path


def plot_run(run: DSRun, demos_rel: list[np.ndarray], simulated: np.ndarray, path: str | Path,
             title: str = "") -> Path:
    """PNG comparing the executed trajectory with the demonstrations (shifted to this run's target)
    and the model's own simulated reproduction: 3-D and per axis against time."""
    import matplotlib.pyplot as plt

    from lfd.viz.trajectory import trajectory_figure

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax3, axes = trajectory_figure()
    tgt0 = run.target_t[0]
    for i, rel in enumerate(demos_rel):
        p = rel + tgt0
        ax3.plot(*p.T, color="0.6", lw=0.8, label="demonstrations (at this target)" if i == 0 else None)
        tt = np.arange(len(p)) * 0.01
        for k, ax in enumerate(axes):
            ax.plot(tt, p[:, k], color="0.6", lw=0.8)
    ts = np.arange(len(simulated)) * 0.01
    ax3.plot(*simulated.T, color="tab:blue", ls="--", label="DS simulation")
    ax3.plot(*run.pos.T, color="tab:red", label="executed (measured tool)")
    ax3.scatter(*run.target, color="k", marker="x", s=40, label="target")
    if not np.allclose(run.target_t[0], run.target):
        ax3.scatter(*run.target_t[0], color="0.3", marker="+", s=40, label="first target")
    for k, ax in enumerate(axes):
        ax.plot(ts, simulated[:, k], color="tab:blue", ls="--")
        ax.plot(run.t, run.pos[:, k], color="tab:red")
        ax.plot(run.t, run.target_t[:, k], color="k", lw=0.6, ls=":")
        ax.set_ylabel(f"{'xyz'[k]} [m]")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.set_title(title or f"DS execution ({run.frame} frame): final error {run.final_error_m * 1000:.2f} mm")
    ax3.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def tracking_deviation(executed: np.ndarray, simulated: np.ndarray) -> dict[str, float]:
    """Executed vs simulated reproduction: DTW distance per sample [m] and the largest distance of an
    executed point to the simulated path [m]."""
    from lfd.learn.metrics import dtw_distance

    dists = np.min(np.linalg.norm(executed[:, None, :] - simulated[None, ::2, :], axis=2), axis=1)
    return {"dtw_per_sample_m": dtw_distance(executed, simulated) / max(len(executed), len(simulated)),
            "max_path_deviation_m": float(dists.max())}


__all__ = [
    "DSRun",
    "HalfSpace",
    "KeepOut",
    "ReachLimit",
    "ReferenceProjection",
    "katana_keep_out",
    "katana_reach_table",
    "project_halfspaces",
    "separating_halfspace",
    "current_yaw",
    "ds_velocity",
    "initial_posture",
    "plot_run",
    "reach_check",
    "run_ds",
    "save_run_h5",
    "simulate_ds",
    "table_floor",
    "tracking_deviation",
]
