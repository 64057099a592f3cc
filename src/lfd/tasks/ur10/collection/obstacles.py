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

from lfd.plan.obstacle_clearance import ClearanceSettings, Footprint, footprint_distance, tool_line_clear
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
#: ``--directions obstacles``: an aimed push drives the object's front this far into the box face [m] (a firm
#: contact; the tool itself stops short of the box)
AIM_PRESS = 0.01
#: and its gripper keeps its clearance from every sensed box this much beyond the push's end [m]
AIM_MARGIN = 0.005
#: the shortest aimed push [m]
AIM_MIN_LENGTH = 0.02
#: with aimed pushes, placements lie within this of a sensed box [m] (and :attr:`TrialObstacles.room` from all)
AIM_NEAR = 0.25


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

    def placement_ok(self, near: float | None = None) -> Callable[[np.ndarray], bool]:
        """The test of a placement xy (2,) [m, world]: :attr:`room` from every sensed footprint (and, with
        ``near`` [m], within that of one)."""
        clear = clear_of(self.footprints, self.room)
        if near is None or not self.footprints:
            return clear

        def ok(xy: np.ndarray) -> bool:
            return clear(xy) and float(footprint_distance(np.asarray(xy, dtype=float)[None, :2],
                                                          self.footprints)[0]) <= near
        return ok

    def gripper_clear(self, xy: np.ndarray, theta: float, distance: float) -> tuple[np.ndarray, np.ndarray]:
        """Along the push's tool path (from the pre-push pose, extended back, to ``distance`` [m] past ``xy``),
        per 5 mm step, whether the gripper's rectangle there (5 cm to either side of the line, nothing ahead of
        the tool point) keeps the tool's clearance (1.5 cm) from every sensed footprint: (K,) bool, and the
        steps (K,) [m] along the line. The band of :meth:`arm_clear` without its round cap ahead of the tool."""
        st = self.settings
        p = np.asarray(xy, dtype=float).reshape(-1)[:2]
        u = np.array([np.cos(theta), np.sin(theta)])
        n = np.array([-u[1], u[0]])
        t = np.arange(-(st.approach_offset + st.tool_behind), distance + 1e-9, 0.005)
        off = np.linspace(-st.tool_radius, st.tool_radius, 5)  # 2.5 cm apart: no corner fits between them
        pts = p + t[:, None, None] * u + off[None, :, None] * n
        gap = footprint_distance(pts.reshape(-1, 2), self.footprints).reshape(len(t), len(off)).min(axis=1)
        return gap >= st.tool_clearance, t

    def aim(self, rng: np.random.Generator, xy: np.ndarray, object_points: np.ndarray, lengths: tuple[float, float]
            ) -> tuple[float, float] | None:
        """A push (theta [rad], length [m]) from ``xy`` (2,) [m, world] aimed at a sensed box: toward a point drawn
        uniformly inside a footprint drawn uniformly among those the object can reach; its length such that the
        object's front (by its points (N, 3) [m, world]: the extent ahead of ``xy`` plus the extent behind it that
        the tool first closes) ends :data:`AIM_PRESS` inside the box face the line meets. None if no footprint is
        in reach, that length is outside ``lengths`` (lo, hi) [m], or the gripper would not keep clear
        (:meth:`gripper_clear`, :data:`AIM_MARGIN` beyond the push's end)."""
        p = np.asarray(xy, dtype=float).reshape(-1)[:2]
        q = np.asarray(object_points, dtype=float).reshape(-1, 3)[:, :2] - p
        if not self.footprints or len(q) < 3:
            return None
        reach = lengths[1] + 2.0 * float(np.linalg.norm(q, axis=1).max())  # the object's front can get this far
        near = [f for f in self.footprints if float(footprint_distance(p[None], [f])[0]) <= reach]
        if not near:
            return None
        f = near[int(rng.integers(len(near)))]
        local = rng.uniform(-1.0, 1.0, size=2) * np.asarray(f.half)
        c, s_ = np.cos(f.yaw), np.sin(f.yaw)
        target = np.asarray(f.centre) + np.array([c * local[0] - s_ * local[1], s_ * local[0] + c * local[1]])
        theta = float(np.arctan2(target[1] - p[1], target[0] - p[0]))
        u = np.array([np.cos(theta), np.sin(theta)])
        t = np.arange(0.0, float(np.linalg.norm(target - p)) + 1e-9, 0.0025)
        inside = footprint_distance(p + t[:, None] * u, [f]) <= 0.0
        if not inside.any():
            return None
        along = q @ u
        d = float(t[np.argmax(inside)] - along.max() + along.min() + AIM_PRESS)  # along.min() < 0: behind
        if not lengths[0] <= d <= lengths[1]:
            return None
        ok, _ = self.gripper_clear(p, theta, d + AIM_MARGIN)
        return (theta, d) if bool(ok.all()) else None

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


__all__ = ["AGAINST_TRUE_M", "AIM_MARGIN", "AIM_MIN_LENGTH", "AIM_NEAR", "AIM_PRESS", "CLEARANCE", "SKIP_OBSTACLE",
           "TrialObstacles", "contact_counter", "true_labels"]
