"""A learning campaign (``lfd learn-pushing``): push-to over a sequence of seeded goals, learning from every push.

One push cell for the whole campaign. Goal ``k`` is drawn from the campaign's seed (inside the pushable region,
5 cm in from its edge, at least ``min_goal_distance`` from where the cameras see the object), and push-to runs from
wherever the previous goal left the object. The goals, the placements and each goal's push-to draws come from
separate streams of the seed (:func:`campaign_rng`), so campaigns with the same seed and different models get the
same goal sequence: goal ``k`` is the first of its seeded candidates far enough from the object as seen, which is
the same candidate unless the object happens to sit near it. Every executed push goes into the experience file
(:class:`~lfd.tasks.ur10.push_experience.PushExperience`) and the next plan uses the updated model. When the
cameras see the object outside the region, toppled, or do not see it, it is put back at a seeded placement (a
reset, counted, its reason in the goal's row). A refused goal (no plan) is recorded and skipped.

The learning curve (``learning_curve.json`` / ``.png``) is one row per goal: the pushes of experience before it,
reached by ground truth (scoring only), pushes, direct-line count and their ratio. Goals already in
``learning_curve.json`` are not run again: a rerun continues with the next goal (from a fresh placement) and
the experience file's pushes.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import InvalidInputError, UnreachableError
from lfd.sim import ur10_scene
from lfd.tasks.ur10.cycle import toppled_by_vision
from lfd.tasks.ur10.feasibility import planner_feasibility
from lfd.tasks.ur10.prior_sources import SHAPE_LOOKS, StartingPoint, adopt_shape_prior, sense_shape
from lfd.tasks.ur10.push_experience import PushExperience
from lfd.tasks.ur10.push_geometry import in_region
from lfd.tasks.ur10.push_to import make_push_cell, place_start, run_push_to
from lfd.tasks.ur10.push_to_config import PushToConfig

#: The curve's file names in the output folder.
CURVE_JSON, CURVE_PNG = "learning_curve.json", "learning_curve.png"


@dataclass(frozen=True)
class LearnPushingConfig:
    """Options of ``lfd learn-pushing`` (validated by :meth:`validate`).

    Attributes:
        object, surface: what is pushed, on what.
        goals: goals in the sequence (>= 1).
        seed: goals, placements, depth noise.
        tolerance: goal tolerance by vision [m]; max_pushes: per goal.
        planner: ``inverse`` or ``forward``.
        min_goal_distance: a goal is at least this far from the object as seen [m].
    """

    object: str
    surface: str
    goals: int = 10
    seed: int = 0
    tolerance: float = 0.03
    max_pushes: int = 10
    planner: str = "inverse"
    min_goal_distance: float = 0.15

    def validate(self) -> LearnPushingConfig:
        if self.goals < 1:
            raise InvalidInputError(f"--goals {self.goals}: expected at least 1 goal")
        if not 0.05 <= self.min_goal_distance <= 0.6:
            raise InvalidInputError(f"min_goal_distance {self.min_goal_distance}: expected 0.05 .. 0.6 m")
        self.push_to_config((0.3, 0.2)).validate()  # object, surface, tolerance, max pushes, planner
        return self

    def push_to_config(self, goal: tuple[float, float]) -> PushToConfig:
        return PushToConfig(self.object, self.surface, goal, tolerance=self.tolerance, max_pushes=self.max_pushes,
                            planner=self.planner, seed=self.seed)


#: The seed's streams: each goal's push-to run, each goal's candidates, each placement, the shape's looks.
STREAM_PUSH, STREAM_GOAL, STREAM_PLACE, STREAM_SHAPE = 0, 1, 2, 3


def campaign_rng(seed: int, stream: int, k: int) -> np.random.Generator:
    """The random stream ``stream`` (:data:`STREAM_PUSH`, ...) of goal ``k`` of a campaign with ``seed``."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(stream, k)))


def draw_goal(rng: np.random.Generator, object_name: str, seen_xy: np.ndarray, min_distance: float
              ) -> tuple[float, float]:
    """A goal (x, y) [m, world] 5 cm inside the region and at least ``min_distance`` from ``seen_xy``."""
    for _ in range(1000):
        g = ur10_scene.random_object_position(rng, object_name, margin=0.05)[:2]
        if np.linalg.norm(g - seen_xy[:2]) >= min_distance:
            return float(g[0]), float(g[1])
    raise UnreachableError(f"no goal {min_distance} m from ({seen_xy[0]:.2f}, {seen_xy[1]:.2f}) in 1000 draws")


def reset_reason(det: Any, upright_height: float, *, rolls: bool = False) -> str:
    """Why the object must be put back before a goal, by vision: ``not seen``, ``outside the region`` (2 cm in
    from its edge), ``toppled`` (its visible top off ``upright_height`` [m] by over 20 %; never for an object that
    ``rolls``), or ``""``: it can be pushed from where it is."""
    if not det.found:
        return "not seen"
    if not in_region(det.position[:2], 0.02)[0]:
        return "outside the region"
    if toppled_by_vision(det, upright_height, rolls=rolls):
        return "toppled"
    return ""


def learn_pushing(config: LearnPushingConfig, experience: PushExperience, out_dir: str | Path, *,
                  on_goal: Callable[[int, dict[str, Any]], None] | None = None,
                  start: StartingPoint | None = None) -> dict[str, Any]:
    """Run the campaign (see the module doc); returns the curve document also written to ``learning_curve.json``.
    ``on_goal(k, row)`` after each goal. ``start``: where ``experience`` started
    (:func:`~lfd.tasks.ur10.prior_sources.starting_point`), kept in the document as its prior; with a shape
    prior, once the object is placed its shape is measured and learning starts from the prior's model of it
    (:func:`~lfd.tasks.ur10.prior_sources.adopt_shape_prior`)."""
    config.validate()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    curve_path = out / CURVE_JSON
    rows: list[dict[str, Any]] = json.loads(curve_path.read_text())["goals"] if curve_path.exists() else []
    placing = replace(config.push_to_config((0.3, 0.2)), min_start_distance=0.0)  # a goal-free random placement
    ctx = make_push_cell(placing)
    resets = 0
    info = start.info if start is not None else {}
    try:
        place_start(ctx, placing, campaign_rng(config.seed, STREAM_PLACE, len(rows)))
        if start is not None:
            adopt_shape_prior(ctx, experience, start, campaign_rng(config.seed, STREAM_SHAPE, len(rows)))
        for k in range(len(rows), config.goals):
            rng = campaign_rng(config.seed, STREAM_PUSH, k)
            with ctx.cell.ground_truth_fence():
                det = ctx.vision.locate_now(ctx.threshold, rng)
            why = reset_reason(det, ctx.catalogue.height, rolls=config.object == "ball")
            if why:  # by vision: put it back
                place_start(ctx, placing, campaign_rng(config.seed, STREAM_PLACE, k + 1))
                resets += 1
                with ctx.cell.ground_truth_fence():
                    det = ctx.vision.locate_now(ctx.threshold, rng)
            goal = draw_goal(campaign_rng(config.seed, STREAM_GOAL, k), config.object, det.position,
                             config.min_goal_distance)
            cfg = config.push_to_config(goal)
            before = experience.learner.n
            row: dict[str, Any] = {"goal_index": k, "goal": list(goal), "experience_before": before,
                                   "reset_before": why}
            try:
                res = run_push_to(ctx, experience.model(), cfg, rng, feasible=planner_feasibility(ctx, cfg),
                                  experience=experience)
            except UnreachableError as exc:
                row.update(stop_reason="refused", reason=str(exc), reached_true=False, pushes=0, direct_line=0)
            else:
                row.update(stop_reason=res.stop_reason, reached_true=res.reached_true,
                           reached_vision=res.reached_vision, pushes=res.pushes, direct_line=res.direct_line,
                           final_err_true_m=res.final_err_true_m, model=res.model)
            row["experience_after"] = experience.learner.n
            rows.append(row)
            write_curve(curve_path, config, rows, resets, info)
            if on_goal is not None:
                on_goal(k, row)
    finally:
        ctx.close()
    doc = write_curve(curve_path, config, rows, resets, info)
    from lfd.viz.push_learning_plots import plot_learning_curve

    plot_learning_curve(doc, out / CURVE_PNG)
    return doc


def write_curve(path: Path, config: LearnPushingConfig, rows: list[dict[str, Any]], resets: int,
                prior_info: dict[str, Any] | None = None) -> dict[str, Any]:
    """The curve document (config, prior, per-goal rows, summary by halves of the sequence) written atomically."""
    from lfd.io.metrics import write_metrics

    ran = [r for r in rows if r["stop_reason"] != "refused"]
    half = len(rows) // 2

    def share(rs: list[dict[str, Any]]) -> float:
        return float(np.mean([r["reached_true"] for r in rs])) if rs else float("nan")

    def ratio(rs: list[dict[str, Any]]) -> float:
        rs = [r for r in rs if r["stop_reason"] != "refused" and r["direct_line"]]
        return float(sum(r["pushes"] for r in rs) / sum(r["direct_line"] for r in rs)) if rs else float("nan")

    doc = {"config": asdict(config), "prior": dict(prior_info or {}), "goals": rows, "resets_this_run": resets,
           "summary": {"goals": len(rows), "refused": len(rows) - len(ran), "reached_true": share(rows),
                       "ratio_to_direct": ratio(rows), "first_half_reached": share(rows[:half]),
                       "second_half_reached": share(rows[half:]), "first_half_ratio": ratio(rows[:half]),
                       "second_half_ratio": ratio(rows[half:]),
                       "pushes_learned": rows[-1]["experience_after"] if rows else 0}}
    write_metrics(path, doc)
    return doc


__all__ = ["CURVE_JSON", "CURVE_PNG", "SHAPE_LOOKS", "STREAM_GOAL", "STREAM_PLACE", "STREAM_PUSH", "STREAM_SHAPE",
           "LearnPushingConfig", "campaign_rng", "draw_goal", "learn_pushing", "reset_reason", "sense_shape",
           "write_curve"]
