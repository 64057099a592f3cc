"""Fewest-push plans with a push-effect model: A* backwards over the inversion graph, or forwards (pure numpy).

Both searches cost 1 per push and use the admissible heuristic ``max(0, gap - tolerance) / longest push``
(a push cannot move the object farther than the longest push the model predicts), so the plans have
the fewest pushes the (discretised) model allows. With a model that has a predictive spread
(``predict_std``) and ``PlannerConfig.spread`` on, the push that ends a plan costs ``1 + P(it lands
farther than the tolerance from the goal)`` and the first push is re-aimed by the expected squared miss
(:mod:`lfd.plan.push_spread`); with zero spread the plans are the spread-free ones.

- :func:`plan_inverse` (the study's): A* from the goal over :class:`~lfd.plan.push_graph.PushGraph`
  (the model inverted for every node and direction) until a node lies within ``match`` of the object.
- :func:`plan_forward` (beyond the study): A* from the object with the forward model directly (any
  model, no inversion); states closer than ``merge`` are merged.

Either can exclude first pushes (``exclude_first``: the closed loop's "the best plan that starts
differently" when the first push cannot be executed) and can *aim* the first push: from the object's
actual position, choose the direction and length (fine grids around the planned ones) whose predicted
end is nearest the plan's next node (:func:`aim_push`; with the spread: the smallest expected squared
miss). Feasibility is injected (:data:`~lfd.plan.push_graph.Feasibility`); nothing here knows about MuJoCo.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from lfd.learn.push_effect import DEFAULT_PUSH_DISTANCE, PushEffectModel
from lfd.plan.astar import astar
from lfd.plan.push_graph import (
    BackwardGraph,
    Feasibility,
    PushEdge,
    PushGraph,
    always_feasible,
    longest_push,
    push_directions,
)
from lfd.plan.push_spread import end_spread, expected_sq_miss, miss_probability
from lfd.validation import check_choice

PLANNERS = ("inverse", "forward")


@dataclass(frozen=True)
class PlannedPush:
    """One push of a plan: from ``start`` (2,) [m, world] along ``theta`` [rad] with length ``distance`` [m];
    the model predicts the object at ``end`` (2,) [m, world]."""

    theta: float
    distance: float
    start: np.ndarray
    end: np.ndarray
    planned_theta: float = float("nan")
    planned_distance: float = float("nan")

    @property
    def key(self) -> tuple[float, float]:
        """The push as the search chose it, before aiming: what ``exclude_first`` takes."""
        th = self.theta if np.isnan(self.planned_theta) else self.planned_theta
        d = self.distance if np.isnan(self.planned_distance) else self.planned_distance
        return float(th), float(d)


@dataclass(frozen=True)
class PushPlanResult:
    """A plan from the object to the goal.

    Attributes:
        success: a plan was found (``pushes`` may be empty when the object is already at the goal).
        pushes: the pushes in execution order.
        path: (n + 1, 2) [m, world]: the object, then the planned position after each push (the
            graph's nodes; the first push's own predicted end, from the object's actual position, is
            ``pushes[0].end``).
        planner: ``"inverse"`` or ``"forward"``.
        expanded: A* node expansions.
        reason: why there is no plan.
        longest_push: the heuristic's denominator [m].
    """

    success: bool
    pushes: tuple[PlannedPush, ...]
    path: np.ndarray
    planner: str
    expanded: int = 0
    reason: str = ""
    longest_push: float = float("nan")
    graph_nodes: int = 0

    @property
    def n_pushes(self) -> int:
        return len(self.pushes)

    @property
    def first(self) -> PlannedPush | None:
        return self.pushes[0] if self.pushes else None


@dataclass(frozen=True)
class PlannerConfig:
    """Search settings shared by both planners. Lengths [m], angles [rad].

    Attributes:
        thetas: the push directions (default the study's 32).
        distances: push lengths tried (default the study's 0.10 only; more if the model uses it).
        tolerance: the goal counts as reached within this distance of it.
        match: backward search: a node within this of the object is where the plan starts.
        merge: nodes/states closer than this are merged.
        max_expansions: A* gives up after this many.
        aim: re-aim the first push from the object's actual position (fine direction/length grid).
        aim_span: the re-aimed direction stays within this of the planned one [rad].
        distance_bounds: the aimed length stays inside these [m] (the data's range).
        region_points: (P, 2) points [m, world] over which the longest push is measured.
        length_preference: extra cost per push per 10 cm away from the 10 cm push (tie-break; the
            cost stays >= 1 per push, so the heuristic stays admissible).
        spread: use the model's predictive spread (:mod:`lfd.plan.push_spread`): the final push costs
            ``1 + P(miss > tolerance)``, the first push is aimed by the expected squared miss (no effect
            for a model without ``predict_std``).
    """

    thetas: np.ndarray = field(default_factory=push_directions)
    distances: tuple[float, ...] = (DEFAULT_PUSH_DISTANCE,)
    tolerance: float = 0.03
    match: float = 0.02
    merge: float = 0.01
    max_expansions: int = 20_000
    aim: bool = True
    aim_span: float = np.deg2rad(12.0)
    distance_bounds: tuple[float, float] = (DEFAULT_PUSH_DISTANCE, DEFAULT_PUSH_DISTANCE)
    region_points: np.ndarray | None = None
    length_preference: float = 0.02
    spread: bool = True


def _heuristic_scale(model: PushEffectModel, cfg: PlannerConfig, extra: np.ndarray) -> float:
    pts = extra if cfg.region_points is None else np.vstack([cfg.region_points, extra])
    th = np.repeat(cfg.thetas, len(cfg.distances))
    d = np.tile(np.asarray(cfg.distances, dtype=float), len(cfg.thetas))
    return max(longest_push(model, pts, th, d), 1e-6)


def _predict1(model: PushEffectModel, xy: np.ndarray, theta: np.ndarray, d: np.ndarray) -> np.ndarray:
    out = model.predict(np.tile(xy, (len(theta), 1)), theta, d if model.uses_distance else None)
    return np.asarray(out, dtype=float).reshape(-1, 2)


def aim_push(model: PushEffectModel, start_xy: npt.ArrayLike, target_xy: npt.ArrayLike, theta: float,
             distance: float, *, span: float, distance_bounds: tuple[float, float],
             feasible: Feasibility = always_feasible, n_theta: int = 49, n_distance: int = 17,
             spread: bool = False) -> tuple[float, float, float]:
    """The push (theta [rad], distance [m]) from ``start_xy`` whose predicted end is nearest
    ``target_xy``, searched on a grid of directions within ``span`` of ``theta`` (and of lengths in
    ``distance_bounds`` if the model uses the length); with ``spread``, the one with the smallest expected
    squared miss (:func:`~lfd.plan.push_spread.expected_sq_miss`, the model's predictive spread). Returns
    (theta, distance, miss [m] of the predicted end); the planned push itself is among the candidates, so
    the (expected squared) miss never grows."""
    s = np.asarray(start_xy, dtype=float).reshape(2)
    t = np.asarray(target_xy, dtype=float).reshape(2)
    ths = theta + np.linspace(-span, span, n_theta)
    if model.uses_distance and distance_bounds[1] > distance_bounds[0]:
        ds = np.unique(np.append(np.linspace(*distance_bounds, n_distance), distance))
    else:
        ds = np.array([distance])
    th = np.append(np.repeat(ths, len(ds)), theta)
    d = np.append(np.tile(ds, len(ths)), distance)
    ends = _predict1(model, s, th, d)
    miss = np.linalg.norm(ends - t, axis=1)
    score = expected_sq_miss(ends, t, end_spread(model, np.tile(s, (len(th), 1)), th, d)) if spread else miss
    ok = np.asarray(feasible(np.tile(s, (len(th), 1)), th, d), dtype=bool)
    ok[-1] = True  # the planned push was already judged feasible by the search
    k = int(np.argmin(np.where(ok, score, np.inf)))
    return float(th[k] % (2 * np.pi)), float(d[k]), float(miss[k])


def _finish(model: PushEffectModel, object_xy: np.ndarray, edges: list[tuple[float, float, np.ndarray]],
            cfg: PlannerConfig, feasible: Feasibility) -> tuple[tuple[PlannedPush, ...], np.ndarray]:
    """Pushes in execution order from (theta, d, planned end) triples; the first re-aimed from the object."""
    pushes = []
    pos = object_xy
    for i, (th, d, end) in enumerate(edges):
        th0, d0 = th, d
        if i == 0 and cfg.aim:
            th, d, _ = aim_push(model, pos, end, th, d, span=cfg.aim_span, distance_bounds=cfg.distance_bounds,
                                feasible=feasible, spread=cfg.spread)
        pred = _predict1(model, pos, np.array([th]), np.array([d]))[0] if i == 0 else end
        pushes.append(PlannedPush(float(th), float(d), pos.copy(), pred.copy(), float(th0), float(d0)))
        pos = pred
    path = np.vstack([object_xy] + [e for _, _, e in edges])
    return tuple(pushes), path


def _push_cost(cfg: PlannerConfig) -> Callable[[float], float]:
    """Cost of one push of length ``d`` [m]: 1, plus ``length_preference`` per 10 cm away from the
    study's 10 cm (a tie-break among plans with equally few pushes: the data is densest there)."""
    def cost(d: float) -> float:
        return 1.0 + cfg.length_preference * abs(d - DEFAULT_PUSH_DISTANCE) / 0.1
    return cost


def _final_miss(model: PushEffectModel, cfg: PlannerConfig, start_xy: np.ndarray, theta: np.ndarray,
                distance: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """The extra cost (N,) of pushes that end a plan: ``P(|end - goal| > tolerance)`` under the model's
    predictive spread (zeros with ``cfg.spread`` off; :func:`~lfd.plan.push_spread.miss_probability`)."""
    if not cfg.spread or len(start_xy) == 0:
        return np.zeros(len(start_xy))
    std = end_spread(model, start_xy, theta, distance)
    if not std.any():
        return np.zeros(len(start_xy))
    mean = np.asarray(model.predict(start_xy, theta, distance if model.uses_distance else None),
                      dtype=float).reshape(-1, 2)
    return miss_probability(mean, goal, std, cfg.tolerance)


def _key(theta: float, distance: float) -> tuple[float, float]:
    return round(float(theta) % (2 * np.pi), 6), round(float(distance), 6)


def plan_inverse(model: PushEffectModel, object_xy: npt.ArrayLike, goal_xy: npt.ArrayLike, *,
                 config: PlannerConfig | None = None, feasible: Feasibility | None = None,
                 graph: BackwardGraph | None = None,
                 exclude_first: Iterable[tuple[float, float]] = ()) -> PushPlanResult:
    """The study's planner: A* backwards from the goal over the inversion graph (see the module doc).

    ``graph``: a prebuilt graph to search (default: a :class:`PushGraph` of ``model`` to the goal with
    ``feasible``); ``exclude_first``: (theta, distance) pairs not allowed as the first push.
    """
    cfg = config or PlannerConfig()
    feas = feasible or always_feasible
    obj = np.asarray(object_xy, dtype=float).reshape(2)
    goal = np.asarray(goal_xy, dtype=float).reshape(2)
    if np.linalg.norm(obj - goal) <= cfg.tolerance:
        return PushPlanResult(True, (), obj[None].copy(), "inverse")
    g: BackwardGraph = graph if graph is not None else PushGraph(
        model, goal, thetas=cfg.thetas, distances=cfg.distances, feasible=feas, merge=cfg.merge)
    longest = _heuristic_scale(model, cfg, np.vstack([obj, goal]))
    excluded = {_key(*k) for k in exclude_first}
    cost = _push_cost(cfg)

    # A push whose exact start (the inversion's, before merging into a node) lies within ``match`` of
    # the object leads to the virtual node OBJECT: the search's goal.
    OBJECT = -1

    def neighbours(node: int) -> Iterable[tuple[int, Any, float]]:
        if isinstance(g, PushGraph):  # fast path: the predecessors as arrays
            src, th, d, st = g.predecessor_arrays(node)
            # the pushes into the goal node end the plan: their miss probability (0 without a spread)
            extra = _final_miss(model, cfg, st, th, d, goal) if node == 0 else np.zeros(len(src))
            near = np.flatnonzero(np.linalg.norm(st - obj, axis=1) <= cfg.match)
            for k in near:
                e = PushEdge(int(src[k]), node, float(th[k]), float(d[k]), (float(st[k, 0]), float(st[k, 1])))
                if not (excluded and _key(e.theta, e.distance) in excluded):
                    yield OBJECT, e, cost(e.distance) + float(extra[k])
            for a, b, c, x in zip(src.tolist(), th.tolist(), d.tolist(), extra.tolist(), strict=True):
                yield a, (a, node, b, c), cost(c) + x
            return
        preds = list(g.predecessors(node))
        extra = (_final_miss(model, cfg, np.array([e.start_xy(g) for e in preds]).reshape(-1, 2),
                             np.array([e.theta for e in preds]), np.array([e.distance for e in preds]), goal)
                 if node == 0 else np.zeros(len(preds)))
        for e, x in zip(preds, extra.tolist(), strict=True):
            at_object = bool(np.linalg.norm(e.start_xy(g) - obj) <= cfg.match)
            if at_object and not (excluded and _key(e.theta, e.distance) in excluded):
                yield OBJECT, e, cost(e.distance) + x
            yield e.source, e, cost(e.distance) + x

    def h(node: int) -> float:
        if node == OBJECT:
            return 0.0
        return max(0.0, float(np.linalg.norm(g.position(node) - obj)) - cfg.match) / longest

    res = astar(0, lambda n: n == OBJECT, neighbours, h, max_expansions=cfg.max_expansions)
    size = len(g) if isinstance(g, PushGraph) else 0
    if not res.success:
        return PushPlanResult(False, (), obj[None].copy(), "inverse", res.expanded,
                              f"no plan from ({obj[0]:.3f}, {obj[1]:.3f}) to ({goal[0]:.3f}, {goal[1]:.3f}): "
                              f"{res.reason}", longest, size)
    # the search ran goal -> object; the actions reversed are the pushes object -> goal
    acts = [a if isinstance(a, PushEdge) else PushEdge(*a) for a in res.actions]
    edges = [(e.theta, e.distance, g.position(e.target)) for e in reversed(acts)]
    pushes, path = _finish(model, obj, edges, cfg, feas)
    return PushPlanResult(True, pushes, path, "inverse", res.expanded, "", longest, size)


def plan_forward(model: PushEffectModel, object_xy: npt.ArrayLike, goal_xy: npt.ArrayLike, *,
                 config: PlannerConfig | None = None, feasible: Feasibility | None = None,
                 exclude_first: Iterable[tuple[float, float]] = ()) -> PushPlanResult:
    """A* forwards from the object with the forward model (see the module doc). Every push's predicted
    end must pass ``feasible`` as a start too (the next push has to be executable from there) except
    the last, which only has to be within ``tolerance`` of the goal."""
    cfg = config or PlannerConfig()
    feas = feasible or always_feasible
    obj = np.asarray(object_xy, dtype=float).reshape(2)
    goal = np.asarray(goal_xy, dtype=float).reshape(2)
    if np.linalg.norm(obj - goal) <= cfg.tolerance:
        return PushPlanResult(True, (), obj[None].copy(), "forward")
    longest = _heuristic_scale(model, cfg, np.vstack([obj, goal]))
    th = np.repeat(cfg.thetas, len(cfg.distances))
    d = np.tile(np.asarray(cfg.distances, dtype=float), len(cfg.thetas))
    excluded = {_key(*k) for k in exclude_first}
    cost = _push_cost(cfg)
    pos: list[np.ndarray] = [obj]
    cells: dict[tuple[int, int], int] = {}

    def cell(xy: np.ndarray) -> tuple[int, int]:
        return int(np.floor(xy[0] / cfg.merge)), int(np.floor(xy[1] / cfg.merge))

    def is_goal(n: int) -> bool:
        return bool(np.linalg.norm(pos[n] - goal) <= cfg.tolerance)

    def neighbours(n: int) -> Iterable[tuple[int, tuple[float, float], float]]:
        here = pos[n]
        ok = np.asarray(feas(np.tile(here, (len(th), 1)), th, d), dtype=bool)
        if n == 0 and excluded:
            ok &= np.array([_key(a, b) not in excluded for a, b in zip(th, d, strict=True)])
        if not ok.any():
            return
        ends = _predict1(model, here, th[ok], d[ok])
        at_goal = np.linalg.norm(ends - goal, axis=1) <= cfg.tolerance
        # an end that is not the goal must be a start from which some push is feasible
        cont = np.asarray(feas(ends, th[ok], d[ok]), dtype=bool) | at_goal
        # a push that ends the plan costs its miss probability on top (0 without a spread)
        extra = np.zeros(len(ends))
        if at_goal.any():
            extra[at_goal] = _final_miss(model, cfg, np.tile(here, (int(at_goal.sum()), 1)), th[ok][at_goal],
                                         d[ok][at_goal], goal)
        for a, b, e, c, x in zip(th[ok], d[ok], ends, cont, extra, strict=True):
            if not c:
                continue
            key = cell(e)
            m = cells.get(key)
            if m is None:
                m = len(pos)
                pos.append(e)
                cells[key] = m
            yield m, (float(a), float(b)), cost(b) + float(x)

    def h(n: int) -> float:
        return max(0.0, float(np.linalg.norm(pos[n] - goal)) - cfg.tolerance) / longest

    res = astar(0, is_goal, neighbours, h, max_expansions=cfg.max_expansions)
    if not res.success:
        return PushPlanResult(False, (), obj[None].copy(), "forward", res.expanded,
                              f"no plan from ({obj[0]:.3f}, {obj[1]:.3f}) to ({goal[0]:.3f}, {goal[1]:.3f}): "
                              f"{res.reason}", longest, len(pos))
    states = list(res.states)
    # the first push is aimed at the next state, or at the goal itself when it is the only push
    edges = [(a, b, pos[s] if i < len(states) - 2 else goal)
             for i, ((a, b), s) in enumerate(zip(res.actions, states[1:], strict=True))]
    pushes, path = _finish(model, obj, edges, cfg, feas)
    return PushPlanResult(True, pushes, path, "forward", res.expanded, "", longest, len(pos))


def plan_pushes(planner: str, model: PushEffectModel, object_xy: npt.ArrayLike, goal_xy: npt.ArrayLike, *,
                config: PlannerConfig | None = None, feasible: Feasibility | None = None,
                exclude_first: Iterable[tuple[float, float]] = ()) -> PushPlanResult:
    """Dispatch to :func:`plan_inverse` or :func:`plan_forward` by name (one of :data:`PLANNERS`)."""
    plan = {"inverse": plan_inverse, "forward": plan_forward}[check_choice(planner, PLANNERS, "planner")]
    return plan(model, object_xy, goal_xy, config=config, feasible=feasible, exclude_first=exclude_first)


__all__ = [
    "PLANNERS",
    "PlannedPush",
    "PlannerConfig",
    "PushPlanResult",
    "aim_push",
    "plan_forward",
    "plan_inverse",
    "plan_pushes",
]
