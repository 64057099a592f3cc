"""Closed-loop pushing to a goal (study 4.4 / 5.3): observe, plan, push once, observe again, replan.

Every decision uses the cameras (the cell's ground-truth fence is up for the whole loop); the true
position is read only to score the result, inside ``cell.scoring()``.

Loop, until the object is within ``tolerance`` of the goal by vision or ``max_pushes`` were made:

1. locate the object with the full-resolution point-cloud vision;
2. plan with the push-effect model (``inverse``: A* backwards over the inverted model, the study's;
   ``forward``: A* with the forward model); the planners' feasibility test is the pushable region
   (every push starts inside it) and, when a reachability map of the object exists, that map;
3. check the first push with the real motion planner (``plan_push``) and execute that one push
   (:func:`lfd.tasks.ur10.cycle.run_cycle`: push, wait until still by vision); if it cannot be
   planned, or its approach collides (nothing pushed; a knocked object is observed where it is),
   take the best plan that starts with a different push (up to ``max_first_tries`` times).
   Only executed pushes count. Back within ``revisit_radius`` of a position a push was already taken
   from, that push is not taken again as the first one (it led back here: a cycle), unless no other
   plan exists.

An object outside the pushable region (or from where no plan exists) gets a push back: the
executable push whose predicted end lies inside the region and nearest the goal. The first plan
must exist, else the goal is refused (:class:`~lfd.errors.UnreachableError`) before anything moves.

The loop stops with one of :data:`STOP_REASONS`. The planners' feasibility is
:mod:`lfd.tasks.ur10.feasibility`, the options :mod:`lfd.tasks.ur10.push_to_config`, the decisions
between pushes :mod:`lfd.tasks.ur10.replanning`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import UnreachableError
from lfd.learn.push_adaptation import CorrectedPushModel
from lfd.learn.push_effect import PushEffectModel
from lfd.plan.push_graph import Feasibility
from lfd.plan.push_planner import PushPlanResult, plan_pushes
from lfd.sim import ur10_scene
from lfd.tasks.ur10.cell import PushCell, PushCellConfig
from lfd.tasks.ur10.cycle import CycleResult, CycleSettings, plan_cycle_push, run_cycle
from lfd.tasks.ur10.feasibility import planner_feasibility, with_margin
from lfd.tasks.ur10.push_experience import PushExperience
from lfd.tasks.ur10.push_obstacles import (
    ContactCounter,
    clear_first_push,
    clearance_settings,
    free_path_count,
    free_path_length,
    obstacle_feasibility_for,
    push_to_layout,
    sense_obstacles,
    steady_plan,
)
from lfd.tasks.ur10.push_to_config import PushToConfig, planner_config
from lfd.tasks.ur10.replanning import (
    direct_line_count,
    excluded_after_failure,
    mean_travel,
    push_back_candidates,
    pushes_taken_near,
)

#: Why the loop stopped: within ``tolerance`` of the goal by vision; ``max_pushes`` pushes made; no
#: executable push from where the object is (not even a push back); the object not seen after a push.
STOP_REACHED = "reached"
STOP_MAX_PUSHES = "max_pushes"
STOP_NO_PUSH = "no_executable_push"
STOP_OBJECT_LOST = "object_lost"
STOP_REASONS = (STOP_REACHED, STOP_MAX_PUSHES, STOP_NO_PUSH, STOP_OBJECT_LOST)
#: a planned push refused from where the object is because it would sweep it or the arm into a sensed obstacle
SKIP_OBSTACLE = "obstacle"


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
    # obstacles (none without --obstacles): sensed footprints (what the planner knew), the true boxes and the
    # contacts with them (ground truth, for scoring), the shortest obstacle-free path by the true boxes
    avoid_obstacles: bool = True
    obstacles_sensed: list[dict[str, Any]] = field(default_factory=list)
    obstacles_true: list[dict[str, Any]] = field(default_factory=list)
    obstacle_layout_redraws: list[str] = field(default_factory=list)
    object_obstacle_contact_steps: int = 0
    arm_obstacle_contact_steps: int = 0
    free_path_m: float = float("nan")
    free_path_count: int = 0
    # why the last attempt found no executable push (the rejected pushes' reasons; empty otherwise)
    stop_rejected: list[str] = field(default_factory=list)

    def metrics(self) -> dict[str, Any]:
        d = asdict(self)
        d["ratio_to_direct"] = self.pushes / self.direct_line if self.direct_line else float("nan")
        return d


@dataclass
class _Attempt:
    """One step of the loop being decided: the latest observation ``det`` (a collided approach may have
    moved the object), where the executed push started, the rejected pushes' reasons."""

    det: Any
    start_det: Any
    rejected: list[str] = field(default_factory=list)
    cycle: CycleResult | None = None
    theta: float = float("nan")
    distance: float = float("nan")
    n_plan: int = 0
    tries: int = 0
    push_back: bool = False


class _PushToLoop:
    """The closed loop's state and steps (see the module doc): plan, try the plan's first pushes, push
    back, record. Decisions read vision only; the truth is read in ``cell.scoring()`` for the record."""

    def __init__(self, ctx: PushCell, model: PushEffectModel, config: PushToConfig, rng: np.random.Generator,
                 feasible: Feasibility | None, observer: Callable[[Any], None] | None,
                 experience: PushExperience | None = None) -> None:
        self.ctx, self.config, self.rng, self.observer = ctx, config, rng, observer
        self.experience = experience  # learning by doing: plan with the model learned from every push so far
        self.model = experience.model() if experience is not None else model
        self.goal = np.asarray(config.goal, dtype=float)
        self.feas = feasible or planner_feasibility(ctx, config)
        self.pcfg = planner_config(config, self.model)
        # learns from this run's own pushes
        self.adapted = CorrectedPushModel(self.model) if config.adapt_model else None
        self.plan_model: PushEffectModel = self.adapted if self.adapted is not None else self.model
        self.settings = CycleSettings()
        self.steps: list[PushStepRecord] = []
        self.planned: list[list[list[float]]] = []
        self.track: list[list[float]] = []
        self.true_path: list[list[float]] = []
        self.planning_s = 0.0
        self.history: list[tuple[np.ndarray, tuple[float, float]]] = []  # (start xy by vision, key) per push
        self.t_offset = 0.0
        self.footprints: tuple[Any, ...] = ()  # the obstacles sensed before the first plan
        self.clearance = clearance_settings(ctx, config.obstacle_clearance, config.obstacle_spread_k,
                                            goal=config.goal, goal_tolerance=config.tolerance)

    def avoiding(self, base: Feasibility, room: bool = False) -> Feasibility:
        """``base`` with the sensed obstacles kept clear (``base`` itself without obstacles or when ignoring them);
        ``room``: every push's predicted end also leaves the gripper room for the next push."""
        if not self.footprints or not self.config.avoid_obstacles:
            return base
        st = self.clearance if room else replace(self.clearance, end_room=0.0)
        return obstacle_feasibility_for(base, self.plan_model, self.footprints, st)

    def clear_of_obstacles(self, xy: np.ndarray, theta: float, distance: float) -> bool:
        """The push from ``xy`` (2,) [m, world] keeps the object's band and the tool's line clear of the sensed
        obstacles (always, without obstacles or when ignoring them)."""
        clear = self.avoiding(lambda s, th, d: np.ones(len(np.atleast_2d(s)), dtype=bool))
        return bool(clear(np.asarray(xy, dtype=float).reshape(1, 2), np.array([theta]), np.array([distance]))[0])

    @property
    def steady(self) -> bool:
        """Near sensed obstacles (when avoiding them) the push lines must not need fast joints and the
        retreat is slowed (:func:`~lfd.tasks.ur10.push_obstacles.steady_plan`)."""
        return bool(self.footprints) and self.config.avoid_obstacles

    def clear_alternative(self, xy: np.ndarray, plan: PushPlanResult) -> tuple[float, float] | None:
        """The push from ``xy`` clear of the sensed obstacles that lands nearest the plan's next position
        (within the planner's ``match``), or None."""
        clear = self.avoiding(self.feas)
        return clear_first_push(self.plan_model, xy, plan.path[1], self.pcfg.thetas, self.pcfg.distances, clear,
                                self.pcfg.match)

    def replan(self, xy: np.ndarray, exclude: list[tuple[float, float]] | None = None) -> PushPlanResult:
        """A plan whose intermediate positions keep ``region_margin`` inside the region; without the
        margin if there is none. Among sensed obstacles (when avoiding them) a plan whose pushes all end with
        room for the gripper is tried first."""
        if self.footprints and self.config.avoid_obstacles:
            p = self._replan(xy, exclude, room=True)
            if p.success:
                return p
        return self._replan(xy, exclude)

    def _replan(self, xy: np.ndarray, exclude: list[tuple[float, float]] | None = None,
                room: bool = False) -> PushPlanResult:
        c, ex = self.config, exclude or []
        if c.region_margin > 0 or c.arm_margin > 0:
            p = plan_pushes(c.planner, self.plan_model, xy, self.goal, config=self.pcfg, exclude_first=ex,
                            feasible=self.avoiding(with_margin(self.feas, xy, c.region_margin,
                                                               arm_margin=c.arm_margin), room))
            if p.success:
                return p
        return plan_pushes(c.planner, self.plan_model, xy, self.goal, config=self.pcfg,
                           feasible=self.avoiding(self.feas, room), exclude_first=ex)

    def first_plan(self, det: Any) -> tuple[PushPlanResult, np.ndarray]:
        """The plan from the first observation ``det`` and the true start (3,) [m, world] for scoring;
        :class:`~lfd.errors.UnreachableError` before anything moves if the object is not seen or no
        plan exists."""
        c, goal, ctx = self.config, self.goal, self.ctx
        if not det.found:
            raise UnreachableError(f"the {c.object} is not seen by the cameras (off the table or hidden): nothing to "
                                   "push; expected it on the table, inside the pushable region")
        with ctx.cell.scoring():
            true0 = ctx.true_centre()[0]
        t = time.perf_counter()
        if c.obstacles > 0:  # told how many were placed, never where: the cameras find them
            from lfd.plan.obstacle_clearance import goal_clearance_reason

            self.footprints = sense_obstacles(ctx, det, self.rng)
            why = goal_clearance_reason(goal, self.footprints, self.clearance.object_band) \
                if c.avoid_obstacles else ""
            if why:
                raise UnreachableError(f"goal ({goal[0]:.3f}, {goal[1]:.3f}) refused before moving: {why}")
        plan = self.replan(det.position.copy()[:2])
        self.planning_s += time.perf_counter() - t
        if not plan.success:
            around = f" (no obstacle-free path around the {len(self.footprints)} obstacles sensed)" \
                if self.footprints and c.avoid_obstacles else ""
            raise UnreachableError(f"goal ({goal[0]:.3f}, {goal[1]:.3f}) refused before moving: {plan.reason}{around} "
                                   f"with the {self.model.name} model and the {c.planner} planner")
        self.true_path.append(true0[:2].tolist())
        self.track.append([0.0, *det.position[:2].tolist()])
        return plan, true0

    def stop_reason(self, det: Any) -> str:
        """:data:`STOP_REACHED` or :data:`STOP_MAX_PUSHES` if the loop ends here, else ``""``."""
        if float(np.linalg.norm(det.position[:2] - self.goal)) <= self.config.tolerance:
            return STOP_REACHED
        if len(self.steps) >= self.config.max_pushes:
            return STOP_MAX_PUSHES
        return ""

    def replan_here(self, det: Any) -> tuple[PushPlanResult, list[tuple[float, float]]]:
        """A plan from the new observation that does not repeat a push already taken from here (unless
        there is no other), and the first pushes it excludes."""
        taken = pushes_taken_near(self.history, det.position[:2], self.config.revisit_radius)
        plan = self.replan(det.position[:2], taken)
        if taken and not plan.success:
            plan = self.replan(det.position[:2])
        return plan, (list(taken) if plan.success and taken else [])

    def try_first_pushes(self, att: _Attempt, plan: PushPlanResult, exclude: list[tuple[float, float]]) -> None:
        """Execute the plan's first push; if it cannot be planned or its approach collides, replan
        without it (up to ``max_first_tries`` plans)."""
        while plan.success and plan.pushes and att.tries < self.config.max_first_tries:
            att.tries += 1
            det = att.det
            first = plan.pushes[0]
            theta, dist = first.theta, first.distance
            if not self.clear_of_obstacles(det.position[:2], theta, dist):
                # the search judged the push at a graph node up to ``match`` away: from here it is not clear;
                # the clear push from here that lands nearest the plan's next position, else replan without it
                alt = self.clear_alternative(det.position[:2], plan)
                if alt is None:
                    att.rejected.append(SKIP_OBSTACLE)
                    exclude += [first.key]
                    plan = self.replan(det.position[:2], exclude)
                    continue
                theta, dist = alt
            cand = plan_cycle_push(self.ctx, det.position[:2], theta, dist, self.settings)
            if cand.success and self.steady:
                cand, why = steady_plan(cand)
                if why:
                    cand = replace(cand, success=False, reason=why)
            if cand.success:
                att.start_det = det
                c = run_cycle(self.ctx, det, theta, dist, self.rng, settings=self.settings,
                              plan=cand, observer=self.observer)
                if c.executed:
                    att.cycle, att.theta, att.distance, att.n_plan = c, theta, dist, plan.n_pushes
                    self.planned.append(plan.path.tolist())
                    self.history.append((det.position[:2].copy(), first.key))
                    return
                # the approach collided: nothing pushed; whatever it knocked is observed, not undone
                att.rejected.append(c.reason)
                if c.end_detection is not None and c.end_detection.found:
                    if np.linalg.norm(c.end_detection.position[:2] - det.position[:2]) > 0.01:
                        exclude = []  # knocked somewhere else: a new situation
                    att.det = c.end_detection
            else:
                att.rejected.append(cand.reason)
            exclude += excluded_after_failure(first.key, cand.reason if not cand.success else "",
                                              self.pcfg.distances)
            plan = self.replan(att.det.position[:2], exclude)

    def push_back(self, att: _Attempt) -> None:
        """Outside the region, or no executable plan: the best executable push toward the goal."""
        att.push_back = True
        det = att.det
        clear = self.avoiding(lambda s, th, d: np.ones(len(np.atleast_2d(s)), dtype=bool))
        for cand, th_b, d_b in push_back_candidates(self.ctx, self.plan_model, det, self.goal, self.pcfg,
                                                    self.settings, self.config.push_back_tries, att.rejected,
                                                    self.config.arm_margin,
                                                    allowed=clear if self.footprints else None):
            if self.steady:
                cand, why = steady_plan(cand)
                if why:
                    att.rejected.append(why)
                    continue
            att.start_det = att.det
            c = run_cycle(self.ctx, att.det, th_b, d_b, self.rng, settings=self.settings, plan=cand,
                          observer=self.observer)
            if c.executed:
                att.cycle, att.theta, att.distance = c, th_b, d_b
                return
            att.rejected.append(c.reason)
            if c.end_detection is not None and c.end_detection.found:
                att.det = c.end_detection

    def record(self, att: _Attempt, t0: float) -> None:
        """The executed push's step record (prediction, tracking, the true end for scoring); the
        adapted model learns its residual. ``t0``: when deciding this push began (perf_counter) [s]."""
        cyc, start_det, theta, dist = att.cycle, att.start_det, att.theta, att.distance
        assert cyc is not None
        model = self.model
        d_in = dist if model.uses_distance else None
        predicted = np.asarray(self.plan_model.predict(start_det.position[:2], theta, d_in), dtype=float).reshape(2)
        if self.adapted is not None and cyc.end_detection is not None and cyc.end_detection.found:
            self.adapted.residual.add(start_det.position[:2], theta, dist,
                                      model.predict(start_det.position[:2], theta, d_in), cyc.end[:2])
        dt_plan = time.perf_counter() - t0
        self.planning_s += dt_plan
        for tt, p in zip(cyc.track_time, cyc.track_pos, strict=True):
            if np.all(np.isfinite(p)):
                self.track.append([self.t_offset + float(tt), float(p[0]), float(p[1])])
        self.t_offset += float(cyc.track_time[-1]) if len(cyc.track_time) else 0.0
        with self.ctx.cell.scoring():
            true_now = self.ctx.true_centre()[0]
        if self.experience is not None:  # the push becomes data; the next plan uses the updated model
            self.experience.record(cyc, np.asarray(self.true_path[-1]), true_now[:2], goal=tuple(self.goal),
                                   seed=self.config.seed)
            self.plan_model = self.model = self.experience.model()
        self.true_path.append(true_now[:2].tolist())
        oc = asdict(cyc.outcome) if cyc.outcome is not None else {}
        self.steps.append(PushStepRecord(len(self.steps), theta, dist, start_det.position[:2].tolist(),
                                         predicted.tolist(), cyc.end[:2].tolist(), true_now[:2].tolist(),
                                         att.n_plan, att.tries, att.rejected, att.push_back, oc, cyc.still,
                                         dt_plan))


def run_push_to(ctx: PushCell, model: PushEffectModel, config: PushToConfig, rng: np.random.Generator, *,
                feasible: Feasibility | None = None, observer: Callable[[Any], None] | None = None,
                on_push: Callable[[int, int], None] | None = None,
                experience: PushExperience | None = None) -> PushToResult:
    """Run the closed loop on a loaded push cell ``ctx`` (:class:`~lfd.tasks.ur10.cell.PushCell`) whose
    object is already placed. ``observer``: called every control step (e.g. a video recorder);
    ``on_push(done, max)`` after every push; ``experience``: record every executed push there and plan with
    the model learned from it (``model`` is then unused: the experience's prior takes its place)."""
    wall0 = time.perf_counter()
    counter = ContactCounter(ctx, ctx.config.obstacles, observer)  # ground truth, for scoring only
    loop = _PushToLoop(ctx, model, config, rng, feasible, counter, experience)
    goal, cell = loop.goal, ctx.cell
    with cell.ground_truth_fence():
        det = ctx.vision.locate_now(ctx.threshold, rng)
        plan, true0 = loop.first_plan(det)
        start_vis = det.position.copy()
        travel = mean_travel(loop.model, start_vis)
        direct = direct_line_count(float(np.linalg.norm(start_vis[:2] - goal)), travel)
        first_count = plan.n_pushes
        stop_rejected: list[str] = []
        while True:
            stop = loop.stop_reason(det)
            if stop:
                break
            t = time.perf_counter()
            exclude: list[tuple[float, float]] = []
            if loop.steps:  # replan from the new observation, not repeating a push already taken from here
                plan, exclude = loop.replan_here(det)
            att = _Attempt(det, det)
            loop.try_first_pushes(att, plan, exclude)
            if att.cycle is None:
                loop.push_back(att)
            det = att.det
            if att.cycle is None:
                loop.planning_s += time.perf_counter() - t
                stop = STOP_NO_PUSH
                stop_rejected = list(att.rejected)
                break
            loop.record(att, t)
            if on_push is not None:
                on_push(len(loop.steps), config.max_pushes)
            end = att.cycle.end_detection
            if end is None or not end.found:
                stop = STOP_OBJECT_LOST
                break
            det = end
        with cell.scoring():
            true1 = ctx.true_centre()[0]
            boxes = [b.footprint() for b in ctx.config.obstacles]
            free_m = free_path_length(true0[:2], goal, boxes, loop.clearance.object_band) if boxes else float("nan")
    result_stop_rejected = stop_rejected if stop == STOP_NO_PUSH else []
    err_vis = float(np.linalg.norm(det.position[:2] - goal)) if det.found else float("nan")
    err_true = float(np.linalg.norm(true1[:2] - goal))
    return PushToResult(config.object, config.surface, config.planner, loop.model.name, goal.tolist(),
                        start_vis.tolist(), true0.tolist(), config.tolerance, len(loop.steps), direct, first_count,
                        travel, err_vis, err_true, bool(err_vis <= config.tolerance),
                        bool(err_true <= config.tolerance), stop, time.perf_counter() - wall0, loop.planning_s,
                        loop.steps, loop.planned, loop.track, loop.true_path, config.avoid_obstacles,
                        [f.as_dict() for f in loop.footprints], [b.as_dict() for b in ctx.config.obstacles], [],
                        counter.object_steps, counter.arm_steps, free_m, free_path_count(free_m, travel),
                        result_stop_rejected)


def place_start(ctx: PushCell, config: PushToConfig, rng: np.random.Generator) -> None:
    """Put the arm at home and the object upright at ``config.start`` (or a random placement at least
    ``min_start_distance`` from the goal), at rest: the scene set-up, before the loop."""
    obj = ctx.catalogue
    if config.start is not None:
        xy = np.asarray(config.start, dtype=float)
    else:
        from lfd.sim.obstacles import layout_room_reason

        for _ in range(1000):  # set-up: the placement keeps clear of the boxes it placed
            xy = ur10_scene.random_object_position(rng, config.object)[:2]
            if np.linalg.norm(xy - np.asarray(config.goal)) >= config.min_start_distance and not \
                    layout_room_reason(ctx.config.obstacles, obj.radius, [xy, config.goal]):
                break
    yaw = float(rng.uniform(-np.pi, np.pi)) if config.start_yaw is None else float(config.start_yaw)
    quat = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
    ctx.place(np.array([xy[0], xy[1], obj.rest_z]), quat)
    ctx.settle(0.3)


def make_push_cell(config: PushToConfig, layout: Any | None = None) -> PushCell:
    """The push cell for ``config`` (its object and surface, its depth noise) with the obstacles of ``layout``
    (an :class:`~lfd.sim.obstacles.ObstacleLayout`; none: the study's scene)."""
    boxes = tuple(layout.boxes) if layout is not None else ()
    return PushCell(PushCellConfig(config.object, config.surface, seed=config.seed,
                                   depth_noise_m=config.depth_noise_m, obstacles=boxes))


def write_outputs(result: PushToResult, out_dir: str | Path, *, video: Path | None = None) -> dict[str, Path]:
    """``metrics.json`` and ``paths.png`` (planned vs executed) in ``out_dir``; ``video``: the run's MP4, if any."""
    from lfd.io.metrics import write_metrics
    from lfd.viz.push_paths import plot_push_paths

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"metrics": write_metrics(out / "metrics.json", result.metrics()),
             "figure": plot_push_paths(result, out / "paths.png")}
    if video is not None:
        paths["video"] = video
    return paths


def push_to(config: PushToConfig, model: PushEffectModel, out_dir: str | Path, *,
            reachability: Any | None = None, on_push: Callable[[int, int], None] | None = None,
            experience: PushExperience | None = None, layout: Any | None = None,
            prepare: Callable[[PushCell], None] | None = None) -> tuple[PushToResult, dict[str, Path]]:
    """Set up the cell, place the object, run the closed loop, write the outputs (see the module doc); with
    ``experience``, every push is recorded and learned from, and the learned model is written as
    ``learned_model.h5``. ``layout``: the obstacles (default: ``config.obstacles`` boxes drawn from the seed,
    :func:`~lfd.tasks.ur10.push_obstacles.push_to_layout`). ``prepare(ctx)``: called once the object is placed,
    before the loop (learning by doing measures the object there for a shape prior)."""
    config.validate()
    rng = np.random.default_rng(config.seed)
    if layout is None:
        layout = push_to_layout(config)
    ctx = make_push_cell(config, layout)
    try:
        place_start(ctx, config, rng)
        if prepare is not None:
            prepare(ctx)
        recorder = None
        if config.video:
            from lfd.viz.video import StreamingVideo

            Path(out_dir).mkdir(parents=True, exist_ok=True)
            recorder = StreamingVideo(ctx.cell, Path(out_dir) / "push_to.mp4", "side", width=480, height=360,
                                      fps=20.0, control_dt=0.01)
            recorder.snapshot()
        from lfd.sim.viewer import LiveViewer, chain

        live = LiveViewer(ctx.cell) if config.viewer else None
        result = run_push_to(ctx, model, config, rng, feasible=planner_feasibility(ctx, config, reachability),
                             observer=chain(recorder, live), on_push=on_push, experience=experience)
        if layout is not None:
            result.obstacle_layout_redraws = list(layout.redraws)
        if live is not None:
            live.close()
        video = None
        if recorder is not None:
            recorder.snapshot()
            video = recorder.close()
        files = write_outputs(result, out_dir, video=video)
        if experience is not None:
            files["learned_model"] = experience.save_learned(Path(out_dir) / "learned_model.h5")
    finally:
        ctx.close()
    return result, files


__all__ = [
    "STOP_REASONS",
    "PushStepRecord",
    "PushToResult",
    "make_push_cell",
    "place_start",
    "push_to",
    "run_push_to",
    "write_outputs",
]
