"""The Katana's frames and closed-form kinematics that the tabletop scene needs (numpy; no IK solver).

Kept in :mod:`lfd.sim` so that the scene layout (:mod:`lfd.sim.katana_scene`: which table spots a top-down
grasp reaches) does not import :mod:`lfd.robots`, which builds on :mod:`lfd.sim`. :mod:`lfd.robots.katana`
re-exports every name here; see its docstring for the frames and the chain.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from lfd.sim import base_frame
from lfd.sim.cell import Cell
from lfd.sim.transforms import make_transform, rot_x, rot_y, rot_z
from lfd.validation import check_array

#: Body of the Katana's base frame (the ROS ``base_link``).
BASE_BODY = "katana_base"

#: Link offsets [m] (``docs/reference/robots.md``).
BASE_TO_J2 = 0.2015
UPPER_ARM = 0.19
FOREARM = 0.139
J4_TO_J5 = 0.1523
J5_TO_TOOL = 0.1505
#: Distance from the J4 axis to the tool point along the approach axis [m].
WRIST_TO_TOOL = J4_TO_J5 + J5_TO_TOOL

#: Joint limits [rad] (KNI encoder range), J1..J5.
JOINT_LOWER = np.array([-3.025528, -0.135228, -2.221804, -2.033309, -2.993240])
JOINT_UPPER = np.array([2.891097, 2.168572, 2.054223, 1.876133, 2.870985])


# ---------------------------------------------------------------- frames
def base_pose(cell: Cell) -> np.ndarray:
    """``base2world`` (4, 4): pose of the Katana base frame (body ``katana_base``) in the world."""
    b = cell.body_id(BASE_BODY)
    return make_transform(cell.data.xmat[b].reshape(3, 3), cell.data.xpos[b])


def world_to_base(cell: Cell, points_world: npt.ArrayLike) -> np.ndarray:
    """Points (3,) or (N, 3) [m] from the world frame to the Katana base frame."""
    return base_frame.world_to_base(cell, BASE_BODY, check_array(points_world, "points_world"))


def base_to_world(cell: Cell, points_base: npt.ArrayLike) -> np.ndarray:
    """Points (3,) or (N, 3) [m] from the Katana base frame to the world frame."""
    return base_frame.base_to_world(cell, BASE_BODY, check_array(points_base, "points_base"))


# ---------------------------------------------------------------- kinematics (closed form)
def _rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def _joint(xyz: tuple[float, float, float], rpy: tuple[float, float, float], q: float) -> np.ndarray:
    return make_transform(_rpy(*rpy), xyz) @ make_transform(rot_z(q), np.zeros(3))


def fk_base(q: npt.ArrayLike) -> np.ndarray:
    """``tool2base`` (4, 4) for joints ``q`` (5,) [rad], from the chain of ``docs/reference/robots.md`` (numpy)."""
    q = check_array(q, "q", (5,))
    hp = np.pi / 2.0
    t = _joint((0.0, 0.0, BASE_TO_J2), (0.0, 0.0, 0.0), q[0])
    t = t @ _joint((0.0, 0.0, 0.0), (hp, 0.0, 0.0), q[1])
    t = t @ _joint((UPPER_ARM, 0.0, 0.0), (0.0, 0.0, 0.0), q[2])
    t = t @ _joint((FOREARM, 0.0, 0.0), (np.pi, 0.0, 0.0), q[3])
    t = t @ _joint((J4_TO_J5, 0.0, 0.0), (hp, 0.0, -hp), q[4])
    return t @ make_transform(_rpy(0.0, hp, 0.0), (0.0, 0.0, -J5_TO_TOOL))


def tool_yaw(rotation: npt.ArrayLike) -> float:
    """Yaw [rad] of a top-down tool rotation (3, 3): the inverse of :func:`top_down_rotation`."""
    r = check_array(rotation, "rotation", (3, 3))
    return float(np.arctan2(r[1, 2], r[0, 2]))  # tool z = (cos yaw, sin yaw, 0)


def _wrap(a: float) -> float:
    return float((a + np.pi) % (2.0 * np.pi) - np.pi)


def top_down_candidates(position_base: npt.ArrayLike, yaw_base: float, *,
                        symmetric: bool = False) -> list[np.ndarray]:
    """Closed-form joint solutions (each (5,) [rad], inside the joint limits) putting the tool at
    ``position_base`` [m, base frame], approach axis straight down, turned ``yaw_base`` [rad] about
    the base z axis (rotation ``top_down_rotation(yaw_base)`` in the base frame).

    Up to 4 arm solutions (reaching forward or over the top backwards, elbow up or down) times the
    J5 options (``yaw`` and, if ``symmetric``, ``yaw + pi``; J5 +- 2 pi when inside the range).
    An empty list means no top-down solution exists.
    """
    p = check_array(position_base, "position_base", (3,))
    r_xy = float(np.hypot(p[0], p[1]))
    h = p[2] + WRIST_TO_TOOL - BASE_TO_J2  # J4 height above the J2 axis
    pans = [float(np.arctan2(p[1], p[0])) if r_xy > 1e-9 else 0.0]
    pans.append(_wrap(pans[0] + np.pi))
    yaws = [yaw_base] + ([yaw_base + np.pi] if symmetric else [])
    out: list[np.ndarray] = []
    for k, q1 in enumerate(pans):
        for q1v in (q1, q1 - 2 * np.pi, q1 + 2 * np.pi):
            if not JOINT_LOWER[0] <= q1v <= JOINT_UPPER[0]:
                continue
            r = r_xy if k == 0 else -r_xy
            d = (r * r + h * h - UPPER_ARM ** 2 - FOREARM ** 2) / (2 * UPPER_ARM * FOREARM)
            if abs(d) > 1.0:
                continue
            for sign in (1.0, -1.0):
                q3 = sign * float(np.arccos(np.clip(d, -1.0, 1.0)))
                q2 = float(np.arctan2(h, r) - np.arctan2(FOREARM * np.sin(q3), UPPER_ARM + FOREARM * np.cos(q3)))
                q2 = _wrap(q2)
                q4 = _wrap(q2 + q3 + np.pi / 2.0)  # a 2 pi turn of J4 points the tool down as well
                q = np.array([q1v, q2, q3, q4, 0.0])
                if np.any(q[:4] < JOINT_LOWER[:4] - 1e-9) or np.any(q[:4] > JOINT_UPPER[:4] + 1e-9):
                    continue
                yaw0 = tool_yaw(fk_base(q)[:3, :3])  # tool yaw = yaw0 + q5
                for yaw in yaws:
                    q5 = _wrap(yaw - yaw0)
                    for q5v in (q5, q5 - 2 * np.pi, q5 + 2 * np.pi):
                        if JOINT_LOWER[4] <= q5v <= JOINT_UPPER[4]:
                            cand = q.copy()
                            cand[4] = q5v
                            out.append(cand)
    return out


__all__ = [
    "BASE_BODY",
    "BASE_TO_J2",
    "FOREARM",
    "J4_TO_J5",
    "J5_TO_TOOL",
    "JOINT_LOWER",
    "JOINT_UPPER",
    "UPPER_ARM",
    "WRIST_TO_TOOL",
    "base_pose",
    "base_to_world",
    "fk_base",
    "tool_yaw",
    "top_down_candidates",
    "world_to_base",
]
