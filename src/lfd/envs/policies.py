"""Two policies for ``lfd/UR10Push-v0`` that need no training: random pushes, and the push-to planner.

Both map an observation (and the last step's info) to an action of the env's action space; they read
only what the env observes (the object's xy by vision, the goal), never the ground truth.

- :class:`RandomPolicy`: ``action_space.sample()`` from its own seeded stream.
- :class:`PlannerPolicy`: the closed loop of ``lfd push-to`` as a policy: each step, A* over a push-effect
  model (:func:`lfd.plan.push_planner.plan_pushes`, ``forward`` or ``inverse``, the pushable region as the
  feasibility test) from the object to the goal, and the plan's first push as the action. When the env
  reports that push as not executable (``info["skip_reason"]``) it is excluded for the next plan (every
  length of its direction when the pre-push pose or the approach failed), as ``push-to`` does, until the
  object moves. With no plan, the push whose predicted end lies nearest the goal (inside the region
  first) is taken. ``after_failure="direction"`` excludes every length of a failed push's direction
  and stops re-aiming the first push until the object moves (a re-aimed push can land within a few
  degrees of one that just failed, and a shorter version of a failed push line often fails too).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from lfd.envs.ur10_push import UR10PushEnv

#: What :class:`PlannerPolicy` excludes after an unexecutable push.
AFTER_FAILURE = ("push-to", "direction")


class RandomPolicy:
    """Uniform random actions from ``env.action_space`` seeded by ``seed``."""

    name = "random"

    def __init__(self, env: Any, seed: int = 0) -> None:
        self.space = env.action_space
        self.space.seed(int(seed))

    def reset(self, seed: int | None = None) -> None:
        """Start of an episode; with ``seed`` the action stream restarts from it (episodes reproducible alone)."""
        if seed is not None:
            self.space.seed(int(seed))

    def __call__(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> Any:
        return self.space.sample()


class PlannerPolicy:
    """The push-to planner as a policy (see the module doc).

    Args:
        env: the (unwrapped) :class:`UR10PushEnv` whose actions it returns.
        model: a push-effect model (``predict(start_xy, theta, distance)``), e.g. from ``lfd train-push``.
        planner: ``forward`` or ``inverse``.
        tolerance: the plans end within this of the goal [m] (``push-to``'s 3 cm, inside the env's 5 cm).
        after_failure: ``push-to`` (its exclusion rule) or ``direction`` (see the module doc).
    """

    def __init__(self, env: UR10PushEnv, model: Any, planner: str = "forward", tolerance: float = 0.03,
                 after_failure: str = "push-to") -> None:
        from lfd.tasks.ur10.feasibility import make_feasibility
        from lfd.tasks.ur10.push_to_config import PLAN_DISTANCES, PushToConfig, planner_config
        from lfd.validation import check_choice

        check_choice(after_failure, AFTER_FAILURE, "after_failure", plural="after_failure choices")
        self.env, self.model, self.planner, self.after_failure = env, model, planner, after_failure
        self.name = f"planner-{planner}" + ("" if after_failure == "push-to" else "-direction")
        if env.length_range is not None and model.uses_distance:
            lo, hi = env.length_range
            dists = tuple(d for d in PLAN_DISTANCES if lo - 1e-9 <= d <= hi + 1e-9) or (float(lo), float(hi))
        else:
            dists = (env.push_distance,)
        cfg = planner_config(PushToConfig(env.object_name, env.surface, (0.0, 0.4), tolerance=tolerance,
                                          planner=planner, distances=dists), model)
        from lfd.plan.push_graph import push_directions

        # a discrete env takes only its own directions: no re-aiming of the first push between them
        self.config = dataclasses.replace(cfg, thetas=push_directions(env.n_directions), aim=False) \
            if env.action_type == "discrete" else cfg
        self.feasible = make_feasibility()
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        """Start of an episode: forget the excluded pushes (``seed`` is accepted for symmetry; unused)."""
        self._excluded: list[tuple[float, float]] = []
        self._failed_here = False
        self._last_key: tuple[float, float] | None = None
        self._at: np.ndarray | None = None
        self.last_plan: Any = None

    def _exclude(self, key: tuple[float, float], reason: str) -> None:
        from lfd.tasks.ur10.replanning import excluded_after_failure

        self._failed_here = True
        self._excluded += excluded_after_failure(key, reason, self.config.distances,
                                                 every_length=self.after_failure == "direction")

    def _fallback(self, xy: np.ndarray, goal: np.ndarray) -> tuple[float, float]:
        """The not excluded push whose predicted end is nearest the goal (ends inside the region first)."""
        from lfd.tasks.ur10.push_geometry import in_region
        from lfd.tasks.ur10.replanning import pushes_by_predicted_end

        cfg = self.config
        th, d, order = pushes_by_predicted_end(self.model, xy, goal, cfg.thetas, cfg.distances,
                                               lambda end: in_region(end, 0.05))
        bad = {(round(float(a) % (2 * np.pi), 6), round(float(b), 6)) for a, b in self._excluded}
        for k in order:
            if (round(float(th[k]) % (2 * np.pi), 6), round(float(d[k]), 6)) not in bad:
                return float(th[k]), float(d[k])
        return float(th[order[0]]), float(d[order[0]])

    def __call__(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> Any:
        from lfd.plan.push_planner import plan_pushes

        xy = np.asarray(obs["achieved_goal"], dtype=float)
        goal = np.asarray(obs["desired_goal"], dtype=float)
        if self._at is not None and np.linalg.norm(xy - self._at) > 0.01:
            self._excluded = []  # the object moved: a new situation
            self._failed_here = False
        if self._last_key is not None and not info.get("executed", True) and info.get("skip_reason"):
            self._exclude(self._last_key, str(info["skip_reason"]))
        self._at = xy.copy()
        cfg = self.config
        if self._failed_here and self.after_failure == "direction":
            cfg = dataclasses.replace(cfg, aim=False)  # the first push exactly as planned: exclusions hold
        plan = plan_pushes(self.planner, self.model, xy, goal, config=cfg, feasible=self.feasible,
                           exclude_first=self._excluded)
        self.last_plan = plan
        if plan.success and plan.pushes:
            first = plan.pushes[0]
            theta, dist = first.theta, first.distance
            self._last_key = first.key
        else:
            theta, dist = self._fallback(xy, goal)
            self._last_key = (theta, dist)
        return self.env.encode_action(theta, dist)


__all__ = ["AFTER_FAILURE", "PlannerPolicy", "RandomPolicy"]
