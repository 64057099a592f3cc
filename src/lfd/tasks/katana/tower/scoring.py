"""Scoring a build from the truth: read only inside ``cell.scoring()``, after the build, never by decisions.

World frame [m].
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd.sim.cell import Cell
from lfd.sim.katana_scene import BLOCKS, block_info
from lfd.tasks.katana.tower.config import UNKNOWN_BLOCK, Estimate


def true_positions(cell: Cell, names: list[str]) -> dict[str, np.ndarray]:
    """True body positions (3,) [m, world] of ``names``, read inside :meth:`~lfd.sim.cell.Cell.scoring`."""
    with cell.scoring():
        return {n: cell.body_pose(n).position.copy() for n in names}


def score_tower(before: dict[str, np.ndarray], after: dict[str, np.ndarray], spot: np.ndarray,
                moved_tol: float = 0.01, radius: float = 0.03) -> dict[str, Any]:
    """Stacked blocks (body within ``radius`` [m] of the tower axis), height [m] (top of the highest),
    stood (none moved more than ``moved_tol`` during the wait), from true positions before/after."""
    in_tower = [n for n, p in after.items() if np.linalg.norm(p[:2] - spot[:2]) < radius and n in BLOCKS]
    height = max((after[n][2] + block_info(n).height / 2 for n in in_tower), default=0.0)
    moved = {n: float(np.linalg.norm(after[n] - before[n])) for n in after}
    return {"stacked": in_tower, "height_m": float(height), "moved_m": moved,
            "max_moved_m": max(moved.values(), default=0.0),
            "stood": bool(in_tower) and all(moved[n] <= moved_tol for n in in_tower)}


def match_recognition(layout: dict[str, tuple[np.ndarray, float]], ests: list[Estimate]) -> tuple[dict[str, str], int]:
    """Scoring: for every scattered object, the label given to the estimate nearest its true position."""
    out, correct = {}, 0
    for name, (pos, _) in layout.items():
        best = min(ests, key=lambda e: float(np.linalg.norm(e.xy - pos[:2])), default=None)
        lab = "not detected" if best is None or np.linalg.norm(best.xy - pos[:2]) > 0.03 else best.label
        expected = "unknown" if name == UNKNOWN_BLOCK else name
        out[name] = lab
        correct += lab == expected
    return out, correct


__all__ = ["match_recognition", "score_tower", "true_positions"]
