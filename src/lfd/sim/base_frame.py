"""The one conversion between an arm's base frame and the world, keyed on the arm's base body.

An arm's base frame is the frame of its base body (e.g. ``katana_base``): the frame its
demonstrations, DS models and kinematics use. ``base2world`` is that body's live pose.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from lfd.sim.cell import Cell


def base2world(cell: Cell, base_body: str) -> tuple[np.ndarray, np.ndarray]:
    """Position (3,) [m] and rotation (3, 3) of the base body ``base_body`` in the world."""
    b = cell.body_id(base_body)
    return cell.data.xpos[b].copy(), cell.data.xmat[b].reshape(3, 3).copy()


def base_to_world(cell: Cell, base_body: str, points_base: npt.ArrayLike) -> np.ndarray:
    """Points (3,) or (N, 3) [m] from the base frame of ``base_body`` to the world frame."""
    t, r = base2world(cell, base_body)
    return np.asarray(points_base, dtype=float) @ r.T + t


def world_to_base(cell: Cell, base_body: str, points_world: npt.ArrayLike) -> np.ndarray:
    """Points (3,) or (N, 3) [m] from the world frame to the base frame of ``base_body``."""
    t, r = base2world(cell, base_body)
    return (np.asarray(points_world, dtype=float) - t) @ r


__all__ = ["base2world", "base_to_world", "world_to_base"]
