"""Grasp geometry of the Katana's two-finger gripper on the catalogue blocks: planner block shapes, yaw
symmetry, apparent sizes seen from above, finger footprints, openings and the order of grasp yaws.

Pure geometry (no simulator). World frame [m]; yaws [rad] about +z.
"""

from __future__ import annotations

import numpy as np

from lfd.plan.stacking import BlockGeometry
from lfd.sim.katana_scene import BLOCKS, BlockInfo, block_info
from lfd.tasks.katana.tower.config import Estimate

#: Katana finger size (docs/reference/robots.md): thickness along the closing axis and width across it [m].
FINGER_THICKNESS = 0.0255
FINGER_WIDTH = 0.056


def block_geometry(info: BlockInfo) -> BlockGeometry:
    """The planner's view of a catalogue block: flat top/bottom in-radii and top area."""
    sx, sy, sz = info.size
    if info.shape == "cylinder":
        r = sx / 2.0
        return BlockGeometry(info.name, sz, r, r, float(np.pi * r * r))
    bottom = min(sx, sy) / 2.0
    if info.shape == "prism":
        return BlockGeometry(info.name, sz, 0.0, bottom, 0.0)
    return BlockGeometry(info.name, sz, bottom, bottom, sx * sy)


def yaw_period(info: BlockInfo) -> float:
    """Symmetry period of a block's yaw [rad] (0: any yaw)."""
    if info.rotation_symmetric:
        return 0.0
    return np.pi / 2 if abs(info.size[0] - info.size[1]) < 1e-9 else np.pi


def apparent_size_xy(info: BlockInfo, camera_height: float) -> tuple[float, float]:
    """Extents (x, y) [m] of a block's outline seen straight down from ``camera_height`` [m] above its
    bottom, cast onto the plane of its top: a prism's x extent is its base, seen at the table."""
    sx, sy, sz = info.size
    if info.shape == "prism":
        return sx * (camera_height - sz) / camera_height, sy
    return sx, sy


def finger_clearance(xy: np.ndarray, yaw: float, opening: float, obstacles: list[tuple[np.ndarray, float]]) -> float:
    """Smallest distance [m] between the open fingers' footprint (a rectangle about ``xy``: half
    ``opening`` plus a finger's thickness along the closing axis, half a finger's width across) and
    the obstacle circles; +inf without obstacles."""
    close = np.array([-np.sin(yaw), np.cos(yaw)])
    across = np.array([close[1], -close[0]])
    half = np.array([opening / 2 + FINGER_THICKNESS, FINGER_WIDTH / 2])
    best = np.inf
    for c, r in obstacles:
        d = np.asarray(c) - xy
        local = np.abs(np.array([d @ close, d @ across]))
        gap = float(np.linalg.norm(np.maximum(local - half, 0.0))) - r
        best = min(best, gap)
    return best


def grasp_opening(gripper_open: float, name: str) -> float:
    """Finger gap [m] before a grasp: the block's grasp width plus 2.5 cm, at most ``gripper_open``."""
    return float(min(gripper_open, block_info(name).grasp_width + 0.025))


def grasp_obstacles(est: Estimate, tower: list[str], spot_xy: np.ndarray,
                    estimates: list[Estimate]) -> list[tuple[np.ndarray, float]]:
    """What the open fingers must not touch near ``est``: the tower (its widest believed block) and
    every other block the robot has seen and not stacked, as (xy [m, world], radius [m]) circles."""
    out = []
    if tower:
        out.append((spot_xy, max(block_info(n).footprint_radius for n in tower)))
    for e in estimates:
        if e.label in tower or e is est or np.linalg.norm(e.xy - est.xy) < 0.01:
            continue
        r = block_info(e.label).footprint_radius if e.label in BLOCKS else 0.03
        out.append((e.xy, r))
    return out


def ranked_grasp_yaws(est: Estimate, place_yaw: float, opening: float,
                      obstacles: list[tuple[np.ndarray, float]]) -> list[float]:
    """Candidate tool yaws [rad, world] for a top-down grasp of ``est``: the block's listed offsets (eight
    around the place yaw for a round block), those whose open fingers keep 8 mm from the obstacles first,
    then closest to ``place_yaw`` (least wrist turn during transport)."""
    info = block_info(est.label)
    if info.rotation_symmetric:
        cands = [place_yaw + k * np.pi / 8 for k in range(8)]
    else:
        cands = [est.yaw + o for o in info.grasp_yaw_offsets]

    def key(y: float) -> tuple[bool, float]:
        clear = finger_clearance(est.xy, y, opening, obstacles)
        return clear < 0.008, abs((y - place_yaw + np.pi / 2) % np.pi - np.pi / 2) - min(clear, 0.0)

    cands.sort(key=key)
    return cands


__all__ = [
    "FINGER_THICKNESS",
    "FINGER_WIDTH",
    "apparent_size_xy",
    "block_geometry",
    "finger_clearance",
    "grasp_obstacles",
    "grasp_opening",
    "ranked_grasp_yaws",
    "yaw_period",
]
