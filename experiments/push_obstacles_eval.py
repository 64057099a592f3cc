"""push-to around obstacles: seeded start/goal pairs whose straight line crosses an obstacle, with the planner
avoiding the sensed obstacles and, as the baseline, ignoring them.

Per object (brick on wood, duck on rubber, ball on rubber) and pair seed k: the start (10 cm inside the pushable
region's edge) and the goal (5 cm inside it) 30 to 60 cm apart, then ``2 + k % 3`` obstacles (2 to 4) from seed k
with the first one on the straight line between them (:func:`lfd.tasks.ur10.push_obstacles.layout_for` with
``crossing``; a layout that leaves no room is redrawn and the redraws are recorded). Both conditions run from the
same placement with the same settings (at most ``--max-pushes`` pushes, the 3 cm tolerance, ``--max-expansions``
per search and ``--push-back-tries``, the clearance and the spread factor of
:class:`lfd.tasks.ur10.push_to_config.PushToConfig`). The planner knows only what the cameras
sense; the true boxes are used for scoring: within 3 cm by ground truth, control steps with the object or the arm
touching an obstacle, and the shortest obstacle-free path (the object's radius plus the clearance from every box,
inside the pushable region) over the mean travel per push: the "free-path count".

Settings were looked at on pair seeds 0-4 only (``--pairs 0-4``); the confirmation is every other seed.

Writes ``--out`` (default ``data/experiments/push_obstacles/``): ``runs/<object>/pair<k>_<condition>/`` (each run's
``metrics.json`` and ``paths.png``; rerunning skips the runs already there), ``results.json`` (one row per run) and
``summary.json`` / ``summary.md`` (per object, condition and split: runs, refused, reached by ground truth with
the 95 % Wilson interval, mean pushes / free-path count, runs with object- and arm-obstacle contacts).

    python experiments/push_obstacles_eval.py --pairs 0-4               # the tuning pairs
    python experiments/push_obstacles_eval.py --pairs 5-24              # the confirmation (20 pairs: 5-24)
    python experiments/push_obstacles_eval.py --report                  # only rebuild the summary

Models: ``--model-dir`` holds ``<object>_<surface>/model.h5``; the default is push-to's own default model
(``<data>/models/push/push-frame_linear``), which ``lfd push-to`` makes itself when it is missing (three seeded
collections and one pooled ``train-push``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

EVAL_OBJECTS = ("brick:wood", "duck:rubber", "ball:rubber")
CONDITIONS = ("avoid", "ignore")
TUNING_PAIRS = range(0, 5)


def pair(object_name: str, k: int) -> dict:
    """Pair seed ``k``'s start, goal, yaw and obstacle count for ``object_name`` (see the module doc)."""
    from lfd.sim import ur10_scene
    from lfd.sim.obstacles import MIN_ARM_CENTRE

    rng = np.random.default_rng(np.random.SeedSequence(k, spawn_key=(sum(map(ord, object_name)), 24)))
    while True:
        start = ur10_scene.random_object_position(rng, object_name, margin=0.10)[:2]
        goal = ur10_scene.random_object_position(rng, object_name, margin=0.05)[:2]
        mid = start + np.linspace(0.4, 0.6, 5)[:, None] * (goal - start)  # where the crossing obstacle goes
        if 0.30 <= np.linalg.norm(goal - start) <= 0.60 and \
                np.min(np.linalg.norm(mid - ur10_scene.ARM_AXIS_XY, axis=1)) >= MIN_ARM_CENTRE:
            return {"pair": k, "start": start.tolist(), "goal": goal.tolist(),
                    "yaw": float(rng.uniform(-np.pi, np.pi)), "obstacles": 2 + k % 3}


def parse_pairs(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


def run_one(spec: str, k: int, condition: str, args: argparse.Namespace) -> dict:
    """One run (or its recorded row); a refused goal is a row with ``refused`` and the reason."""
    from lfd.errors import LfdError
    from lfd.io.push_models import load_push_model
    from lfd.plan.obstacle_clearance import segment_clearance
    from lfd.sim import ur10_scene
    from lfd.tasks.ur10.push_obstacles import layout_for
    from lfd.tasks.ur10.push_to import push_to
    from lfd.tasks.ur10.push_to_config import PushToConfig

    obj, surface = spec.split(":")
    out_dir = Path(args.out) / "runs" / obj / f"pair{k}_{condition}"
    row_file = out_dir / "row.json"
    if row_file.exists():
        return json.loads(row_file.read_text())
    p = pair(obj, k)
    cfg = PushToConfig(obj, surface, tuple(p["goal"]), start=tuple(p["start"]), start_yaw=p["yaw"], seed=k,
                       max_pushes=args.max_pushes, obstacles=p["obstacles"], avoid_obstacles=condition == "avoid",
                       max_expansions=args.max_expansions, push_back_tries=args.push_back_tries)
    layout = layout_for(k, p["obstacles"], obj, p["goal"], p["start"], clearance=cfg.obstacle_clearance,
                        crossing=True)
    fps = layout.footprints()
    crossing = float(segment_clearance(np.array([p["start"]]), np.array([p["goal"]]), fps)[0])
    model = load_push_model(Path(args.model_dir) / f"{obj}_{surface}" / "model.h5", object_name=obj,
                            surface=surface)
    row = {"object": obj, "surface": surface, "pair": k, "condition": condition, "start": p["start"],
           "goal": p["goal"], "obstacles": p["obstacles"], "redraws": len(layout.redraws),
           "line_crosses": bool(crossing < ur10_scene.get_object(obj).radius),
           "split": "tuning" if k in TUNING_PAIRS else "confirmation", "max_pushes": args.max_pushes,
           "max_expansions": args.max_expansions, "push_back_tries": args.push_back_tries,
           "clearance": cfg.obstacle_clearance, "spread_k": cfg.obstacle_spread_k}
    t0 = time.perf_counter()
    try:
        res, _ = push_to(cfg, model, out_dir, layout=layout)
    except LfdError as exc:
        row |= {"refused": True, "reason": str(exc), "reached_true": False, "pushes": 0}
    else:
        row |= {"refused": False, "reached_true": res.reached_true, "final_err_true_m": res.final_err_true_m,
                "pushes": res.pushes, "free_path_count": res.free_path_count, "free_path_m": res.free_path_m,
                "direct_line": res.direct_line, "stop_reason": res.stop_reason,
                "object_contact_steps": res.object_obstacle_contact_steps,
                "arm_contact_steps": res.arm_obstacle_contact_steps, "sensed": len(res.obstacles_sensed),
                "stop_rejected": res.stop_rejected}
    row["wall_s"] = time.perf_counter() - t0
    out_dir.mkdir(parents=True, exist_ok=True)
    row_file.write_text(json.dumps(row, indent=1))
    return row


def summarise(rows: list[dict]) -> dict:
    """Per object, condition and split (and both splits): the figures of the module doc."""
    from lfd.learn.rates import wilson_interval

    out: dict = {}
    keys = sorted({(r["object"], r["condition"]) for r in rows})
    for obj, cond in keys:
        for split in ("tuning", "confirmation", "all"):
            rs = [r for r in rows if r["object"] == obj and r["condition"] == cond
                  and (split == "all" or r["split"] == split)]
            if not rs:
                continue
            ran = [r for r in rs if not r["refused"]]
            k = sum(r["reached_true"] for r in rs)
            lo, hi = wilson_interval(k, len(rs))
            ratio = [r["pushes"] / r["free_path_count"] for r in ran if r["free_path_count"]]
            ratio_reached = [r["pushes"] / r["free_path_count"] for r in ran if r["free_path_count"]
                             and r["reached_true"]]
            out[f"{obj}/{cond}/{split}"] = {
                "runs": len(rs), "pairs": sorted(r["pair"] for r in rs), "refused": len(rs) - len(ran),
                "reached_true": k, "reached_share": k / len(rs), "wilson95": [lo, hi],
                "mean_pushes_per_free_path_count": float(np.mean(ratio)) if ratio else float("nan"),
                "mean_pushes_per_free_path_count_reached": float(np.mean(ratio_reached)) if ratio_reached
                else float("nan"),
                "runs_with_object_contact": sum(r["object_contact_steps"] > 0 for r in ran),
                "runs_with_arm_contact": sum(r["arm_contact_steps"] > 0 for r in ran),
                "stop_reasons": {s: sum(r.get("stop_reason") == s for r in ran)
                                 for s in sorted({r.get("stop_reason") for r in ran})},
            }
    return out


def markdown(summary: dict) -> str:
    lines = ["| object / planner / pairs | runs | refused | within 3 cm (true) | 95 % interval | pushes / free-path "
             "count (all, reached) | runs with object contact | runs with arm contact |",
             "|---|---|---|---|---|---|---|---|"]
    for key, s in summary.items():
        lo, hi = s["wilson95"]
        lines.append(f"| {key} | {s['runs']} | {s['refused']} | {s['reached_true']} ({s['reached_share'] * 100:.0f} %) "
                     f"| {lo * 100:.0f}-{hi * 100:.0f} % | {s['mean_pushes_per_free_path_count']:.2f}, "
                     f"{s['mean_pushes_per_free_path_count_reached']:.2f} | {s['runs_with_object_contact']} | "
                     f"{s['runs_with_arm_contact']} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", nargs="+", default=list(EVAL_OBJECTS), help="object:surface ...")
    ap.add_argument("--pairs", default="0-4", help="pair seeds, e.g. 0-4 or 5-24 or 5,7,9")
    ap.add_argument("--conditions", nargs="+", default=list(CONDITIONS), choices=CONDITIONS)
    ap.add_argument("--max-pushes", type=int, default=12)
    ap.add_argument("--max-expansions", type=int, default=2500,
                    help="A* expansions per search (push-to's default 5000: a search that fails around obstacles "
                    "costs about 20 ms per expansion)")
    ap.add_argument("--push-back-tries", type=int, default=24, help="push-back candidates planned at most")
    ap.add_argument("--model-dir", default=None)
    ap.add_argument("--out", default=None)
    ap.add_argument("--report", action="store_true", help="only rebuild the summary from the recorded runs")
    args = ap.parse_args(argv)
    from lfd.paths import default_data_dir

    root = default_data_dir()
    args.out = args.out or str(root / "experiments" / "push_obstacles")
    args.model_dir = args.model_dir or str(root / "models" / "push" / "push-frame_linear")
    if not args.report:
        for k in parse_pairs(args.pairs):
            for spec in args.objects:
                for cond in args.conditions:
                    r = run_one(spec, k, cond, args)
                    print(f"{r['object']} pair {k} {cond}: reached {r['reached_true']} pushes {r['pushes']} "
                          f"free-path count {r.get('free_path_count')} contacts object/arm "
                          f"{r.get('object_contact_steps')}/{r.get('arm_contact_steps')} "
                          f"{r.get('reason', '')} ({r['wall_s']:.0f} s)", flush=True)
    rows = [json.loads(f.read_text()) for f in sorted((Path(args.out) / "runs").glob("*/*/row.json"))]
    summary = summarise(rows)
    out = Path(args.out)
    (out / "results.json").write_text(json.dumps(rows, indent=1))
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    (out / "summary.md").write_text(markdown(summary))
    print(markdown(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
