"""Generic random placement of a cell's free objects on its table (seeded)."""

from __future__ import annotations

import numpy as np

from lfd.sim.cell import Cell


def scatter_objects(cell: Cell, rng: np.random.Generator, *, radius: float = 0.05,
                    names: list[str] | None = None) -> dict[str, tuple[float, float, float]]:
    """Move each free object to a random yaw and an (x, y) within ``radius`` [m] of its home position.

    Heights stay as in the model (objects are modelled resting on the table). Returns
    ``{name: (x, y, yaw)}`` in the world frame. Task code with real reachability constraints uses
    the cell-specific layouts (``lfd.sim.katana_scene``, ``lfd.sim.ur10_scene``) instead.
    """
    placed = {}
    for name in names or cell.object_names:
        pose = cell.body_pose(name)
        x, y = pose.position[:2] + rng.uniform(-radius, radius, 2)
        yaw = float(rng.uniform(-np.pi, np.pi))
        cell.set_object_pose(name, [x, y, pose.position[2]], yaw)
        placed[name] = (float(x), float(y), yaw)
    return placed
