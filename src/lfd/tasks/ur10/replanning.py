"""The closed loop's decisions between pushes, on vision positions only: the study's travel per push,
which first pushes to exclude after a failure or a revisit, and the push back toward the goal."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from lfd.learn.push_effect import DEFAULT_PUSH_DISTANCE, PushEffectModel
from lfd.plan.push_graph import Feasibility, push_directions
from lfd.plan.push_planner import PlannerConfig
from lfd.tasks.ur10.cycle import plan_cycle_push
from lfd.tasks.ur10.push_geometry import in_region_margins
from lfd.tasks.ur10.push_primitive import LENGTH_INDEPENDENT_SKIPS


def mean_travel(model: PushEffectModel, start_xy: np.ndarray, n: int = 32) -> float:
    """Mean predicted displacement [m] of the study's 10 cm push over ``n`` directions from ``start_xy``."""
    th = push_directions(n)
    d = np.full(n, DEFAULT_PUSH_DISTANCE)
    end = np.asarray(model.predict(np.tile(start_xy[:2], (n, 1)), th, d if model.uses_distance else None))
    return float(np.mean(np.linalg.norm(end.reshape(-1, 2) - start_xy[:2], axis=1)))


def direct_line_count(distance_m: float, travel_m: float) -> int:
    """Pushes along the straight line to the goal: distance over the mean push travel, rounded up."""
    return int(math.ceil(distance_m / travel_m - 1e-9)) if travel_m > 0 else 0


def excluded_after_failure(key: tuple[float, float], reason: str, distances: Sequence[float], *,
                           every_length: bool = False) -> list[tuple[float, float]]:
    """First pushes to exclude after ``key`` (theta, distance) failed for ``reason``: every length of that
    direction when the pre-push pose or approach failed (or ``every_length``), else the push itself and
    its longer versions."""
    th, d = key
    if every_length or reason in LENGTH_INDEPENDENT_SKIPS:
        return [(th, float(x)) for x in distances]
    return [(th, float(x)) for x in distances if x >= d - 1e-9] or [key]


def pushes_taken_near(history: list[tuple[np.ndarray, tuple[float, float]]], xy: npt.ArrayLike,
                      radius: float) -> list[tuple[float, float]]:
    """The planner keys (theta, distance) of the pushes already executed from within ``radius`` [m] of
    ``xy`` (world, vision): coming back there means that push did not work, so the loop's next first push
    from there must differ (this breaks the two-plan cycles near the rim). ``radius`` 0: none."""
    if radius <= 0 or not history:
        return []
    here = np.asarray(xy, dtype=float).reshape(2)
    return [key for start, key in history if float(np.linalg.norm(start - here)) <= radius]


def pushes_by_predicted_end(model: PushEffectModel, xy: npt.ArrayLike, goal: np.ndarray, thetas: npt.ArrayLike,
                            distances: Sequence[float], inside: Callable[[np.ndarray], np.ndarray],
                            spread: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every push (theta [rad], distance [m]) from ``xy`` ranked by where the model predicts it ends: those
    ending ``inside`` (a mask over (N, 2) end points) first, then nearest the goal (with ``spread``: by the
    root expected squared miss of the goal, :func:`~lfd.plan.push_spread.expected_sq_miss`). Returns theta
    (N,), distance (N,) and the ranking (N,) (indices, best first)."""
    thetas, dists = np.asarray(thetas, dtype=float), np.asarray(distances, dtype=float)
    th, d = np.repeat(thetas, len(dists)), np.tile(dists, len(thetas))
    end = np.asarray(model.predict(np.tile(np.asarray(xy, dtype=float).reshape(2), (len(th), 1)), th,
                                   d if model.uses_distance else None), dtype=float).reshape(-1, 2)
    if spread:
        from lfd.plan.push_spread import end_spread, expected_sq_miss

        start = np.tile(np.asarray(xy, dtype=float).reshape(2), (len(th), 1))
        near = np.sqrt(expected_sq_miss(end, goal, end_spread(model, start, th, d)))
    else:
        near = np.linalg.norm(end - goal, axis=1)
    cost = near + np.where(inside(end), 0.0, 10.0)
    return th, d, np.argsort(cost)


def push_back_candidates(ctx: Any, model: PushEffectModel, det: Any, goal: np.ndarray, cfg: PlannerConfig,
                          settings: Any, tries: int, rejected: list[str], arm_margin: float = 0.05,
                          allowed: Feasibility | None = None) -> Iterator[tuple[Any, float, float]]:
    """Executable pushes (plan, theta, distance), best first: predicted end inside the region (5 cm
    inside the rim, ``arm_margin`` off the arm's disc) and nearest the goal; the reasons of unplannable
    ones go to ``rejected``. ``allowed``: only the pushes it passes are tried (e.g. clear of obstacles)."""
    th, d, order = pushes_by_predicted_end(model, det.position[:2], goal, cfg.thetas, cfg.distances,
                                           lambda end: in_region_margins(end, 0.05, arm_margin), cfg.spread)
    if allowed is not None:
        ok = np.asarray(allowed(np.tile(det.position[:2], (len(th), 1)), th, d), dtype=bool)
        order = order[ok[order]]
    dead: set[float] = set()  # directions whose pre-push pose or approach failed (any length fails)
    n = 0
    for k in order:
        if n >= tries:
            return
        if round(float(th[k]), 6) in dead:
            continue
        n += 1
        plan = plan_cycle_push(ctx, det.position[:2], th[k], d[k], settings)
        if plan.success:
            yield plan, float(th[k]), float(d[k])
        else:
            rejected.append(plan.reason)
            if plan.reason in LENGTH_INDEPENDENT_SKIPS:
                dead.add(round(float(th[k]), 6))


__all__ = [
    "direct_line_count",
    "excluded_after_failure",
    "mean_travel",
    "push_back_candidates",
    "pushes_by_predicted_end",
    "pushes_taken_near",
]
