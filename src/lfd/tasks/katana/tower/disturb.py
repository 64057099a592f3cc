"""Scripted disturbances of a tower build (``--disturb``): the simulation's side, not the robot's.

Each disturbance is a direct change of a block's free-joint pose, left at rest (zero velocity), applied at a
seeded random moment of a build phase; its true motion is read and recorded inside
:meth:`~lfd.sim.cell.Cell.scoring` for scoring only. Nothing here is returned to the build: the robot has to
notice it with its cameras (:mod:`lfd.tasks.katana.tower.sensing`).

Kinds (:data:`DISTURBANCES`):

- ``move``: once per pick, the block being approached is moved 3-6 cm and turned 15-60 degrees, at a random
  fraction (5-95 %) of the approach's distance to its hover point;
- ``knock``: during each transport, one block still lying on the table is knocked 4-8 cm away and turned
  up to 90 degrees, at a random fraction of the transport (after it was localised, before it is picked);
- ``nudge``: after each placement, the tower's top block is shifted 10-18 mm (never so far that its centre
  leaves its support's top in-radius less 7 mm, about the support's centre: it shifts, it does not topple) and
  turned up to 8 degrees, at a random fraction of the rise that clears the tower, once the fingertips are 1 cm
  above it (before the placement check).

A moved or knocked block lands on a free spot, as the scatter draws them: inside the top-down reach annulus and
its bearings, graspable
(:func:`~lfd.sim.katana_scene.block_reachable`), 2 cm clear of the other blocks' footprints and
:data:`~lfd.tasks.katana.tower.scatter.SPOT_CLEARANCE` from the tower spot. World frame [m]; yaws [rad].
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lfd.robots.arm import Arm
from lfd.sim.cell import Cell
from lfd.sim.katana_kinematics import world_to_base
from lfd.sim.katana_scene import (
    BLOCKS,
    REACH_R_MAX,
    REACH_R_MIN,
    TOOL_TO_FINGERTIP,
    block_info,
    block_reachable,
    tower_spot_position,
)
from lfd.tasks.katana.tower.config import DISTURBANCES
from lfd.tasks.katana.tower.grasp import block_geometry
from lfd.tasks.katana.tower.scatter import SPOT_CLEARANCE

#: The build phase each kind acts in.
PHASE_OF = {"move": "approach", "knock": "transport", "nudge": "clear_tower"}
#: Ranges of the displacement [m] and of the turn [rad] per kind.
SHIFT_M = {"move": (0.03, 0.06), "knock": (0.04, 0.08), "nudge": (0.010, 0.018)}
TURN_RAD = {"move": (np.radians(15.0), np.radians(60.0)), "knock": (0.0, np.radians(90.0)),
            "nudge": (0.0, np.radians(8.0))}
#: A nudged block's centre stays this far [m] inside its support's top in-radius (it shifts, never topples).
NUDGE_MARGIN = 0.007
#: Free distance [m] between a moved block's footprint circle and the other blocks'.
GAP = 0.02
#: Bearings [rad, base frame] a moved block may land at: the scatter's (the front and sides, away from the pedestal).
BEARINGS = (-1.9, 1.9)
#: A nudge waits until the fingertips are this far [m] above the top block (open fingers sit 7.5 mm from it).
FINGER_CLEAR = 0.01


def _yaw_of(quat: np.ndarray) -> float:
    w, x, y, z = quat / np.linalg.norm(quat)
    return float(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


@dataclass
class Disturber:
    """Applies one kind of disturbance during a build (an observer: call it after every control step).

    The build announces its phases with :meth:`begin` and :meth:`end` (what it is doing, nothing it
    believes); the disturber draws the moment, then moves the block in the simulation. ``records`` hold the
    true motions (for scoring only)."""

    cell: Cell
    arm: Arm
    kind: str
    seed: int
    names: tuple[str, ...] = tuple(BLOCKS)
    records: list[dict[str, Any]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng([self.seed, 23, DISTURBANCES.index(self.kind)])
        self.spot = tower_spot_position(self.cell)
        self._pending: dict[str, Any] | None = None
        self._moved: set[str] = set()  # blocks already moved during their approach (one per pick)

    # ---------------------------------------------------------------- hooks the build calls
    def begin(self, phase: str, label: str, target: np.ndarray, support: str | None = None) -> None:
        """Phase ``phase`` starts, about block ``label``, the tool heading for ``target`` (3,) [m, world]."""
        if self.kind == "none" or PHASE_OF.get(self.kind) != phase:
            return
        if self.kind == "move" and label in self._moved:
            return
        start = self.arm.tool_pose()[0]
        frac = float(self.rng.uniform(0.05, 0.95))
        self._pending = {"phase": phase, "label": label, "support": support, "start": start,
                         "target": np.asarray(target, dtype=float), "fraction": frac}
        if self.kind == "nudge":  # not into the fingers: once they are above the block's top
            with self.cell.scoring():
                top = float(self.cell.body_pose(label).position[2]) + block_info(label).height / 2
            self._pending["clear_z"] = top + FINGER_CLEAR

    def end(self, phase: str) -> None:
        """Phase ``phase`` ended: a disturbance not fired yet fires now (the motion was shorter than drawn)."""
        if self._pending is not None and self._pending["phase"] == phase:
            self._fire()

    def __call__(self, cell: Cell) -> None:
        p = self._pending
        if p is None:
            return
        tool = self.arm.tool_pose()[0]
        d0 = float(np.linalg.norm(p["target"] - p["start"]))
        d = float(np.linalg.norm(p["target"] - tool))
        if d <= (1.0 - p["fraction"]) * d0 and tool[2] - TOOL_TO_FINGERTIP >= p.get("clear_z", -np.inf):
            self._fire()

    # ---------------------------------------------------------------- the disturbances
    def _fire(self) -> None:
        p, self._pending = self._pending, None
        assert p is not None
        if self.kind == "move":
            self._moved.add(p["label"])
            self.displace(p["label"], "move", p["phase"])
        elif self.kind == "knock":
            on_table = self.lying_on_table(exclude=p["label"])
            if on_table:
                self.displace(str(self.rng.choice(on_table)), "knock", p["phase"])
        elif self.kind == "nudge":
            self.displace(p["label"], "nudge", p["phase"], support=p["support"])

    def _truth(self) -> dict[str, tuple[np.ndarray, float]]:
        with self.cell.scoring():
            out = {}
            for n in self.names:
                pose = self.cell.body_pose(n)
                out[n] = (pose.position.copy(), _yaw_of(pose.quat))
            return out

    def lying_on_table(self, exclude: str = "") -> list[str]:
        """Catalogue blocks resting on the table away from the tower (truth), ``exclude`` left out."""
        truth = self._truth()
        return [n for n, (p, _) in truth.items() if n in BLOCKS and n != exclude
                and abs(p[2] - block_info(n).rest_z) < 0.005 and np.linalg.norm(p[:2] - self.spot[:2]) > 0.06]

    def free_spot(self, name: str, pos: np.ndarray, yaw: float, truth: dict[str, tuple[np.ndarray, float]],
                  shift: float, direction: float) -> bool:
        """Whether ``name`` at ``pos`` / ``yaw`` [m, rad, world] is on a free, graspable spot of the table."""
        info = block_info(name)
        b = world_to_base(self.cell, pos)
        if not REACH_R_MIN <= float(np.hypot(b[0], b[1])) <= REACH_R_MAX:
            return False
        if not BEARINGS[0] <= float(np.arctan2(b[1], b[0])) <= BEARINGS[1]:
            return False
        if np.linalg.norm(pos[:2] - self.spot[:2]) < info.footprint_radius + SPOT_CLEARANCE:
            return False
        for m, (q, _) in truth.items():
            if m != name and np.linalg.norm(pos[:2] - q[:2]) < info.footprint_radius + self._radius(m) + GAP:
                return False
        return bool(block_reachable(self.cell, name, pos, yaw))

    @staticmethod
    def _radius(name: str) -> float:
        return block_info(name).footprint_radius if name in BLOCKS else 0.035

    def displace(self, name: str, kind: str, phase: str, support: str | None = None) -> dict[str, Any] | None:
        """Move ``name`` by a seeded random shift and turn of ``kind`` (see the module), at rest; the record
        (true pose before and after) is appended to :attr:`records` and returned (None: no free spot)."""
        truth = self._truth()
        pos0, yaw0 = truth[name]
        lo, hi = SHIFT_M[kind]
        keep_in = None  # a nudged top's centre stays within this radius [m] of its support's centre
        if kind == "nudge" and support is not None:
            keep_in = block_geometry(block_info(support)).top_inradius - NUDGE_MARGIN
            hi = min(hi, keep_in)
            lo = min(lo, hi)
        for _ in range(200):
            shift = float(self.rng.uniform(lo, hi))
            direction = float(self.rng.uniform(-np.pi, np.pi))
            turn = float(self.rng.uniform(*TURN_RAD[kind])) * float(self.rng.choice([-1.0, 1.0]))
            pos = pos0 + shift * np.array([np.cos(direction), np.sin(direction), 0.0])
            if keep_in is not None and support is not None and \
                    np.linalg.norm(pos[:2] - np.asarray(truth[support][0])[:2]) > keep_in:
                continue  # measured from the support's centre, not from where the top happened to lie
            if kind != "nudge":
                pos[2] = block_info(name).rest_z
                if not self.free_spot(name, pos, yaw0 + turn, truth, shift, direction):
                    continue
            self.cell.set_object_pose(name, pos, yaw0 + turn)
            rec = {"kind": kind, "phase": phase, "block": name, "t": round(self.cell.time, 3),
                   "from_world": pos0, "to_world": pos, "shift_m": shift, "turn_rad": turn,
                   "yaw_from": yaw0, "yaw_to": yaw0 + turn, "support": support,
                   "axis_offset_after_m": float(np.linalg.norm(pos[:2] - self.spot[:2]))}
            self.records.append(rec)
            return rec
        self.records.append({"kind": kind, "phase": phase, "block": name, "t": round(self.cell.time, 3),
                             "skipped": "no free spot within the shift range"})
        return None


__all__ = ["DISTURBANCES", "NUDGE_MARGIN", "PHASE_OF", "SHIFT_M", "TURN_RAD", "Disturber"]
