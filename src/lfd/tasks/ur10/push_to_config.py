"""The options of a closed-loop ``push-to`` run (:class:`PushToConfig`) and the planners' settings
derived from them and the push-effect model (:func:`plan_distances`, :func:`planner_config`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lfd.errors import InvalidInputError, UnreachableError
from lfd.learn.push_effect import (
    DEFAULT_PUSH_DISTANCE,
    MIN_PUSH_DISTANCE,
    PushEffectModel,
    trained_distance_range,
)
from lfd.plan.push_planner import PLANNERS, PlannerConfig
from lfd.sim import ur10_scene
from lfd.tasks.ur10.cell import OBJECT_NAMES, SURFACE_NAMES
from lfd.tasks.ur10.push_geometry import in_region, nearest_in_region, region_grid
from lfd.validation import check_choice

#: Push lengths the planners try when the model takes the length as an input [m] past the object's centre
#: (the first push is re-aimed on a finer grid between the extremes); only those inside the model's training
#: range are used (:func:`plan_distances`). A push through the centre moves the object by at least its radius
#: plus its slide (5-8 cm); the negative ones stop the tool before the centre, nudges of 1-5 cm.
PLAN_DISTANCES = (-0.04, -0.02, 0.005, 0.02, 0.04, 0.06, 0.08, 0.10, 0.12)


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
        obstacles: fixed boxes placed on the table from ``seed`` (:mod:`lfd.sim.obstacles`); the loop then
            senses obstacles with the cameras before planning (never told where they are).
        avoid_obstacles: plan around the sensed obstacles (off: the baseline that ignores them).
        use_spread: plan with the model's predictive spread where it has one (:mod:`lfd.plan.push_spread`: the
            final push costs ``1 + P(miss > tolerance)``, the first push and the push back are chosen by the
            expected squared miss); off: the spread-free plans.
        obstacle_clearance: the free band [m] kept between the obstacles and the object (beyond its radius)
            and the tool; obstacle_spread_k: the band grows by this many predictive standard deviations.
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
    viewer: bool = False
    obstacles: int = 0
    avoid_obstacles: bool = True
    obstacle_clearance: float = 0.02
    obstacle_spread_k: float = 1.0
    use_spread: bool = True

    def validate(self) -> PushToConfig:
        if self.viewer:
            from lfd.sim.viewer import check_viewer

            check_viewer()
        check_choice(self.object, OBJECT_NAMES, "object")
        check_choice(self.surface, SURFACE_NAMES, "surface")
        check_choice(self.planner, PLANNERS, "planner")
        if not 0.0 < self.tolerance <= 0.2:
            raise InvalidInputError(f"tolerance must be in (0, 0.2] m, got {self.tolerance}")
        if self.max_pushes < 1 or self.max_first_tries < 1 or self.push_back_tries < 1:
            raise InvalidInputError(f"max_pushes, max_first_tries and push_back_tries: expected integers >= 1, got "
                                    f"{self.max_pushes}, {self.max_first_tries}, {self.push_back_tries}")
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
            near = nearest_in_region(goal)
            raise UnreachableError(
                f"goal ({goal[0]:.3f}, {goal[1]:.3f}) is outside the pushable region (within "
                f"{ur10_scene.PUSHABLE_RADIUS} m of the table centre and at least {ur10_scene.MIN_ARM_DISTANCE} m "
                f"from the arm's axis at {tuple(float(v) for v in ur10_scene.ARM_AXIS_XY)}): no push can end there; "
                f"the nearest reachable goal is ({near[0]:.3f}, {near[1]:.3f})")
        if self.start is not None and not in_region(np.asarray(self.start, dtype=float))[0]:
            raise InvalidInputError(f"start {self.start}: expected two finite numbers X Y [m] inside the pushable "
                                    f"region (within {ur10_scene.PUSHABLE_RADIUS} m of the table centre, at least "
                                    f"{ur10_scene.MIN_ARM_DISTANCE} m from the arm's axis)")
        from lfd.sim.obstacles import MAX_OBSTACLES

        if not 0 <= self.obstacles <= MAX_OBSTACLES:
            raise InvalidInputError(f"obstacles: expected an integer 0 to {MAX_OBSTACLES}, got {self.obstacles}")
        if not (0.0 <= self.obstacle_clearance <= 0.1 and 0.0 <= self.obstacle_spread_k <= 5.0):
            raise InvalidInputError(f"obstacle_clearance must be in [0, 0.1] m and obstacle_spread_k in [0, 5], got "
                                    f"{self.obstacle_clearance}, {self.obstacle_spread_k}")
        if self.distances is not None and not all(MIN_PUSH_DISTANCE <= d <= 0.2 for d in self.distances):
            raise InvalidInputError(f"distances must be in [{MIN_PUSH_DISTANCE}, 0.2] m, got {self.distances}")
        return self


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
                         region_points=region_grid(), spread=config.use_spread)


__all__ = ["PLAN_DISTANCES", "PushToConfig", "plan_distances", "planner_config"]
