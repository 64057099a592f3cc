"""Obstacles in a push collection (``lfd collect pushes --obstacles N``): what a trial knows of them, how it keeps
the arm clear of them, and what it records about them.

- The boxes are drawn from the dataset's seed (:meth:`~lfd.tasks.ur10.collection.config.CollectionConfig.layout`,
  the same layout as ``push-to``'s and the environment's) and the table is surveyed once per cell with the
  object parked (:func:`~lfd.tasks.ur10.push_obstacles.survey_obstacles`): the sensed footprints are all that a
  trial's decisions see of the boxes.
- Placements (fresh ones and the automatic resets) keep the object's centre :attr:`TrialObstacles.room` from
  every sensed footprint: the gripper's band plus the clearance, room to push it from any side.
- A drawn direction whose tool line does not keep the gripper's band from the sensed footprints
  (:func:`~lfd.plan.obstacle_clearance.tool_line_clear`) is refused as ``obstacle`` before it is planned; a planned
  push whose line needs fast joints is refused as ``joint_sweep`` and the retreat is slowed
  (:func:`~lfd.tasks.ur10.push_obstacles.steady_plan`), as in ``push-to``. The object itself may hit a box:
  those pushes are the data on what boxes do.
- Labels (trial attributes): ``against_obstacle`` (by vision: the object's end points within
  :data:`~lfd.tasks.ur10.push_obstacles.AGAINST_M` of a sensed footprint) and, for scoring only,
  ``against_obstacle_true`` (the object's geoms within :data:`AGAINST_TRUE_M` of a box at the end, by
  ground truth) and the control steps with the object, and with the arm, touching a box.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from lfd.plan.obstacle_clearance import ClearanceSettings, Footprint, tool_line_clear
from lfd.tasks.ur10.push_obstacles import (
    AGAINST_M,
    ContactCounter,
    clear_of,
    clearance_settings,
    gap_by_vision,
    steady_plan,
    survey_obstacles,
)
from lfd.tasks.ur10.push_primitive import PushPlan

#: the free band beyond the object's and the gripper's extent [m] (``push-to``'s default)
CLEARANCE = 0.02
#: an object whose geoms end within this of a box [m] ended against it (ground truth, scoring only)
AGAINST_TRUE_M = 0.005
#: a drawn direction refused because the tool's line would come near a sensed obstacle
SKIP_OBSTACLE = "obstacle"


@dataclass(frozen=True)
class TrialObstacles:
    """What a collection's trials know of the obstacles: the ``footprints`` the survey sensed [m, world] and the
    gripper's clearance ``settings``."""

    footprints: tuple[Footprint, ...]
    settings: ClearanceSettings

    @classmethod
    def survey(cls, ctx: Any, seed: int) -> TrialObstacles:
        """Survey the table of the push cell ``ctx`` (leaves the object parked; the trial places it)."""
        return cls(survey_obstacles(ctx, seed), clearance_settings(ctx, CLEARANCE, 0.0))

    @property
    def room(self) -> float:
        """How far a placed object's centre keeps from every sensed footprint [m]."""
        return float(self.settings.end_room)

    def placement_ok(self) -> Callable[[np.ndarray], bool]:
        """The test of a placement xy (2,) [m, world]: :attr:`room` from every sensed footprint."""
        return clear_of(self.footprints, self.room)

    def arm_clear(self, xy: np.ndarray, theta: float, distance: float) -> bool:
        """Whether the push from ``xy`` (2,) [m, world] along ``theta`` [rad] by ``distance`` [m] keeps the
        gripper's band from every sensed footprint."""
        return bool(tool_line_clear(np.asarray(xy, dtype=float)[None, :2], [theta], [distance], self.footprints,
                                    self.settings)[0])

    def steady(self, plan: PushPlan) -> tuple[PushPlan, str]:
        """``plan`` with its retreat slowed, or refused (the reason) if its line needs fast joints."""
        return steady_plan(plan)

    def labels(self, obj_end: Any) -> dict[str, Any]:
        """The vision labels of a trial whose object was seen at the end as ``obj_end`` (a detection with
        ``found`` and ``points``): its gap to the nearest sensed footprint [m] and whether it ended against one."""
        gap = gap_by_vision(obj_end.points.points, self.footprints) if obj_end.found else float("inf")
        return {"obstacle_gap_vision_m": gap, "against_obstacle": bool(gap <= AGAINST_M),
                "obstacles_sensed": [f.as_dict() for f in self.footprints]}


def contact_counter(ctx: Any, then: Callable[[Any], None] | None) -> ContactCounter:
    """The observer counting the control steps with the object, and the arm, touching a box (ground truth,
    scoring only), then calling ``then``."""
    return ContactCounter(ctx, ctx.config.obstacles, then)


def true_labels(ctx: Any, counter: ContactCounter | None) -> dict[str, Any]:
    """The ground-truth obstacle labels at a trial's end (inside ``cell.scoring()``; scoring only): the gap of
    the object's geoms to the nearest box [m] (capped at 5 cm), whether it is within :data:`AGAINST_TRUE_M`,
    and the contact steps ``counter`` saw (0 without a push)."""
    from lfd.sim.obstacles import obstacle_gap

    with ctx.cell.scoring():
        gap = obstacle_gap(ctx.cell, ctx.config.obstacles, ctx.config.object)
    return {"obstacle_gap_true_m": gap, "against_obstacle_true": bool(gap <= AGAINST_TRUE_M),
            "obstacle_contact_steps_true": int(counter.object_steps) if counter is not None else 0,
            "arm_obstacle_contact_steps_true": int(counter.arm_steps) if counter is not None else 0}


__all__ = ["AGAINST_TRUE_M", "CLEARANCE", "SKIP_OBSTACLE", "TrialObstacles", "contact_counter", "true_labels"]
