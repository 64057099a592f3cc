"""The scatter: seeded random resting poses of the blocks, away from the tower spot (the build's only
ground-truth write, before the fence goes up). World frame [m], yaws [rad]."""

from __future__ import annotations

import numpy as np

from lfd.errors import InvalidInputError
from lfd.sim.cell import Cell
from lfd.sim.katana_scene import BLOCKS, apply_layout, block_info, random_block_layout
from lfd.tasks.katana.setup import UNKNOWN_BLOCK

#: Free distance [m] between a scattered block's footprint and the tower spot (and the capture cross):
#: the tower's bottom brick reaches 5.5 cm from the axis, and open fingers need room beside it.
SPOT_CLEARANCE = 0.09


def scatter(cell: Cell, names: tuple[str, ...], seed: int) -> dict[str, tuple[np.ndarray, float]]:
    """Seeded random resting poses for ``names`` (world [m], yaw [rad]); written into the cell. Drawn in
    catalogue order whatever the order of ``names``, so a seed gives the same layout to every strategy."""
    trained = [n for n in BLOCKS if n in names]
    layout = random_block_layout(np.random.default_rng(seed), cell, trained, spot_clearance=SPOT_CLEARANCE)
    if UNKNOWN_BLOCK in names:  # not in the catalogue: a free reachable spot drawn by the same sampler's rules
        for k in range(50):
            extra = random_block_layout(np.random.default_rng([seed, 1, k]), cell, ["block_cube"],
                                        spot_clearance=SPOT_CLEARANCE)
            pos, yaw = extra["block_cube"]
            if all(np.linalg.norm(pos[:2] - p[:2]) > 0.025 + block_info(n).footprint_radius + 0.02
                   for n, (p, _) in layout.items()):
                layout[UNKNOWN_BLOCK] = (np.array([pos[0], pos[1], 0.0125]), yaw)
                break
        else:
            raise InvalidInputError(f"no free spot for {UNKNOWN_BLOCK} next to {trained} (seed {seed})")
    apply_layout(cell, layout)
    return layout


__all__ = ["SPOT_CLEARANCE", "scatter"]
