"""The push task's geometry in the UR-10 cell: the study's tool orientation, the push pose, how far a
push line can go in closed form (a fast kinematic screen), and the pushable region of the table.

Frames: positions and rotations in ``world`` (z up, the table top at z = 0); directions ``theta``
[rad] about the world z axis.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from lfd.robots.ur10 import BRANCH_WEIGHTS, BRANCHES, UR10_LOWER, UR10_MAX_VELOCITY, UR10_UPPER, UR10ClosedForm
from lfd.sim import ur10_scene
from lfd.sim.transforms import rpy_to_matrix

#: The study's push orientation: roll pi, pitch pi/4 (gripper tilted 45 deg down), yaw = direction.
PUSH_ROLL = np.pi
PUSH_PITCH = np.pi / 4


def push_rotation(theta: float) -> np.ndarray:
    """Tool rotation (3, 3, world) of the study's push: roll pi, pitch pi/4, yaw ``theta`` [rad].

    The approach axis (+x) points along ``theta`` tilted 45 deg down; the fingers lie side by side,
    across the push direction.
    """
    return rpy_to_matrix(PUSH_ROLL, PUSH_PITCH, float(theta))


def push_pose(x: float, y: float, z: float, theta: float) -> tuple[np.ndarray, np.ndarray]:
    """Tool target of a push waypoint: position (3,) [m, world] and rotation (3, 3, world)."""
    return np.array([x, y, z], dtype=float), push_rotation(theta)


def push_rotations(theta: npt.ArrayLike) -> np.ndarray:
    """:func:`push_rotation` for many directions ``theta`` (N,) [rad]: (N, 3, 3, world)."""
    t = np.atleast_1d(np.asarray(theta, dtype=float))
    c, s = np.cos(t), np.sin(t)
    rz = np.zeros((len(t), 3, 3))
    rz[:, 0, 0], rz[:, 0, 1], rz[:, 1, 0], rz[:, 1, 1], rz[:, 2, 2] = c, -s, s, c, 1.0
    return rz @ push_rotation(0.0)  # R = Rz(yaw) Ry(pitch) Rx(roll): the yaw is the outer factor


def push_line_reach(cf: UR10ClosedForm, centres: npt.ArrayLike, theta: npt.ArrayLike, seeds: npt.ArrayLike, *,
                    behind: float = 0.10, ahead: float = 0.12, n: int = 12, speed: float = 0.25,
                    velocity_factor: float = 1.5) -> np.ndarray:
    """How far past the object the study's push line can go, for many pushes at once: a fast kinematic
    screen of :func:`lfd.tasks.ur10.push_primitive.plan_push` (no approach move, collisions or refinement).

    Push ``k`` goes through ``centres[k]`` ((N, 3) [m, world], at push height) along ``theta[k]`` [rad]
    from the pre-push point ``behind`` [m] before it; ``n`` points sample the line out to ``ahead`` [m]
    past it. For each seed ``seeds[k, j]`` ((N, S, 6) [rad], the planner's IK seeds for the pre-push
    point) the pre-push pose takes the closed-form branch nearest the seed (weighted joint distance, as
    the planner does); the line is followed on that branch while it has a solution, stays inside the
    joint limits unwrapped from the seed and needs no joint faster than ``velocity_factor`` x its limit
    at the peak tool ``speed`` [m/s]. Returns (N,) the farthest sample reached past the centre [m] over
    the seeds, ``-inf`` where no seed gives the pre-push pose: a push of length d is feasible when
    ``d <= reach``.
    """
    c = np.atleast_2d(np.asarray(centres, dtype=float))
    m = len(c)
    if m == 0:
        return np.zeros(0)
    th = np.broadcast_to(np.asarray(theta, dtype=float), (m,))
    sd = np.asarray(seeds, dtype=float).reshape(m, -1, 6)
    u = np.stack([np.cos(th), np.sin(th), np.zeros(m)], axis=1)
    s = np.linspace(-behind, ahead, n)
    pts = c[:, None, :] + s[None, :, None] * u[:, None, :]  # (N, n, 3)
    q, valid = cf.ik_batch(pts.reshape(-1, 3), np.repeat(push_rotations(th), n, axis=0))
    q, valid = q.reshape(m, n, len(BRANCHES), 6), valid.reshape(m, n, len(BRANCHES))
    vmax = velocity_factor * np.asarray(UR10_MAX_VELOCITY)
    rows = np.arange(m)
    reach = np.full(m, -np.inf)
    for j in range(sd.shape[1]):
        seed = sd[:, j, :]
        dist = np.abs((q[:, 0] - seed[:, None, :] + np.pi) % (2 * np.pi) - np.pi) @ BRANCH_WEIGHTS
        dist[~valid[:, 0]] = np.inf
        br = np.argmin(dist, axis=1)
        col, vcol = q[rows, :, br], valid[rows, :, br]  # (N, n, 6), (N, n)
        steps = (np.diff(col, axis=1) + np.pi) % (2 * np.pi) - np.pi
        q0 = col[:, 0] + 2 * np.pi * np.round((seed - col[:, 0]) / (2 * np.pi))
        path = q0[:, None, :] + np.concatenate([np.zeros((m, 1, 6)), np.cumsum(steps, axis=1)], axis=1)
        good = vcol & np.all((path >= UR10_LOWER - 1e-6) & (path <= UR10_UPPER + 1e-6), axis=2)
        fast = np.any(np.abs(steps) / (s[1] - s[0]) * speed > vmax, axis=2)  # (N, n-1): segment i -> i+1
        good[:, 1:] &= ~fast  # (no valid pre-push branch: vcol[:, 0] is already False)
        run = np.cumprod(good, axis=1).astype(bool)  # the prefix the line follows
        last = run.sum(axis=1) - 1
        reach = np.maximum(reach, np.where(last >= 0, s[np.maximum(last, 0)], -np.inf))
    return reach


def in_region(xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """(N,) bool: points (N, 2) [m, world] inside the pushable region shrunk by ``margin`` (vectorised
    :func:`lfd.sim.ur10_scene.in_pushable_region`)."""
    p = np.atleast_2d(np.asarray(xy, dtype=float))[:, :2]
    r0 = np.linalg.norm(p - ur10_scene.TABLE_CENTRE, axis=1)
    r1 = np.linalg.norm(p - ur10_scene.ARM_AXIS_XY, axis=1)
    return (r0 <= ur10_scene.PUSHABLE_RADIUS - margin) & (r1 >= ur10_scene.MIN_ARM_DISTANCE + margin)


def nearest_in_region(xy: npt.ArrayLike, margin: float = 0.01) -> np.ndarray:
    """The point (2,) [m, world] of the pushable region shrunk by ``margin`` nearest to ``xy`` (itself when inside).

    The region is a disc about the table centre minus a disc about the arm's axis, so the nearest point of a
    point outside lies on one of the two circles: both are sampled every 0.1 degree and the nearest sample
    inside the region is taken (within 1 mm of the exact projection)."""
    p = np.asarray(xy, dtype=float).reshape(2)
    if in_region(p, margin)[0]:
        return p
    a = np.linspace(0.0, 2.0 * np.pi, 3600, endpoint=False)
    ring = np.column_stack([np.cos(a), np.sin(a)])
    cands = np.vstack([ur10_scene.TABLE_CENTRE + (ur10_scene.PUSHABLE_RADIUS - margin) * ring,
                       ur10_scene.ARM_AXIS_XY + (ur10_scene.MIN_ARM_DISTANCE + margin) * ring])
    cands = cands[in_region(cands, margin - 1e-9)]
    return cands[np.argmin(np.linalg.norm(cands - p, axis=1))]


def region_grid(step: float = 0.1) -> np.ndarray:
    """Points (P, 2) [m, world] of a ``step`` grid inside the pushable region (the planners measure the
    longest push over them)."""
    g = np.arange(-ur10_scene.PUSHABLE_RADIUS, ur10_scene.PUSHABLE_RADIUS + 1e-9, step)
    xx, yy = np.meshgrid(g, g)
    pts = np.stack([xx.ravel(), yy.ravel()], axis=1)
    return pts[in_region(pts)]


def in_region_margins(xy: np.ndarray, rim: float, arm: float) -> np.ndarray:
    """(N,) bool: points (N, 2) [m, world] at least ``rim`` inside the pushable region's outer edge and
    at least ``arm`` farther than :data:`~lfd.sim.ur10_scene.MIN_ARM_DISTANCE` from the arm's axis."""
    p = np.atleast_2d(np.asarray(xy, dtype=float))[:, :2]
    r0 = np.linalg.norm(p - ur10_scene.TABLE_CENTRE, axis=1)
    r1 = np.linalg.norm(p - ur10_scene.ARM_AXIS_XY, axis=1)
    return (r0 <= ur10_scene.PUSHABLE_RADIUS - rim) & (r1 >= ur10_scene.MIN_ARM_DISTANCE + arm)


__all__ = [
    "PUSH_PITCH",
    "PUSH_ROLL",
    "in_region",
    "nearest_in_region",
    "in_region_margins",
    "push_line_reach",
    "push_pose",
    "push_rotation",
    "push_rotations",
    "region_grid",
]
