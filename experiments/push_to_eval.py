"""Closed-loop push-to evaluation: 20 seeded start/goal pairs per object on its surface.

Brick on wood, duck on rubber, ball on rubber; goals at least 15 cm from the start, both inside the
pushable region (start 10 cm inside its edge, goal 5 cm inside). Each pair runs with each planner
(``inverse``: the study's A* over the inverted model; ``forward``: A* with the forward model) from the
same placement (position and yaw), with at most ``--max-pushes`` pushes and the 3 cm tolerance.

Prints and writes (``--out``, default ``data/experiments/push_to_eval/``): ``results_<object>.json``
(every run, resumable: rerunning skips the runs already there), ``summary.md`` and ``summary.json``:
per object and planner the runs, the share within 3 cm of the goal by ground truth (and by vision),
mean pushes, mean direct-line count and their ratio (over all runs, and over the runs that reached the
goal), the first plan's mean count, median / p90 final
error, and the stop reasons.

    python experiments/push_to_eval.py                        # all three objects, both planners
    python experiments/push_to_eval.py --objects brick:wood   # one (run objects in parallel processes)
    python experiments/push_to_eval.py --report               # only rebuild the summary from the results

Models: ``--model-dir DIR`` holds ``<object>_<surface>/model.h5`` (``lfd train-push ... --out DIR``); a
``{kind}`` in DIR is replaced per pair by the kind the held-out rule chose
(:data:`lfd.tasks.ur10.push_model_choice.PUSH_TO_MODEL_KIND`: ``gp`` or ``linear``), e.g.
``--model-dir data/push_planning/models/push-frame_{kind}_nudge``;
the default is ``data/push_planning/models/push-frame_linear_nudge`` (``experiments/push_to_models.py``:
the 2-12 cm, 0.5-4 cm and -5 to 0.5 cm pushes together; the previous session's models without the nudges are
``.../push-frame_linear_short``). ``--region-margin`` and ``--plan-tolerance`` are the loop's settings
(:class:`lfd.tasks.ur10.push_to_config.PushToConfig`), ``--arm-margin``, ``--no-screen`` (plan without the kinematic
screen) and ``--adapt`` (the online residual correction) too; with a map at ``--maps/<object>/reachability.h5``
(``lfd reachability``) the planners also use it (default none); all are recorded in every row.
``--tolerance`` is the loop's stopping tolerance and the score's (default 3 cm); ``--no-spread`` plans without the
model's predictive spread (:mod:`lfd.plan.push_spread`). The summary gives the Wilson 95 % interval of the share
reached, the wall time per run, and how many runs ended within 1, 2 and 3 cm by ground truth.
``--pool DIR...`` only summarises several output folders (e.g. seeds) together into ``--out``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

EVAL_OBJECTS = ("brick:wood", "duck:rubber", "ball:rubber")


def pairs(object_name: str, n: int, seed: int, min_distance: float = 0.15) -> list[dict]:
    """``n`` seeded (start, goal, yaw) triples for ``object_name`` (see the module doc)."""
    from lfd.sim import ur10_scene

    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(sum(map(ord, object_name)),)))
    out: list[dict] = []
    while len(out) < n:
        start = ur10_scene.random_object_position(rng, object_name, margin=0.10)[:2]
        goal = ur10_scene.random_object_position(rng, object_name, margin=0.05)[:2]
        if np.linalg.norm(goal - start) < min_distance:
            continue
        out.append({"pair": len(out), "start": start.tolist(), "goal": goal.tolist(),
                    "yaw": float(rng.uniform(-np.pi, np.pi))})
    return out


def run_object(spec: str, args: argparse.Namespace) -> list[dict]:
    """Every pair x planner of one ``object:surface``, appended to its results file as it goes."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from lfd.errors import LfdError
    from lfd.io.push_models import load_push_model
    from lfd.tasks.ur10.feasibility import planner_feasibility
    from lfd.tasks.ur10.push_to import make_push_cell, place_start, run_push_to
    from lfd.tasks.ur10.push_to_config import PushToConfig

    obj, surf = spec.split(":")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rfile = out / f"results_{obj}.json"
    done = json.loads(rfile.read_text()) if rfile.exists() else []
    have = {(r["planner"], r["pair"]) for r in done}
    from lfd.tasks.ur10.push_model_choice import push_to_model_kind

    mdir = args.model_dir.replace("{kind}", push_to_model_kind(obj, surf))  # the held-out rule's kind per pair
    mpath = Path(mdir) / f"{obj}_{surf}" / "model.h5"
    model = load_push_model(mpath)
    rmap = None
    mfile = Path(args.maps) / obj / "reachability.h5"
    if args.maps and mfile.exists():
        from lfd.io.reachability_map import load_reachability

        rmap = load_reachability(mfile)
    todo = [(p, pl) for p in pairs(obj, args.pairs, args.seed) for pl in args.planners if (pl, p["pair"]) not in have]
    cell_config = PushToConfig(obj, surf, (0.3, 0.3), seed=args.seed, kinematic_screen=not args.no_screen)
    ctx = make_push_cell(cell_config)
    feas = planner_feasibility(ctx, cell_config, rmap)  # one per cell: its screen cache serves every run
    try:
        with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                      transient=False) as progress:
            bar = progress.add_task(f"{obj} on {surf}", total=len(todo))
            for p, planner in todo:
                cfg = PushToConfig(obj, surf, tuple(p["goal"]), start=tuple(p["start"]), start_yaw=p["yaw"],
                                   planner=planner, max_pushes=args.max_pushes, seed=args.seed * 1000 + p["pair"],
                                   region_margin=args.region_margin, arm_margin=args.arm_margin,
                                   plan_tolerance=args.plan_tolerance, revisit_radius=args.revisit_radius,
                                   kinematic_screen=not args.no_screen, adapt_model=args.adapt,
                                   tolerance=args.tolerance, use_spread=not args.no_spread)
                rng = np.random.default_rng(cfg.seed)
                place_start(ctx, cfg, rng)
                t0 = time.perf_counter()
                row = {"object": obj, "surface": surf, "planner": planner, "pair": p["pair"], "start": p["start"],
                       "goal": p["goal"], "model": str(mpath), "seed": args.seed,
                       "region_margin": args.region_margin, "arm_margin": args.arm_margin,
                       "plan_tolerance": args.plan_tolerance, "revisit_radius": args.revisit_radius,
                       "map": str(mfile) if rmap is not None else None, "kinematic_screen": not args.no_screen,
                       "adapt_model": args.adapt, "tolerance": args.tolerance, "use_spread": not args.no_spread}
                try:
                    res = run_push_to(ctx, model, cfg, rng, feasible=feas)
                    m = res.metrics()
                    row.update({k: m[k] for k in ("pushes", "direct_line", "first_plan_pushes", "final_err_true_m",
                                                  "final_err_vision_m", "reached_true", "reached_vision",
                                                  "stop_reason", "planning_s", "mean_travel_m")})
                    row["model_name"] = res.model
                    row["steps"] = [{"theta": s.theta, "distance": s.distance, "start": s.start,
                                     "predicted_end": s.predicted_end, "end": s.end, "true_end": s.true_end,
                                     "push_back": s.push_back, "rejected": s.rejected, "outcome": s.outcome}
                                    for s in res.steps]
                except LfdError as exc:  # refused before moving
                    row.update({"pushes": 0, "reached_true": False, "reached_vision": False, "stop_reason": "refused",
                                "error": str(exc)})
                row["wall_s"] = time.perf_counter() - t0
                done.append(row)
                rfile.write_text(json.dumps(done, indent=1))
                progress.update(bar, advance=1, description=f"{obj} on {surf} ({planner} pair {p['pair']}: "
                                f"{row['stop_reason']}, {row.get('pushes')} pushes)")
    finally:
        ctx.close()
    return done


def _same(args: argparse.Namespace) -> argparse.Namespace:
    """Worker state (:mod:`lfd.parallel`): the options."""
    return args


def _object_rows(args: argparse.Namespace, spec: str) -> Iterator[list[dict]]:
    """Worker task: every run of one ``object:surface`` (:func:`run_object`); yields its rows."""
    yield run_object(spec, args)


def summarize(out: Path, tolerance: float = 0.03, sources: list[Path] | None = None) -> dict:
    """Per object and planner: the headline numbers (see the module doc), from the results files in ``out`` or,
    pooled, in every folder of ``sources`` (written to ``out``)."""
    rows = []
    for folder in sources or [out]:
        for f in sorted(Path(folder).glob("results_*.json")):
            rows += json.loads(f.read_text())
    table: dict = {}
    for (obj, surf, planner) in sorted({(r["object"], r["surface"], r["planner"]) for r in rows}):
        rs = [r for r in rows if (r["object"], r["surface"], r["planner"]) == (obj, surf, planner)]
        ran = [r for r in rs if r["stop_reason"] != "refused"]
        err = np.array([r["final_err_true_m"] for r in ran]) if ran else np.zeros(0)
        pushes = np.array([r["pushes"] for r in ran], dtype=float)
        direct = np.array([r["direct_line"] for r in ran], dtype=float)
        reasons: dict[str, int] = {}
        for r in rs:
            reasons[r["stop_reason"]] = reasons.get(r["stop_reason"], 0) + 1
        model_names = sorted({r.get("model_name", "") for r in ran})
        table[f"{obj}_{surf}_{planner}"] = {
            "object": obj, "surface": surf, "planner": planner, "runs": len(rs), "refused": len(rs) - len(ran),
            "model": ", ".join(model_names),
            "reached_true": int(sum(r["reached_true"] for r in rs)),
            "reached_true_share": float(np.mean([r["reached_true"] for r in rs])) if rs else float("nan"),
            "reached_vision": int(sum(r["reached_vision"] for r in rs)),
            "mean_pushes": float(pushes.mean()) if len(pushes) else float("nan"),
            "mean_direct_line": float(direct.mean()) if len(direct) else float("nan"),
            "ratio_mean_pushes_to_direct": float(pushes.mean() / direct.mean()) if len(direct) else float("nan"),
            "mean_first_plan": float(np.mean([r["first_plan_pushes"] for r in ran])) if ran else float("nan"),
            "ratio_reached": (float(np.mean([r["pushes"] for r in ran if r["reached_true"]]) /
                                    np.mean([r["direct_line"] for r in ran if r["reached_true"]]))
                              if any(r["reached_true"] for r in ran) else float("nan")),
            "median_err_true_cm": float(np.median(err) * 100) if len(err) else float("nan"),
            "p90_err_true_cm": float(np.percentile(err, 90) * 100) if len(err) else float("nan"),
            "stop_reasons": reasons,
            "mean_wall_s": float(np.mean([r["wall_s"] for r in rs])) if rs else float("nan"),
        }
    from lfd.learn.rates import wilson_interval

    allr = [r for r in rows]
    overall: dict = {"runs": len(allr), "reached_true": int(sum(r["reached_true"] for r in allr))}
    if allr:
        ran = [r for r in allr if r["stop_reason"] != "refused"]
        overall["reached_true_share"] = overall["reached_true"] / len(allr)
        overall["reached_true_wilson95"] = list(wilson_interval(overall["reached_true"], len(allr)))
        overall["ratio_mean_pushes_to_direct"] = (float(np.mean([r["pushes"] for r in ran]) /
                                                  np.mean([r["direct_line"] for r in ran])) if ran else float("nan"))
        wall = np.array([r["wall_s"] for r in allr], dtype=float)
        overall.update({"mean_wall_s": float(wall.mean()), "median_wall_s": float(np.median(wall)),
                        "total_wall_s": float(wall.sum())})
        final = np.array([r.get("final_err_true_m", np.inf) for r in allr], dtype=float)
        overall["final_within_true"] = {f"{c:g}": int(np.sum(final <= c)) for c in (0.01, 0.02, 0.03)}
        overall["mean_planning_s"] = float(np.mean([r.get("planning_s", np.nan) for r in ran])) if ran else float("nan")
    summary = {"tolerance_m": tolerance, "per_object_planner": table, "overall": overall}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    within = f"within {tolerance * 100:g} cm"
    lines = [f"| object | surface | planner | model | runs | {within} (true) | {within} (vision) | mean pushes | "
             "mean direct line | ratio (all / reached) | first plan mean | median / p90 error [cm] | mean wall [s] | "
             "stops |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for t in table.values():
        stops = ", ".join(f"{k} {v}" for k, v in sorted(t["stop_reasons"].items()))
        lines.append(f"| {t['object']} | {t['surface']} | {t['planner']} | {t['model']} | {t['runs']} | "
                     f"{t['reached_true']} ({t['reached_true_share'] * 100:.0f} %) | {t['reached_vision']} | "
                     f"{t['mean_pushes']:.2f} | {t['mean_direct_line']:.2f} | {t['ratio_mean_pushes_to_direct']:.2f} / "
                     f"{t['ratio_reached']:.2f} | "
                     f"{t['mean_first_plan']:.2f} | {t['median_err_true_cm']:.1f} / {t['p90_err_true_cm']:.1f} | "
                     f"{t['mean_wall_s']:.0f} | {stops} |")
    if allr:
        lines.append("")
        lo, hi = overall["reached_true_wilson95"]
        lines.append(f"Overall: {overall['reached_true']} / {overall['runs']} {within} by ground truth "
                     f"({overall['reached_true_share'] * 100:.1f} %, Wilson 95 % {lo * 100:.1f}-{hi * 100:.1f} %); "
                     f"mean pushes / mean direct line {overall['ratio_mean_pushes_to_direct']:.2f}; wall time per run "
                     f"mean {overall['mean_wall_s']:.0f} s (median {overall['median_wall_s']:.0f} s).")
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    return summary


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--objects", default=",".join(EVAL_OBJECTS), help="object:surface list")
    ap.add_argument("--planners", default="inverse,forward")
    ap.add_argument("--pairs", type=int, default=20)
    ap.add_argument("--max-pushes", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--model-dir", default="data/push_planning/models/push-frame_linear_nudge")
    ap.add_argument("--region-margin", type=float, default=0.05,
                    help="planned positions keep this far inside the pushable region [m]")
    ap.add_argument("--arm-margin", type=float, default=0.10,
                    help="planned positions keep this far outside the arm's disc [m]")
    ap.add_argument("--revisit-radius", type=float, default=0.03,
                    help="back within this of a position a push was taken from, take another first push [m]; 0: off")
    ap.add_argument("--maps", default="",
                    help="reachability maps <maps>/<object>/reachability.h5 (e.g. data/reachability) as the "
                         "planners' feasibility where present (default: none, the pushable region only)")
    ap.add_argument("--no-screen", action="store_true",
                    help="plan without the kinematic screen (only the pushable region, and --maps, bound the pushes)")
    ap.add_argument("--adapt", action="store_true",
                    help="plan with the model corrected by each run's own push residuals (PushToConfig.adapt_model)")
    ap.add_argument("--tolerance", type=float, default=0.03,
                    help="the loop stops within this of the goal by vision, and the runs are scored at it [m]")
    ap.add_argument("--no-spread", action="store_true",
                    help="plan without the model's predictive spread (PushToConfig.use_spread off)")
    ap.add_argument("--plan-tolerance", type=float, default=None,
                    help="the planners' goal tolerance [m] (default: the 3 cm of the evaluation)")
    ap.add_argument("--out", default="data/experiments/push_to_eval")
    ap.add_argument("--report", action="store_true", help="only rebuild summary.md/json from the results")
    ap.add_argument("--pool", nargs="+", default=None, metavar="DIR",
                    help="only summarise the results of these output folders together into --out (e.g. all seeds)")
    ap.add_argument("--backend", default="local", help="local or ray (lfd.parallel): objects in parallel")
    ap.add_argument("--workers", type=int, default=1, help="objects run at once (1: one after another, here)")
    ap.add_argument("--ray-address", default=None, help="Ray cluster [default: $RAY_ADDRESS, else a local Ray]")
    args = ap.parse_args(argv)
    args.planners = [p for p in args.planners.split(",") if p]
    import lfd  # noqa: F401
    from lfd.parallel import BackendOptions, WorkerPool, WorkerSpec

    backend = BackendOptions(args.backend, args.workers, args.ray_address).validate()
    if args.pool:
        missing = [d for d in args.pool if not list(Path(d).glob("results_*.json"))]
        if missing:
            print(f"no results_<object>.json in {', '.join(missing)}", file=sys.stderr)
            return 2
        Path(args.out).mkdir(parents=True, exist_ok=True)
        summary = summarize(Path(args.out), args.tolerance, sources=[Path(d) for d in args.pool])
        print((Path(args.out) / "summary.md").read_text())
        return 0
    if not args.report:
        specs = [s for s in args.objects.split(",") if s]
        with WorkerPool(WorkerSpec(setup=_same, work=_object_rows, arg=args), backend) as pool:
            for k, rows in pool.imap(specs):  # the worker wrote them as it went; on a cluster: here too
                (Path(args.out) / f"results_{specs[k].split(':')[0]}.json").write_text(json.dumps(rows, indent=1))
    if args.report and not list(Path(args.out).glob("results_*.json")):
        print(f"no results_<object>.json in {args.out}: run the evaluation first (without --report)", file=sys.stderr)
        return 2
    summary = summarize(Path(args.out), args.tolerance)
    print((Path(args.out) / "summary.md").read_text())
    return 0 if summary["overall"].get("runs") else 1


if __name__ == "__main__":
    sys.exit(main())
