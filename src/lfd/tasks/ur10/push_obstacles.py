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
- :func:`steady_plan`: a push's joint paths kept slow enough for the servos to hold the tool on its line
  near the obstacles (the push refused when its line needs fast joints, the retreat slowed).
- :func:`clear_first_push`: the push from the observed position, clear of the obstacles, that best lands
  where a plan's first push was to land (the plan's push judged at a graph node may not be clear from here).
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
from lfd.tasks.ur10.push_primitive import PushCommand, PushPlan

#: sensed footprints farther than this from the table centre [m] are out of every push's reach (the pushable
#: region's radius plus the pre-push offset and the longest push, with a margin)
REACH_OF_PUSHES = ur10_scene.PUSHABLE_RADIUS + 0.25
#: the arm's root body: its subtree is every link and the gripper
ARM_ROOT = "ur10_base"


def layout_for(seed: int, n: int, object_name: str, goal: Sequence[float] | None = None,
               start: Sequence[float] | None = None, *, clearance: float = 0.02, crossing: bool = False
               ) -> ObstacleLayout:
    """The seeded layout of ``n`` obstacles that leaves ``object_name`` room at its start and goal (each if
    known). The one definition of a layout: ``push-to``, ``collect pushes``, the environment and ``lfd scene``
    all draw it here (or by :func:`~lfd.sim.obstacles.draw_layout` with the same seed), so one seed gives the
    same boxes in each unless a start or goal without room made ``push-to`` redraw."""
    pts = [np.asarray(p, dtype=float) for p in (start, goal) if p is not None]
    return draw_layout(seed, n, ur10_scene.get_object(object_name).radius, pts, clearance=clearance,
                       crossing=crossing)


def push_to_layout(config: Any) -> ObstacleLayout | None:
    """The layout of a ``push-to`` run (a :class:`~lfd.tasks.ur10.push_to_config.PushToConfig`): its
    ``obstacles`` boxes from its seed, leaving room at its start and goal (None without obstacles)."""
    if config.obstacles <= 0:
        return None
    return layout_for(config.seed, config.obstacles, config.object, config.goal, config.start,
                      clearance=config.obstacle_clearance)


#: the table survey's generator: ``SeedSequence(seed, spawn_key=(SURVEY_KEY,))``, apart from every trial's
#: (``(i,)``, ``(i, 1)``) and the cameras' drift (``(2**31,)``)
SURVEY_KEY = 2**31 + 24


def near_pushes(footprints: Sequence[Footprint]) -> tuple[Footprint, ...]:
    """The footprints within :data:`REACH_OF_PUSHES` of the table centre (the walls' tops, the pillars and the
    parked objects are out of every push's reach)."""
    centre = ur10_scene.TABLE_CENTRE[None]
    return tuple(f for f in footprints if float(footprint_distance(centre, [f])[0]) <= REACH_OF_PUSHES)


def survey_obstacles(ctx: Any, seed: int) -> tuple[Footprint, ...]:
    """The obstacles the four cameras find on the table with the object off it: the object at its parking spot
    by the wall and the arm at home, one full capture drawn from ``SeedSequence(seed, spawn_key=(SURVEY_KEY,))``
    (:func:`~lfd.perception.obstacles.find_obstacles`, the footprints near the pushable region). What the
    collection and the environment know of the boxes: a function of the seed and the scene alone, so every
    worker of a collection finds the same ones. Leaves the object parked (the caller places it)."""
    obj = ctx.catalogue
    x, y = ur10_scene.PARKING[ctx.config.object]
    ctx.place(np.array([x, y, obj.rest_z]), np.array([1.0, 0.0, 0.0, 0.0]))
    rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(SURVEY_KEY,)))
    with ctx.cell.ground_truth_fence():
        cloud = ctx.vision.capture(rng)
        fps = find_obstacles(cloud, table_z=ctx.vision.table_z, object_threshold=ctx.threshold, object_xy=None,
                             object_radius=obj.radius)
    return near_pushes(fps)


def clear_of(footprints: Sequence[Footprint], band: float) -> Callable[[np.ndarray], bool]:
    """A test of positions xy (2,) [m, world]: at least ``band`` [m] from every footprint."""
    fps = tuple(footprints)

    def accept(xy: np.ndarray) -> bool:
        return not fps or float(footprint_distance(np.asarray(xy, dtype=float)[None, :2], fps)[0]) >= band
    return accept


#: an object whose points (by vision, after a push) come this near a sensed footprint [m] ended against it
AGAINST_M = 0.015


def gap_by_vision(points_xyz: npt.ArrayLike, footprints: Sequence[Footprint]) -> float:
    """The smallest distance [m] from the object's points (N, 3) [m, world] (its segmented cloud) to a
    footprint (inf without points or footprints)."""
    p = np.asarray(points_xyz, dtype=float).reshape(-1, 3)
    if not len(p) or not footprints:
        return float("inf")
    return float(footprint_distance(p[:, :2], footprints).min())


def sense_obstacles(ctx: Any, det: Any, rng: np.random.Generator) -> tuple[Footprint, ...]:
    """The obstacles the cameras see now (one full capture), near the pushable region; ``det``: the object's
    detection, whose position and colour are not an obstacle."""
    cloud = ctx.vision.capture(rng)
    xy = det.position[:2] if det.found else None
    fps = find_obstacles(cloud, table_z=ctx.vision.table_z, object_threshold=ctx.threshold, object_xy=xy,
                         object_radius=ctx.catalogue.radius)
    return near_pushes(fps)


def clearance_settings(ctx: Any, clearance: float, spread_k: float, goal: Sequence[float] | None = None,
                       goal_tolerance: float = 0.03) -> ClearanceSettings:
    """The clearance of the cell's object and tool (:class:`~lfd.plan.obstacle_clearance.ClearanceSettings`),
    from the gripper's geometry at the study's 45 deg tool pitch: below 9 cm above the table its fingers reach
    5.0 cm to either side of the push line (the housing 4.4 cm), its front cylinder 9.9 cm and its housing
    12.8 cm behind the tool point (the line's extension of 8 cm plus the 6.5 cm band covers both). A push's
    predicted end keeps the tool's band plus ``clearance`` from every obstacle (short of the goal): an object
    that came to rest nearer could not be pushed along or away without the gripper touching it."""
    tool_radius, tool_clearance = 0.05, 0.015
    return ClearanceSettings(object_radius=float(ctx.catalogue.radius), clearance=clearance, spread_k=spread_k,
                             tool_radius=tool_radius, tool_behind=0.08, tool_clearance=tool_clearance,
                             approach_offset=float(PushCommand.approach_offset),
                             end_room=tool_radius + tool_clearance + clearance,
                             goal=None if goal is None else (float(goal[0]), float(goal[1])),
                             goal_tolerance=goal_tolerance)


#: the servos lag fast joint motion: along a push line whose joints move more than this per control step
#: [rad] the tool left its line by up to 15 cm (by ground truth, in a diagnosis), under 1.5 cm below it
MAX_PUSH_JOINT_STEP = 0.014
#: the retreat (commanded at 0.3 m/s) is slowed to at most this joint step per control step [rad] near
#: obstacles: at 0.012-0.015 rad its tool swung 5-10 cm to the side while still low
MAX_RETREAT_JOINT_STEP = 0.006
#: a push refused because its line needs joints faster than :data:`MAX_PUSH_JOINT_STEP`
SKIP_JOINT_SWEEP = "joint_sweep"


def joint_step(q_path: np.ndarray) -> float:
    """The largest change of any joint between consecutive set-points of ``q_path`` (n, dof) [rad]."""
    q = np.asarray(q_path, dtype=float)
    return float(np.abs(np.diff(q, axis=0)).max(initial=0.0)) if len(q) > 1 else 0.0


def slowed(q_path: np.ndarray, max_step: float) -> np.ndarray:
    """``q_path`` (n, dof) [rad] resampled (linearly, same ends) so that no joint moves more than
    ``max_step`` [rad] per set-point; unchanged if it already does not."""
    q = np.asarray(q_path, dtype=float)
    step = joint_step(q)
    if step <= max_step:
        return q
    n = int(np.ceil((len(q) - 1) * step / max_step - 1e-9)) + 1
    t_old, t_new = np.linspace(0.0, 1.0, len(q)), np.linspace(0.0, 1.0, n)
    return np.column_stack([np.interp(t_new, t_old, q[:, j]) for j in range(q.shape[1])])


def steady_plan(plan: PushPlan, max_push_step: float = MAX_PUSH_JOINT_STEP,
                max_retreat_step: float = MAX_RETREAT_JOINT_STEP) -> tuple[PushPlan, str]:
    """``plan`` with its retreat slowed to ``max_retreat_step`` [rad per control step], and ``""``; or
    ``plan`` and :data:`SKIP_JOINT_SWEEP` if its push line needs joint steps over ``max_push_step`` (slowing
    the push would change what the model predicts)."""
    from dataclasses import replace

    if not plan.success or plan.push is None or plan.retreat is None:
        return plan, ""
    if joint_step(plan.push.q_path) > max_push_step:
        return plan, SKIP_JOINT_SWEEP
    q = slowed(plan.retreat.q_path, max_retreat_step)
    if len(q) == len(plan.retreat.q_path):
        return plan, ""
    t_old, t_new = np.linspace(0.0, 1.0, len(plan.retreat.positions)), np.linspace(0.0, 1.0, len(q))
    pos = np.column_stack([np.interp(t_new, t_old, plan.retreat.positions[:, j]) for j in range(3)])
    return replace(plan, retreat=replace(plan.retreat, q_path=q, positions=pos)), ""


def clear_first_push(model: PushEffectModel, xy: np.ndarray, target: np.ndarray, thetas: npt.ArrayLike,
                     distances: Sequence[float], clear: Feasibility, within: float
                     ) -> tuple[float, float] | None:
    """The push (theta [rad], distance [m]) from ``xy`` (2,) [m, world] that ``clear`` passes and whose
    predicted end is nearest ``target`` (2,) [m, world], if that end is within ``within`` [m] of it."""
    th = np.repeat(np.asarray(thetas, dtype=float), len(distances))
    d = np.tile(np.asarray(distances, dtype=float), len(np.atleast_1d(thetas)))
    s = np.tile(np.asarray(xy, dtype=float).reshape(1, 2), (len(th), 1))
    ok = np.asarray(clear(s, th, d), dtype=bool)
    if not ok.any():
        return None
    end = np.asarray(model.predict(s[ok], th[ok], d[ok] if model.uses_distance else None), dtype=float)
    miss = np.linalg.norm(end.reshape(-1, 2) - np.asarray(target, dtype=float).reshape(2), axis=1)
    k = int(np.argmin(miss))
    return (float(th[ok][k]), float(d[ok][k])) if miss[k] <= within else None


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
    "AGAINST_M",
    "ARM_ROOT",
    "SURVEY_KEY",
    "MAX_PUSH_JOINT_STEP",
    "MAX_RETREAT_JOINT_STEP",
    "SKIP_JOINT_SWEEP",
    "REACH_OF_PUSHES",
    "ContactCounter",
    "clear_first_push",
    "clear_of",
    "gap_by_vision",
    "near_pushes",
    "push_to_layout",
    "survey_obstacles",
    "clearance_settings",
    "free_path_count",
    "free_path_length",
    "layout_for",
    "obstacle_feasibility_for",
    "joint_step",
    "sense_obstacles",
    "slowed",
    "steady_plan",
]
