"""Closed-loop pushing to a goal (study 4.4 / 5.3): observe, plan, push once, observe again, replan.

Every decision uses the cameras (the cell's ground-truth fence is up for the whole loop); the true
position is read only to score the result, inside ``cell.scoring()``.

Loop, until the object is within ``tolerance`` of the goal by vision or ``max_pushes`` were made:

1. locate the object with the full-resolution point-cloud vision;
2. plan with the push-effect model (``inverse``: A* backwards over the inverted model, the study's;
   ``forward``: A* with the forward model); the planners' feasibility test is the pushable region
   (every push starts inside it) and, when a reachability map of the object exists, that map;
3. check the first push with the real motion planner (``plan_push``) and execute that one push
   (:func:`lfd.tasks.push_cycle.run_cycle`: push, wait until still by vision); if it cannot be
   planned, or its approach collides (nothing pushed; a knocked object is observed where it is),
   take the best plan that starts with a different push (up to ``max_first_tries`` times).
   Only executed pushes count. Back within ``revisit_radius`` of a position a push was already taken
   from, that push is not taken again as the first one (it led back here: a cycle), unless no other
   plan exists.

An object outside the pushable region (or from where no plan exists) gets a push back: the
executable push whose predicted end lies inside the region and nearest the goal. The first plan
must exist, else the goal is refused (:class:`~lfd.errors.UnreachableError`) before anything moves.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError, UnreachableError
from lfd.learn.push_adaptation import CorrectedPushModel
from lfd.learn.push_effect import (
    DEFAULT_PUSH_DISTANCE,
    MIN_PUSH_DISTANCE,
    PushEffectModel,
    trained_distance_range,
)
from lfd.plan.push_graph import Feasibility, push_directions
from lfd.plan.push_planner import PLANNERS, PlannerConfig, plan_pushes
from lfd.sim import ur10_scene
from lfd.tasks.push_collection import OBJECT_NAMES, SURFACE_NAMES
from lfd.tasks.push_primitive import LENGTH_INDEPENDENT_SKIPS

#: Push lengths the planners try when the model takes the length as an input [m] past the object's centre
#: (the first push is re-aimed on a finer grid between the extremes); only those inside the model's training
#: range are used (:func:`plan_distances`). A push through the centre moves the object by at least its radius
#: plus its slide (5-8 cm); the negative ones stop the tool before the centre, nudges of 1-5 cm.
PLAN_DISTANCES = (-0.04, -0.02, 0.005, 0.02, 0.04, 0.06, 0.08, 0.10, 0.12)


def in_region(xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """(N,) bool: points (N, 2) [m, world] inside the pushable region shrunk by ``margin`` (vectorised
    :func:`lfd.sim.ur10_scene.in_pushable_region`)."""
    p = np.atleast_2d(np.asarray(xy, dtype=float))[:, :2]
    r0 = np.linalg.norm(p - ur10_scene.TABLE_CENTRE, axis=1)
    r1 = np.linalg.norm(p - ur10_scene.ARM_AXIS_XY, axis=1)
    return (r0 <= ur10_scene.PUSHABLE_RADIUS - margin) & (r1 >= ur10_scene.MIN_ARM_DISTANCE + margin)


def region_grid(step: float = 0.1) -> np.ndarray:
    """Points (P, 2) [m, world] of a ``step`` grid inside the pushable region (the planners measure the
    longest push over them)."""
    g = np.arange(-ur10_scene.PUSHABLE_RADIUS, ur10_scene.PUSHABLE_RADIUS + 1e-9, step)
    xx, yy = np.meshgrid(g, g)
    pts = np.stack([xx.ravel(), yy.ravel()], axis=1)
    return pts[in_region(pts)]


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
    """The UR-10's closed-form IK as a fast screen of pushes (:func:`~lfd.robots.ur10.push_line_reach`): the
    pre-push pose ``approach_offset`` [m] behind the object and the push line to ``distance`` past it, from
    the planner's own IK seeds, at the push ``speed`` [m/s] (defaults: those of
    :class:`~lfd.tasks.push_primitive.PushCommand` and :class:`~lfd.tasks.push_cycle.CycleSettings`); lines
    are sampled out to ``ahead`` [m] past the object (a longer push is refused). Exact positions
    (``cache_m`` 0) agree with the motion planner on 99.6-99.7 % of the reachability maps' pushes
    (``experiments/push_feasibility_screen.py``), at 0.13-0.19 ms of CPU per push.
    With ``cache_m`` > 0 the reach is computed once per cell of that size [m] and degree of direction and
    remembered (the planners ask about the same places many times). A context whose arm has no UR-10
    closed form gets no screen (everything passes)."""
    from lfd.robots.ur10 import UR10ClosedForm, push_line_reach
    from lfd.tasks.push_cycle import CycleSettings
    from lfd.tasks.push_primitive import PushCommand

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


def in_region_margins(xy: np.ndarray, rim: float, arm: float) -> np.ndarray:
    """(N,) bool: points (N, 2) [m, world] at least ``rim`` inside the pushable region's outer edge and
    at least ``arm`` farther than :data:`~lfd.sim.ur10_scene.MIN_ARM_DISTANCE` from the arm's axis."""
    p = np.atleast_2d(np.asarray(xy, dtype=float))[:, :2]
    r0 = np.linalg.norm(p - ur10_scene.TABLE_CENTRE, axis=1)
    r1 = np.linalg.norm(p - ur10_scene.ARM_AXIS_XY, axis=1)
    return (r0 <= ur10_scene.PUSHABLE_RADIUS - rim) & (r1 >= ur10_scene.MIN_ARM_DISTANCE + arm)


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


def mean_travel(model: PushEffectModel, start_xy: np.ndarray, n: int = 32) -> float:
    """Mean predicted displacement [m] of the study's 10 cm push over ``n`` directions from ``start_xy``."""
    th = push_directions(n)
    d = np.full(n, DEFAULT_PUSH_DISTANCE)
    end = np.asarray(model.predict(np.tile(start_xy[:2], (n, 1)), th, d if model.uses_distance else None))
    return float(np.mean(np.linalg.norm(end.reshape(-1, 2) - start_xy[:2], axis=1)))


def direct_line_count(distance_m: float, travel_m: float) -> int:
    """Pushes along the straight line to the goal: distance over the mean push travel, rounded up."""
    return int(math.ceil(distance_m / travel_m - 1e-9)) if travel_m > 0 else 0


@dataclass(frozen=True)
class PushToConfig:
    """Options of one closed-loop run. Lengths [m].

    Attributes:
        goal: (x, y) [m, world]; start: where the object is placed first (None: a random placement
            from ``seed``, at least ``min_start_distance`` from the goal).
        planner: ``inverse`` or ``forward``; distances: push lengths the planner tries (None: the
            study's 10 cm, or :func:`plan_distances` if the model uses the length).
        kinematic_screen: the planners only use pushes the UR-10's closed-form IK can execute
            (:func:`kinematic_feasibility`); off: only the pushable region (and a map) bound them.
        adapt_model: plan with the model corrected by the residuals of this run's own executed pushes
            (:class:`~lfd.learn.push_adaptation.CorrectedPushModel`); off: the trained model as it is.
    """

    object: str
    surface: str
    goal: tuple[float, float]
    tolerance: float = 0.03
    max_pushes: int = 10
    planner: str = "inverse"
    seed: int = 0
    start: tuple[float, float] | None = None
    start_yaw: float | None = None
    min_start_distance: float = 0.15
    distances: tuple[float, ...] | None = None
    max_first_tries: int = 10
    region_margin: float = 0.05
    arm_margin: float = 0.10
    push_back_tries: int = 96
    plan_tolerance: float | None = None
    revisit_radius: float = 0.03
    kinematic_screen: bool = True
    adapt_model: bool = False
    match: float = 0.02
    merge: float = 0.01
    max_expansions: int = 5000
    depth_noise_m: float = 0.002
    video: bool = False

    def validate(self) -> PushToConfig:
        if self.object not in OBJECT_NAMES:
            raise InvalidInputError(f"unknown object '{self.object}'. Available objects: {list(OBJECT_NAMES)}")
        if self.surface not in SURFACE_NAMES:
            raise InvalidInputError(f"unknown surface '{self.surface}'. Available surfaces: {list(SURFACE_NAMES)}")
        if self.planner not in PLANNERS:
            raise InvalidInputError(f"unknown planner '{self.planner}'. Available planners: {list(PLANNERS)}")
        if not 0.0 < self.tolerance <= 0.2:
            raise InvalidInputError(f"tolerance must be in (0, 0.2] m, got {self.tolerance}")
        if self.max_pushes < 1 or self.max_first_tries < 1 or self.push_back_tries < 1:
            raise InvalidInputError("max_pushes, max_first_tries and push_back_tries must be >= 1")
        if not (0.0 <= self.region_margin <= 0.2 and 0.0 <= self.arm_margin <= 0.2):
            raise InvalidInputError(f"region_margin and arm_margin must be in [0, 0.2] m, got "
                                    f"{self.region_margin}, {self.arm_margin}")
        if not 0.0 <= self.revisit_radius <= 0.2:
            raise InvalidInputError(f"revisit_radius must be in [0, 0.2] m, got {self.revisit_radius}")
        if self.plan_tolerance is not None and not 0.0 < self.plan_tolerance <= self.tolerance:
            raise InvalidInputError(f"plan_tolerance must be in (0, tolerance] m, got {self.plan_tolerance}")
        goal = np.asarray(self.goal, dtype=float)
        if goal.shape != (2,) or not np.all(np.isfinite(goal)):
            raise InvalidInputError(f"goal: expected two finite numbers X Y [m], got {self.goal}")
        if not in_region(goal)[0]:
            raise UnreachableError(
                f"goal ({goal[0]:.3f}, {goal[1]:.3f}) is outside the pushable region (within "
                f"{ur10_scene.PUSHABLE_RADIUS} m of the table centre and at least {ur10_scene.MIN_ARM_DISTANCE} m "
                f"from the arm's axis at {tuple(ur10_scene.ARM_AXIS_XY)}): no push can end there")
        if self.start is not None and not in_region(np.asarray(self.start, dtype=float))[0]:
            raise InvalidInputError(f"start {self.start} is outside the pushable region")
        if self.distances is not None and not all(MIN_PUSH_DISTANCE <= d <= 0.2 for d in self.distances):
            raise InvalidInputError(f"distances must be in [{MIN_PUSH_DISTANCE}, 0.2] m, got {self.distances}")
        return self


@dataclass(frozen=True)
class PushStepRecord:
    """One executed push of the loop (positions [m, world] by vision; ``true_end`` for scoring)."""

    index: int
    theta: float
    distance: float
    start: list[float]
    predicted_end: list[float]
    end: list[float]
    true_end: list[float]
    plan_pushes: int
    first_tries: int
    rejected: list[str]
    push_back: bool
    outcome: dict[str, Any]
    still: bool
    planning_s: float


@dataclass
class PushToResult:
    """What a closed-loop run did (see the module doc); :meth:`metrics` is its ``metrics.json``."""

    object: str
    surface: str
    planner: str
    model: str
    goal: list[float]
    start_vision: list[float]
    start_true: list[float]
    tolerance: float
    pushes: int
    direct_line: int
    first_plan_pushes: int
    mean_travel_m: float
    final_err_vision_m: float
    final_err_true_m: float
    reached_vision: bool
    reached_true: bool
    stop_reason: str
    wall_s: float
    planning_s: float
    steps: list[PushStepRecord] = field(default_factory=list)
    planned_paths: list[list[list[float]]] = field(default_factory=list)
    track: list[list[float]] = field(default_factory=list)
    true_path: list[list[float]] = field(default_factory=list)

    def metrics(self) -> dict[str, Any]:
        d = asdict(self)
        d["ratio_to_direct"] = self.pushes / self.direct_line if self.direct_line else float("nan")
        return d


def plan_distances(model: PushEffectModel, candidates: Sequence[float] = PLAN_DISTANCES) -> tuple[float, ...]:
    """The push lengths [m] to plan with for ``model``: the study's 10 cm for a model without the length as
    an input; else the ``candidates`` inside the length range of its training data (1 cm of slack), and
    without a recorded range the non-negative ones (a model never shown a nudge is not trusted with one)."""
    if not model.uses_distance:
        return (DEFAULT_PUSH_DISTANCE,)
    rng = trained_distance_range(model)
    lo, hi = (0.0, np.inf) if rng is None else (rng[0] - 0.01, rng[1] + 0.01)
    keep = tuple(float(d) for d in candidates if lo <= d <= hi)
    if not keep:
        raise InvalidInputError(f"{model.name}: no planning push length inside its training range "
                                f"{lo:.3f} .. {hi:.3f} m")
    return keep


def planner_config(config: PushToConfig, model: PushEffectModel) -> PlannerConfig:
    """The planners' settings for ``config`` and ``model`` (push lengths only if the model takes them)."""
    dists = tuple(config.distances) if config.distances is not None else plan_distances(model)
    bounds = (min(dists), max(dists)) if model.uses_distance else (DEFAULT_PUSH_DISTANCE, DEFAULT_PUSH_DISTANCE)
    tol = config.tolerance if config.plan_tolerance is None else config.plan_tolerance
    return PlannerConfig(distances=dists, tolerance=tol, match=config.match, merge=config.merge,
                         max_expansions=config.max_expansions, distance_bounds=bounds,
                         region_points=region_grid())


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
                            distances: Sequence[float], inside: Callable[[np.ndarray], np.ndarray]
                            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every push (theta [rad], distance [m]) from ``xy`` ranked by where the model predicts it ends: those
    ending ``inside`` (a mask over (N, 2) end points) first, then nearest the goal. Returns theta (N,),
    distance (N,) and the ranking (N,) (indices, best first)."""
    thetas, dists = np.asarray(thetas, dtype=float), np.asarray(distances, dtype=float)
    th, d = np.repeat(thetas, len(dists)), np.tile(dists, len(thetas))
    end = np.asarray(model.predict(np.tile(np.asarray(xy, dtype=float).reshape(2), (len(th), 1)), th,
                                   d if model.uses_distance else None), dtype=float).reshape(-1, 2)
    cost = np.linalg.norm(end - goal, axis=1) + np.where(inside(end), 0.0, 10.0)
    return th, d, np.argsort(cost)


def _push_back_candidates(ctx: Any, model: PushEffectModel, det: Any, goal: np.ndarray, cfg: PlannerConfig,
                          settings: Any, tries: int, rejected: list[str], arm_margin: float = 0.05
                          ) -> Iterator[tuple[Any, float, float]]:
    """Executable pushes (plan, theta, distance), best first: predicted end inside the region (5 cm
    inside the rim, ``arm_margin`` off the arm's disc) and nearest the goal; the reasons of unplannable
    ones go to ``rejected``."""
    from lfd.tasks.push_cycle import plan_cycle_push

    th, d, order = pushes_by_predicted_end(model, det.position[:2], goal, cfg.thetas, cfg.distances,
                                           lambda end: in_region_margins(end, 0.05, arm_margin))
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


def run_push_to(ctx: Any, model: PushEffectModel, config: PushToConfig, rng: np.random.Generator, *,
                feasible: Feasibility | None = None, observer: Callable[[Any], None] | None = None,
                on_push: Callable[[int, int], None] | None = None) -> PushToResult:
    """Run the closed loop on a loaded push cell ``ctx`` (:class:`~lfd.tasks.push_collection.TrialContext`)
    whose object is already placed. ``observer``: called every control step (e.g. a video recorder);
    ``on_push(done, max)`` after every push."""
    from lfd.tasks.push_cycle import CycleSettings, plan_cycle_push, run_cycle

    wall0 = time.perf_counter()
    goal = np.asarray(config.goal, dtype=float)
    feas = feasible or planner_feasibility(ctx, config)
    pcfg = planner_config(config, model)
    adapted = CorrectedPushModel(model) if config.adapt_model else None  # learns from this run's own pushes
    plan_model: PushEffectModel = adapted if adapted is not None else model
    settings = CycleSettings()
    cell = ctx.cell
    steps: list[PushStepRecord] = []
    planned: list[list[list[float]]] = []
    track: list[list[float]] = []
    true_path: list[list[float]] = []
    planning_s = 0.0
    stop = ""
    history: list[tuple[np.ndarray, tuple[float, float]]] = []  # (start xy by vision, planner key) per push

    def replan(xy: np.ndarray, exclude: list[tuple[float, float]] | None = None) -> Any:
        """A plan whose intermediate positions keep ``region_margin`` inside the region; without the
        margin if there is none."""
        ex = exclude or []
        if config.region_margin > 0 or config.arm_margin > 0:
            p = plan_pushes(config.planner, plan_model, xy, goal, config=pcfg, exclude_first=ex,
                            feasible=with_margin(feas, xy, config.region_margin, arm_margin=config.arm_margin))
            if p.success:
                return p
        return plan_pushes(config.planner, plan_model, xy, goal, config=pcfg, feasible=feas, exclude_first=ex)

    with cell.ground_truth_fence():
        det = ctx.vision.locate_now(ctx.threshold, rng)
        if not det.found:
            raise UnreachableError(f"the {config.object} is not seen by the cameras: nothing to push")
        with cell.scoring():
            true0 = ctx.true_centre()[0]
        start_vis = det.position.copy()
        travel = mean_travel(model, start_vis)
        direct = direct_line_count(float(np.linalg.norm(start_vis[:2] - goal)), travel)
        t = time.perf_counter()
        plan = replan(start_vis[:2])
        planning_s += time.perf_counter() - t
        if not plan.success:
            raise UnreachableError(f"goal ({goal[0]:.3f}, {goal[1]:.3f}) refused before moving: {plan.reason} "
                                   f"with the {model.name} model and the {config.planner} planner")
        first_count = plan.n_pushes
        true_path.append(true0[:2].tolist())
        track.append([0.0, *start_vis[:2].tolist()])
        t_offset = 0.0
        while True:
            err = float(np.linalg.norm(det.position[:2] - goal))
            if err <= config.tolerance:
                stop = "reached"
                break
            if len(steps) >= config.max_pushes:
                stop = "max_pushes"
                break
            t = time.perf_counter()
            rejected: list[str] = []
            exclude: list[tuple[float, float]] = []
            cyc, theta, dist, n_plan, push_back, tries = None, float("nan"), float("nan"), 0, False, 0
            start_det = det
            if steps:  # replan from the new observation, not repeating a push already taken from here
                taken = pushes_taken_near(history, det.position[:2], config.revisit_radius)
                plan = replan(det.position[:2], taken)
                if taken and not plan.success:
                    plan = replan(det.position[:2])
                exclude = list(taken) if plan.success and taken else []
            while plan.success and plan.pushes and tries < config.max_first_tries:
                tries += 1
                first = plan.pushes[0]
                cand = plan_cycle_push(ctx, det.position[:2], first.theta, first.distance, settings)
                if cand.success:
                    start_det = det
                    c = run_cycle(ctx, det, first.theta, first.distance, rng, settings=settings, plan=cand,
                                  observer=observer)
                    if c.executed:
                        cyc, theta, dist, n_plan = c, first.theta, first.distance, plan.n_pushes
                        planned.append(plan.path.tolist())
                        history.append((det.position[:2].copy(), first.key))
                        break
                    # the approach collided: nothing pushed; whatever it knocked is observed, not undone
                    rejected.append(c.reason)
                    if c.end_detection is not None and c.end_detection.found:
                        if np.linalg.norm(c.end_detection.position[:2] - det.position[:2]) > 0.01:
                            exclude = []  # knocked somewhere else: a new situation
                        det = c.end_detection
                else:
                    rejected.append(cand.reason)
                exclude += excluded_after_failure(first.key, cand.reason if not cand.success else "", pcfg.distances)
                plan = replan(det.position[:2], exclude)
            if cyc is None:  # outside the region, or no executable plan: push back toward the goal
                push_back = True
                for cand, th_b, d_b in _push_back_candidates(ctx, plan_model, det, goal, pcfg, settings,
                                                               config.push_back_tries, rejected,
                                                               config.arm_margin):
                    start_det = det
                    c = run_cycle(ctx, det, th_b, d_b, rng, settings=settings, plan=cand, observer=observer)
                    if c.executed:
                        cyc, theta, dist = c, th_b, d_b
                        break
                    rejected.append(c.reason)
                    if c.end_detection is not None and c.end_detection.found:
                        det = c.end_detection
                if cyc is None:
                    planning_s += time.perf_counter() - t
                    stop = "no_executable_push"
                    break
            d_in = dist if model.uses_distance else None
            predicted = np.asarray(plan_model.predict(start_det.position[:2], theta, d_in), dtype=float).reshape(2)
            if adapted is not None and cyc.end_detection is not None and cyc.end_detection.found:
                adapted.residual.add(start_det.position[:2], theta, dist, model.predict(start_det.position[:2],
                                                                                        theta, d_in), cyc.end[:2])
            dt_plan = time.perf_counter() - t
            planning_s += dt_plan
            for tt, p in zip(cyc.track_time, cyc.track_pos, strict=True):
                if np.all(np.isfinite(p)):
                    track.append([t_offset + float(tt), float(p[0]), float(p[1])])
            t_offset += float(cyc.track_time[-1]) if len(cyc.track_time) else 0.0
            with cell.scoring():
                true_now = ctx.true_centre()[0]
            true_path.append(true_now[:2].tolist())
            oc = asdict(cyc.outcome) if cyc.outcome is not None else {}
            end = cyc.end_detection
            steps.append(PushStepRecord(len(steps), theta, dist, start_det.position[:2].tolist(), predicted.tolist(),
                                        cyc.end[:2].tolist(), true_now[:2].tolist(), n_plan, tries, rejected,
                                        push_back, oc, cyc.still, dt_plan))
            if on_push is not None:
                on_push(len(steps), config.max_pushes)
            if end is None or not end.found:
                stop = "object_lost"
                break
            det = end
        with cell.scoring():
            true1 = ctx.true_centre()[0]
    err_vis = float(np.linalg.norm(det.position[:2] - goal)) if det.found else float("nan")
    err_true = float(np.linalg.norm(true1[:2] - goal))
    return PushToResult(config.object, config.surface, config.planner, model.name, goal.tolist(),
                        start_vis.tolist(), true0.tolist(), config.tolerance, len(steps), direct, first_count,
                        travel, err_vis, err_true, bool(err_vis <= config.tolerance),
                        bool(err_true <= config.tolerance), stop, time.perf_counter() - wall0, planning_s, steps,
                        planned, track, true_path)


def place_start(ctx: Any, config: PushToConfig, rng: np.random.Generator) -> None:
    """Put the arm at home and the object upright at ``config.start`` (or a random placement at least
    ``min_start_distance`` from the goal), at rest: the scene set-up, before the loop."""
    obj = ctx.catalogue
    if config.start is not None:
        xy = np.asarray(config.start, dtype=float)
    else:
        for _ in range(1000):
            xy = ur10_scene.random_object_position(rng, config.object)[:2]
            if np.linalg.norm(xy - np.asarray(config.goal)) >= config.min_start_distance:
                break
    yaw = float(rng.uniform(-np.pi, np.pi)) if config.start_yaw is None else float(config.start_yaw)
    quat = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
    ctx.place(np.array([xy[0], xy[1], obj.rest_z]), quat)
    ctx.settle(0.3)


def make_context(config: PushToConfig) -> Any:
    """A push cell for ``config`` (the collection's :class:`TrialContext`, without image recording)."""
    from lfd.tasks.push_collection import CollectionConfig, TrialContext

    return TrialContext(CollectionConfig(config.object, config.surface, 1, "", seed=config.seed, image_hz=0.0,
                                         depth_noise_m=config.depth_noise_m))


def write_outputs(result: PushToResult, out_dir: str | Path, *, video_frames: list[np.ndarray] | None = None,
                  fps: float = 20.0) -> dict[str, Path]:
    """``metrics.json``, ``paths.png`` (planned vs executed) and, with frames, ``push_to.mp4`` in ``out_dir``."""
    from lfd.io.metrics import write_metrics
    from lfd.viz.push_paths import plot_push_paths

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"metrics": write_metrics(out / "metrics.json", result.metrics()),
             "figure": plot_push_paths(result, out / "paths.png")}
    if video_frames:
        from lfd.viz.video import write_mp4

        paths["video"] = write_mp4(out / "push_to.mp4", video_frames, fps)
    return paths


def push_to(config: PushToConfig, model: PushEffectModel, out_dir: str | Path, *,
            reachability: Any | None = None, on_push: Callable[[int, int], None] | None = None
            ) -> tuple[PushToResult, dict[str, Path]]:
    """Set up the cell, place the object, run the closed loop, write the outputs (see the module doc)."""
    config.validate()
    rng = np.random.default_rng(config.seed)
    ctx = make_context(config)
    try:
        place_start(ctx, config, rng)
        recorder = None
        if config.video:
            from lfd.viz.video import VideoRecorder

            recorder = VideoRecorder(ctx.cell, "side", width=480, height=360, fps=20.0, control_dt=0.01)
            recorder.snapshot()
        result = run_push_to(ctx, model, config, rng, feasible=planner_feasibility(ctx, config, reachability),
                             observer=recorder, on_push=on_push)
        if recorder is not None:
            recorder.snapshot()
        files = write_outputs(result, out_dir, video_frames=recorder.frames if recorder is not None else None)
    finally:
        ctx.close()
    return result, files


__all__ = [
    "PLAN_DISTANCES",
    "PushStepRecord",
    "PushToConfig",
    "PushToResult",
    "direct_line_count",
    "excluded_after_failure",
    "in_region",
    "plan_distances",
    "in_region_margins",
    "make_context",
    "kinematic_feasibility",
    "make_feasibility",
    "planner_feasibility",
    "mean_travel",
    "place_start",
    "pushes_by_predicted_end",
    "pushes_taken_near",
    "planner_config",
    "push_to",
    "region_grid",
    "run_push_to",
    "with_margin",
    "write_outputs",
]
