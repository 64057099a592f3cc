"""Obstacles in a push-to run: the seeded layout (scene set-up), sensing them (decisions), scoring contacts.

- :func:`layout_for`: the boxes of ``--obstacles N`` for a run's seed, leaving its start and goal room
  (:func:`lfd.sim.obstacles.draw_layout`; set-up, before the fence).
- :func:`sense_obstacles`: the footprints the cameras find (:func:`lfd.perception.obstacles.find_obstacles`),
  those near the pushable region only (the walls, the pillars and the parked objects are out of every push's
  reach); what the planner knows of the obstacles.
- :func:`obstacle_feasibility_for`: the planners' feasibility with the sensed obstacles kept clear.
- :class:`ContactCounter`: an observer that counts, by ground truth inside ``cell.scoring()``, the control steps
  with the object or the arm touching an obstacle (scoring only).
- :func:`free_path_count`: pushes along the shortest obstacle-free path (its length over the mean travel per push).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from lfd.learn.push_effect import PushEffectModel
from lfd.perception.obstacles import find_obstacles
from lfd.plan.obstacle_clearance import (
    ClearanceSettings,
    Footprint,
    footprint_distance,
    obstacle_feasibility,
    shortest_free_path,
)
from lfd.plan.push_graph import Feasibility
from lfd.sim import ur10_scene
from lfd.sim.obstacles import ObstacleLayout, draw_layout, obstacle_contacts
from lfd.tasks.ur10.push_geometry import in_region
from lfd.tasks.ur10.push_primitive import PushCommand

#: sensed footprints farther than this from the table centre [m] are out of every push's reach (the pushable
#: region's radius plus the pre-push offset and the longest push, with a margin)
REACH_OF_PUSHES = ur10_scene.PUSHABLE_RADIUS + 0.25
#: the arm's root body: its subtree is every link and the gripper
ARM_ROOT = "ur10_base"


def layout_for(seed: int, n: int, object_name: str, goal: Sequence[float], start: Sequence[float] | None = None,
               *, clearance: float = 0.02, crossing: bool = False) -> ObstacleLayout:
    """The seeded layout of ``n`` obstacles that leaves ``object_name`` room at its start (if known) and goal."""
    pts = [np.asarray(start, dtype=float), np.asarray(goal, dtype=float)] if start is not None else \
        [np.asarray(goal, dtype=float)]
    return draw_layout(seed, n, ur10_scene.get_object(object_name).radius, pts, clearance=clearance,
                       crossing=crossing)


def sense_obstacles(ctx: Any, det: Any, rng: np.random.Generator) -> tuple[Footprint, ...]:
    """The obstacles the cameras see now (one full capture), near the pushable region; ``det``: the object's
    detection, whose position and colour are not an obstacle."""
    cloud = ctx.vision.capture(rng)
    xy = det.position[:2] if det.found else None
    fps = find_obstacles(cloud, table_z=ctx.vision.table_z, object_threshold=ctx.threshold, object_xy=xy,
                         object_radius=ctx.catalogue.radius)
    centre = ur10_scene.TABLE_CENTRE[None]
    return tuple(f for f in fps if float(footprint_distance(centre, [f])[0]) <= REACH_OF_PUSHES)


def clearance_settings(ctx: Any, clearance: float, spread_k: float) -> ClearanceSettings:
    """The clearance of the cell's object and tool (:class:`~lfd.plan.obstacle_clearance.ClearanceSettings`):
    the gripper is 8.6-8.8 cm wide across the push (its front cylinder and housing), its housing's corners reach
    about 6 cm to the side of the push line at 6-8 cm above the table (the study's 45 deg tool pitch; touched
    in a run with 4.5 cm), and its front reaches about 6 cm behind the tool point."""
    return ClearanceSettings(object_radius=float(ctx.catalogue.radius), clearance=clearance, spread_k=spread_k,
                             approach_offset=float(PushCommand.approach_offset))


def obstacle_feasibility_for(base: Feasibility, model: PushEffectModel, footprints: Sequence[Footprint],
                             settings: ClearanceSettings) -> Feasibility:
    """``base`` with the sensed ``footprints`` kept clear
    (:func:`~lfd.plan.obstacle_clearance.obstacle_feasibility`)."""
    return obstacle_feasibility(base, model, footprints, settings)


class ContactCounter:
    """Observer: control steps with the object, and with the arm, touching an obstacle (ground truth, inside
    ``cell.scoring()``: scoring only, never read by a decision). ``then``: the next observer, if any."""

    def __init__(self, ctx: Any, boxes: Sequence[Any], then: Callable[[Any], None] | None = None) -> None:
        self.ctx, self.boxes, self.then = ctx, tuple(boxes), then
        self.object_steps = 0
        self.arm_steps = 0

    def __call__(self, arg: Any) -> None:
        if self.boxes:
            cell = self.ctx.cell
            with cell.scoring():
                self.object_steps += obstacle_contacts(cell, self.boxes, [self.ctx.config.object]) > 0
                self.arm_steps += obstacle_contacts(cell, self.boxes, [ARM_ROOT]) > 0
        if self.then is not None:
            self.then(arg)


def free_path_length(start_xy: npt.ArrayLike, goal_xy: npt.ArrayLike, footprints: Sequence[Footprint],
                     band: float) -> float:
    """The shortest path [m] of the object's centre from start to goal keeping ``band`` from the footprints and
    inside the pushable region (:func:`~lfd.plan.obstacle_clearance.shortest_free_path`)."""
    return shortest_free_path(start_xy, goal_xy, footprints, band, in_region)


def free_path_count(length_m: float, travel_m: float) -> int:
    """Pushes along a path of ``length_m`` [m] at ``travel_m`` [m] each, rounded up (as the direct-line
    count; 0 if there is no path)."""
    if not np.isfinite(length_m) or travel_m <= 0:
        return 0
    return int(math.ceil(length_m / travel_m - 1e-9))


__all__ = [
    "ARM_ROOT",
    "REACH_OF_PUSHES",
    "ContactCounter",
    "clearance_settings",
    "free_path_count",
    "free_path_length",
    "layout_for",
    "obstacle_feasibility_for",
    "sense_obstacles",
]
