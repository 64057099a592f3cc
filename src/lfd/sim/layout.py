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


def random_layout(cell: Cell, rng: np.random.Generator) -> dict[str, tuple[float, float, float]]:
    """A random, task-valid layout of the cell's objects: the Katana's blocks inside its top-down
    reach and clear of each other; the UR-10's objects inside the pushable region; other cells
    :func:`scatter_objects`. Returns ``{name: (x, y, yaw)}`` (world frame)."""
    if cell.name == "katana":
        from lfd.sim.katana_scene import apply_layout, random_block_layout

        layout = random_block_layout(rng, cell)
        apply_layout(cell, layout)
        return {n: (float(p[0]), float(p[1]), float(y)) for n, (p, y) in layout.items()}
    if cell.name == "ur10":
        from lfd.sim.ur10_scene import random_object_position

        placed: dict[str, tuple[float, float, float]] = {}
        for name in cell.object_names:
            avoid = np.array([v[:2] for v in placed.values()]).reshape(-1, 2)
            pos = random_object_position(rng, name, avoid=avoid)
            yaw = float(rng.uniform(-np.pi, np.pi))
            cell.set_object_pose(name, pos, yaw)
            placed[name] = (float(pos[0]), float(pos[1]), yaw)
        return placed
    return scatter_objects(cell, rng)


__all__ = [
    "random_layout",
    "scatter_objects",
]
