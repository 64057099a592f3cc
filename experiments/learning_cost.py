"""The cost of learning by doing in the closed loop: wall and CPU time per push of push-to with and without
``--learn``, on the same seeded goals.

One push cell (the object and surface given) and one starting model (a linear push model, ``--model``). For each
of ``--goals`` seeded goals, push-to runs twice from the same seeded placement with the same draws: first
planning with the model as it is (push-to without ``--learn``), then learning (every executed push written to an
experience file and the model updated before the next plan, as ``push-to --learn FILE --model M`` does; the file
grows over the goals). Each run is timed by wall clock (``perf_counter``) and by this process's CPU time
(``process_time``, all its threads), and within the learning runs the recording, the model updates, opening the
file and writing the learned model are timed apart. The two runs of a goal make different pushes once the model
has learned, so the figures are per push.

Writes ``<out>/metrics.json`` (every run, and per mode the wall and CPU time per push).

    python experiments/learning_cost.py --object slab --surface wood --goals 4 --seed 0 \\
        --model data/models/push/reference/slab_wood/slab_wood/model.h5
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np


def clocks() -> tuple[float, float]:
    """(wall, CPU of this process) [s]."""
    return time.perf_counter(), time.process_time()


def timed_experience(path: Path, object_name: str, surface: str, prior: Any) -> Any:
    """A :class:`~lfd.tasks.ur10.push_experience.PushExperience` whose recording and model updates are timed
    (``timing``: wall and CPU seconds per kind)."""
    from lfd.tasks.ur10.push_experience import PushExperience

    class Timed(PushExperience):
        timing: dict[str, list[float]]

        def record(self, *a: Any, **k: Any) -> None:
            w, c = clocks()
            super().record(*a, **k)
            w1, c1 = clocks()
            self.timing["record_wall"].append(w1 - w)
            self.timing["record_cpu"].append(c1 - c)

        def model(self) -> Any:
            w, c = clocks()
            m = super().model()
            w1, c1 = clocks()
            self.timing["update_wall"].append(w1 - w)
            self.timing["update_cpu"].append(c1 - c)
            return m

    exp = Timed(path, object_name, surface, prior)
    exp.timing = {k: [] for k in ("record_wall", "record_cpu", "update_wall", "update_cpu")}
    return exp


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--object", default="slab")
    ap.add_argument("--surface", default="wood")
    ap.add_argument("--model", required=True, help="linear push model to start from (lfd train-push --model linear)")
    ap.add_argument("--goals", type=int, default=4)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-pushes", type=int, default=10)
    ap.add_argument("--out", default=None, help="default: data/experiments/learning_cost/<object>_<surface>_seed<seed>")
    args = ap.parse_args(argv)
    from lfd.io.metrics import write_metrics
    from lfd.io.push_models import load_push_model
    from lfd.sim import ur10_scene
    from lfd.tasks.ur10.feasibility import planner_feasibility
    from lfd.tasks.ur10.push_to import make_push_cell, place_start, run_push_to
    from lfd.tasks.ur10.push_to_config import PushToConfig

    out = Path(args.out or f"data/experiments/learning_cost/{args.object}_{args.surface}_seed{args.seed}")
    model = load_push_model(args.model, object_name=args.object, surface=args.surface)
    runs: list[dict[str, Any]] = []
    goal_rng = np.random.default_rng(np.random.SeedSequence(args.seed, spawn_key=(1,)))
    goals = [tuple(float(v) for v in ur10_scene.random_object_position(goal_rng, args.object, margin=0.05)[:2])
             for _ in range(args.goals)]
    with tempfile.TemporaryDirectory() as tmp:
        cell_cfg = PushToConfig(args.object, args.surface, goals[0], seed=args.seed)
        ctx = make_push_cell(cell_cfg)
        exp = None
        try:
            w, c = clocks()
            exp = timed_experience(Path(tmp) / "experience.h5", args.object, args.surface, model)
            w1, c1 = clocks()
            open_s = (w1 - w, c1 - c)
            for k, goal in enumerate(goals):
                cfg = PushToConfig(args.object, args.surface, goal, max_pushes=args.max_pushes, seed=args.seed + k)
                for mode in ("plain", "learn"):
                    rng = np.random.default_rng(cfg.seed)
                    place_start(ctx, cfg, rng)
                    before = {key: len(v) for key, v in exp.timing.items()}
                    w, c = clocks()
                    res = run_push_to(ctx, model, cfg, rng, feasible=planner_feasibility(ctx, cfg),
                                      experience=exp if mode == "learn" else None)
                    w1, c1 = clocks()
                    row = {"goal_index": k, "goal": list(goal), "mode": mode, "pushes": res.pushes,
                           "reached_true": res.reached_true, "stop_reason": res.stop_reason,
                           "wall_s": w1 - w, "cpu_s": c1 - c, "planning_s": res.planning_s,
                           # what the pushes were like: tries of a plan's first pushes, pushes refused before
                           # one executed (each a cycle attempt), push-backs, mean length [m]
                           "first_tries": sum(st.first_tries for st in res.steps),
                           "rejected": sum(len(st.rejected) for st in res.steps),
                           "push_backs": sum(bool(st.push_back) for st in res.steps),
                           "mean_distance_m": float(np.mean([st.distance for st in res.steps])) if res.steps
                           else float("nan")}
                    if mode == "learn":
                        row.update({key: float(sum(v[before[key]:])) for key, v in exp.timing.items()})
                    runs.append(row)
                    print(f"goal {k} {mode}: {res.pushes} pushes, {row['wall_s']:.1f} s wall, "
                          f"{row['cpu_s']:.1f} s CPU", flush=True)
            w, c = clocks()
            exp.save_learned(Path(tmp) / "learned_model.h5")
            w1, c1 = clocks()
            save_s = (w1 - w, c1 - c)
        finally:
            ctx.close()

    def per_push(mode: str, key: str) -> float:
        rs = [r for r in runs if r["mode"] == mode]
        n = sum(r["pushes"] for r in rs)
        return float(sum(r[key] for r in rs) / n) if n else float("nan")

    summary: dict[str, Any] = {
        mode: {"runs": sum(r["mode"] == mode for r in runs), "pushes": sum(r["pushes"] for r in runs
                                                                          if r["mode"] == mode),
               "wall_per_push_s": per_push(mode, "wall_s"), "cpu_per_push_s": per_push(mode, "cpu_s"),
               "planning_per_push_s": per_push(mode, "planning_s"),
               "rejected_per_push": per_push(mode, "rejected"), "first_tries_per_push": per_push(mode, "first_tries")}
        for mode in ("plain", "learn")}
    summary["learn"].update({key + "_per_push_s": per_push("learn", key)
                             for key in ("record_wall", "record_cpu", "update_wall", "update_cpu")})
    summary["learn"].update(open_file_wall_s=open_s[0], open_file_cpu_s=open_s[1], save_model_wall_s=save_s[0],
                            save_model_cpu_s=save_s[1])
    doc = {"object": args.object, "surface": args.surface, "model": str(args.model), "goals": args.goals,
           "seed": args.seed, "max_pushes": args.max_pushes, "summary": summary, "runs": runs,
           "command": "python experiments/learning_cost.py " + " ".join(argv if argv is not None else sys.argv[1:])}
    path = write_metrics(out / "metrics.json", doc)
    for mode in ("plain", "learn"):
        s = summary[mode]
        print(f"{mode}: {s['pushes']} pushes, {s['wall_per_push_s']:.2f} s wall and {s['cpu_per_push_s']:.2f} s CPU "
              "per push")
    ls = summary["learn"]
    print(f"learning's own: record {ls['record_wall_per_push_s'] * 1000:.0f} ms, update "
          f"{ls['update_wall_per_push_s'] * 1000:.2f} ms wall per push; wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
