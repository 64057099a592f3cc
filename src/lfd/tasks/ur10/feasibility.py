"""What the push planners may use in the UR-10 cell: pushes that start in the pushable region, that a
reachability map allows, and that the arm's closed-form IK can execute (a fast kinematic screen),
optionally kept off the region's rim and the arm's axis (:func:`with_margin`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd.plan.push_graph import Feasibility
from lfd.robots.ur10 import UR10ClosedForm
from lfd.tasks.ur10.cycle import CycleSettings
from lfd.tasks.ur10.push_geometry import in_region, in_region_margins, push_line_reach
from lfd.tasks.ur10.push_primitive import PushCommand
from lfd.tasks.ur10.push_to_config import PLAN_DISTANCES, PushToConfig


def make_feasibility(rmap: Any | None = None, kinematic: Feasibility | None = None) -> Feasibility:
    """The planners' feasibility: the push starts in the pushable region, and the map (if any) and the
    ``kinematic`` screen (if any, :func:`kinematic_feasibility`) allow it."""
    def feasible(start_xy: np.ndarray, theta: np.ndarray, distance: np.ndarray) -> np.ndarray:
        ok = in_region(start_xy)
        if rmap is not None and ok.any():
            ok[ok] = rmap.feasible(np.asarray(start_xy)[ok], np.asarray(theta)[ok])
        if kinematic is not None and ok.any():
            ok[ok] = kinematic(np.asarray(start_xy)[ok], np.asarray(theta)[ok], np.asarray(distance)[ok])
        return ok
    return feasible


#: cell [m] of the planners' kinematic-screen cache (one reach per cell and degree of direction)
SCREEN_CELL_M = 0.01


def planner_feasibility(ctx: Any, config: PushToConfig, rmap: Any | None = None) -> Feasibility:
    """The planners' feasibility for ``config`` in the cell ``ctx``: the pushable region, the reachability
    map ``rmap`` if given, and the kinematic screen (cached per :data:`SCREEN_CELL_M`) unless
    ``config.kinematic_screen`` is off. Build it once per cell and reuse it: the cache is its memory."""
    ahead = max((*PLAN_DISTANCES, *(config.distances or ())))
    screen = kinematic_feasibility(ctx, cache_m=SCREEN_CELL_M, ahead=ahead) if config.kinematic_screen else None
    return make_feasibility(rmap, screen)


def kinematic_feasibility(ctx: Any, *, approach_offset: float | None = None, speed: float | None = None,
                          cache_m: float = 0.0, ahead: float = max(PLAN_DISTANCES)) -> Feasibility:
    """The UR-10's closed-form IK as a fast screen of pushes
    (:func:`~lfd.tasks.ur10.push_geometry.push_line_reach`): the pre-push pose ``approach_offset`` [m]
    behind the object and the push line to ``distance`` past it, from the planner's own IK seeds, at the
    push ``speed`` [m/s] (defaults: those of :class:`~lfd.tasks.ur10.push_primitive.PushCommand` and
    :class:`~lfd.tasks.ur10.cycle.CycleSettings`); lines are sampled out to ``ahead`` [m] past the object
    (a longer push is refused). Exact positions
    (``cache_m`` 0) agree with the motion planner on 99.6-99.7 % of the reachability maps' pushes
    (``experiments/push_feasibility_screen.py``), at 0.13-0.19 ms of CPU per push.
    With ``cache_m`` > 0 the reach is computed once per cell of that size [m] and degree of direction and
    remembered (the planners ask about the same places many times). A context whose arm has no UR-10
    closed form gets no screen (everything passes)."""
    behind = float(PushCommand.approach_offset if approach_offset is None else approach_offset)
    push_speed = float(CycleSettings.push_speed if speed is None else speed)
    cf = UR10ClosedForm.from_ik(ctx.ik)
    z = float(ctx.catalogue.push_z)
    memo: dict[tuple[int, int, int], float] = {}
    deg = np.pi / 180.0

    def reach_of(xy: np.ndarray, th: np.ndarray) -> np.ndarray:
        assert cf is not None
        u = np.stack([np.cos(th), np.sin(th)], axis=1)
        centre = np.column_stack([xy, np.full(len(xy), z)])
        seeds = ctx.push_seeds_batch(np.column_stack([xy - behind * u, centre[:, 2]]))
        return push_line_reach(cf, centre, th, seeds, behind=behind, ahead=ahead, speed=push_speed)

    def feasible(start_xy: np.ndarray, theta: np.ndarray, distance: np.ndarray) -> np.ndarray:
        s = np.atleast_2d(np.asarray(start_xy, dtype=float))[:, :2]
        th = np.broadcast_to(np.asarray(theta, dtype=float), (len(s),))
        d = np.broadcast_to(np.asarray(distance, dtype=float), (len(s),))
        if cf is None or len(s) == 0:
            return np.ones(len(s), dtype=bool)
        if cache_m <= 0:
            return np.asarray(d <= reach_of(s, th) + 1e-9)
        cell = np.round(s / cache_m).astype(int)
        ang = np.round(np.mod(th, 2 * np.pi) / deg).astype(int) % 360
        keys = list(zip(cell[:, 0].tolist(), cell[:, 1].tolist(), ang.tolist(), strict=True))
        todo = list(dict.fromkeys(k for k in keys if k not in memo))  # new keys, in order, once each
        if todo:
            kk = np.array(list(todo), dtype=float)
            for k, r in zip(todo, reach_of(kk[:, :2] * cache_m, kk[:, 2] * deg), strict=True):
                memo[k] = float(r)
        return np.array([memo[k] for k in keys]) >= d - 1e-9
    return feasible


def with_margin(base: Feasibility, here: np.ndarray, margin: float, here_radius: float = 0.03, *,
                arm_margin: float | None = None) -> Feasibility:
    """``base``, and every push that does not start within ``here_radius`` of ``here`` (the object's
    observed position [m, world]) starts at least ``margin`` [m] inside the pushable region's rim and
    ``arm_margin`` (default ``margin``) outside its disc around the arm's axis: the plan's intermediate
    positions keep off the rim and the arm, where a push that lands a few cm off leaves the object with
    no executable push."""
    h = np.asarray(here, dtype=float).reshape(2)
    arm = margin if arm_margin is None else arm_margin

    def feasible(start_xy: np.ndarray, theta: np.ndarray, distance: np.ndarray) -> np.ndarray:
        s = np.atleast_2d(np.asarray(start_xy, dtype=float))
        ok = np.asarray(base(s, theta, distance), dtype=bool).copy()
        far = np.linalg.norm(s[:, :2] - h, axis=1) > here_radius
        ok[far] &= in_region_margins(s[far], margin, arm)
        return ok
    return feasible


__all__ = ["SCREEN_CELL_M", "kinematic_feasibility", "make_feasibility", "planner_feasibility", "with_margin"]
