"""Tower evaluation: ``lfd build-tower`` over seeds 0-19 (or any range, e.g. 0-99), and a strategy comparison.

For every seed and strategy (default ``height``, ``given`` and ``random``; ``given`` is the catalogue order
``--objects``) one full build runs, exactly as ``lfd build-tower --seed S --strategy X`` runs it (same
models, no video). Prints one table per strategy: seed, blocks recognised correctly, stacked, height,
stood, failure class, simulated time, wall time; then a summary per strategy (full five-block towers
that stood 5 s with a 95 % Wilson interval, mean stacked fraction, median wall / simulated time,
recognition rate, mean height) and the median simulated time per phase of a build. A block counts as
stacked as :mod:`lfd.tasks.katana.tower.scoring` defines it (on the tower within tolerances, at rest,
released). The machine's load average is recorded at the start and the end (2 cores shared with other work).

Writes ``data/experiments/tower_eval/results.json`` (every run's metrics), ``table.md`` (the tables) and
each run's outputs under ``runs/<strategy>_seed<S>/``. Models: the stages' default files under
``$LFD_DATA`` or ``./data`` (run ``lfd build-tower`` once to produce missing ones).

    python experiments/tower_eval.py                       # seeds 0-19, three strategies
    python experiments/tower_eval.py --seeds 0 4 --strategies height
    python experiments/tower_eval.py --seeds 0 99 --strategies height --workers 2
    python experiments/tower_eval.py --strategies height --pick-model data/models/lpvds_pick.h5 \
        --place-model data/models/lpvds_place.h5 --out data/experiments/tower_eval_lpvds
    python experiments/tower_eval.py --strategies height --disturb move knock nudge --seeds 40 49 \
        --out data/experiments/tower_disturb

An interrupted evaluation resumes: a rerun with the same ``--out`` keeps every build whose ``metrics.json`` is
there (the settings, models and pace, must match; ``--fresh`` starts again, as it must after a code change).

With ``--disturb`` every scene is built once per kind (``lfd build-tower --disturb K``): the table and summary
then have one row per strategy and kind, with the disturbances applied and noticed, the DS target moves made
while the arm moved, the re-approaches and the re-placements.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from lfd.io.metrics import write_metrics
from lfd.learn.rates import wilson_interval
from lfd.paths import default_data_dir

#: Catalogue order: what ``given`` stacks (the prism third: it shows what ignoring the rules costs).
OBJECTS = ("block_cube", "block_cylinder", "block_prism", "block_brick", "block_small_cube")


#: Phases of a build in the order of the phase table (see ``lfd.tasks.katana.tower.config.PHASES``).
PHASE_ORDER = ("look", "approach", "descent", "grasp", "lift", "transport", "place", "release", "clear", "check",
               "repair", "home", "other", "wait")


def _row(m: dict) -> str:
    return (f"| {m['seed']} | {m['recognised_correctly']}/{len(m['objects'])} | {m['stacked']}/{m['planned']} | "
            f"{m.get('stacked_fraction', float('nan')):.2f} | "
            f"{m['height_m'] * 100:.1f} | {'yes' if m['stood'] else 'no'} | {m['failure'] or '-'} | "
            f"{m['sim_time_s']:.1f} | {m['wall_time_s']:.1f} | {m['cpu_time_s']:.1f} |")


def phase_medians(runs: list[dict]) -> dict[str, float]:
    """Median simulated time [s] per phase over ``runs`` (and of their sum)."""
    out = {p: statistics.median(r.get("phase_s", {}).get(p, 0.0) for r in runs) for p in PHASE_ORDER} if runs else {}
    return out


def summarise(runs: list[dict], n_objects: int) -> dict:
    full = [r for r in runs if r["full_tower"]]
    ratios = [r["wall_time_s"] / r["sim_time_s"] for r in runs]
    cpu_ratios = [r["cpu_time_s"] / r["sim_time_s"] for r in runs]
    lo, hi = wilson_interval(len(full), len(runs))
    return {
        "runs": len(runs), "full_towers": len(full), "full_rate": len(full) / max(len(runs), 1),
        "full_rate_ci95": [lo, hi],
        "stood": sum(r["stood"] for r in runs),
        "mean_height_m": statistics.fmean(r["height_m"] for r in runs) if runs else float("nan"),
        "mean_stacked": statistics.fmean(r["stacked"] for r in runs) if runs else float("nan"),
        "mean_stacked_fraction": statistics.fmean(r.get("stacked_fraction", float("nan")) for r in runs)
        if runs else float("nan"),
        "stacked_fraction_per_seed": {r["seed"]: r.get("stacked_fraction") for r in runs},
        "median_phase_s": phase_medians(runs),
        "median_wall_s": statistics.median(r["wall_time_s"] for r in runs) if runs else float("nan"),
        "median_sim_s": statistics.median(r["sim_time_s"] for r in runs) if runs else float("nan"),
        "median_wall_over_sim": statistics.median(ratios) if ratios else float("nan"),
        "median_cpu_s": statistics.median(r["cpu_time_s"] for r in runs) if runs else float("nan"),
        "median_cpu_over_sim": statistics.median(cpu_ratios) if cpu_ratios else float("nan"),
        "recognised_correctly": sum(r["recognised_correctly"] for r in runs),
        "blocks_seen": n_objects * len(runs),
        "failures": {c: sum(r["failure"] == c for r in runs)
                     for c in sorted({r["failure"] for r in runs if r["failure"]})},
        "disturbances_applied": sum(r.get("disturbances_applied", 0) for r in runs),
        "disturbances_noticed": sum(r.get("disturbances_noticed", 0) for r in runs),
        "responses": {k: sum(r.get("responses", {}).get(k, 0) for r in runs)
                      for k in ("retargets", "reacquisitions", "repairs")},
        "with_untrained": sum(bool(r.get("untrained_moved_m")) for r in runs),
        "untrained_left_alone": sum(bool(r.get("untrained_moved_m")) and r.get("untrained_left_alone", False)
                                    for r in runs),
    }


def finished_run(run_dir: Path, seed: int, strategy: str, disturb: str) -> dict | None:
    """The metrics of a build already finished in ``run_dir`` (its ``metrics.json``, written last) for this
    seed, strategy and disturbance, else None: a rerun of an interrupted evaluation resumes."""
    path = run_dir / "metrics.json"
    if not path.is_file():
        return None
    try:
        m = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    same = m.get("seed") == seed and m.get("strategy") == strategy and m.get("disturb", "none") == disturb
    return m if same else None


def check_settings(out: Path, settings: dict, fresh: bool) -> None:
    """Keep ``settings`` (models, pace, watch) in ``out/settings.json``; refuse to resume runs made with other
    settings, unless ``fresh`` (then the earlier runs are removed)."""
    path = out / "settings.json"
    if path.is_file() and not fresh:
        old = json.loads(path.read_text())
        if old != settings:
            raise SystemExit(f"{out} holds runs made with other settings ({old}); pass --fresh to start again "
                             "or choose another --out")
    if fresh and (out / "runs").is_dir():
        shutil.rmtree(out / "runs")
    out.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(settings, indent=1))


def _load_models(paths: dict) -> dict:
    """Worker state (:mod:`lfd.parallel`): the four models, loaded once per worker (DS models of any
    registered kind, SEDS or LPV-DS, through ``load_ds``)."""
    from lfd.io.calibration_file import load_calibration
    from lfd.learn.dynamical_system import load_ds
    from lfd.tasks.katana.recognition import load_recognition

    return {"calibration": load_calibration(paths["calibration"]), "recognition": load_recognition(paths["pca"]),
            "pick": load_ds(paths["pick"]), "place": load_ds(paths["place"])}


def _build(models: dict, cfg: Any) -> Iterator[dict]:
    """Worker task: one build (a ``TowerConfig``); yields its metrics."""
    from lfd.tasks.katana.tower import build_tower

    yield build_tower(cfg, models=models).metrics()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, nargs=2, default=(0, 19), metavar=("FIRST", "LAST"))
    ap.add_argument("--strategies", nargs="+", default=["height", "given", "random"])
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--backend", default="local", help="local or ray (lfd.parallel); runs' folders are written "
                    "by the worker, results.json and table.md by this process")
    ap.add_argument("--workers", type=int, default=1, help="parallel builds (1: in this process)")
    ap.add_argument("--ray-address", default=None, help="Ray cluster [default: $RAY_ADDRESS, else a local Ray]")
    ap.add_argument("--pick-model", type=Path, default=None, help="DS pick model, SEDS or LPV-DS [default: the "
                    "stage's seds_pick.h5]")
    ap.add_argument("--place-model", type=Path, default=None, help="DS place model, SEDS or LPV-DS")
    ap.add_argument("--disturb", nargs="+", default=["none"], help="disturbance kinds, each run on every scene: "
                    "none, move, knock, nudge (lfd build-tower --disturb)")
    ap.add_argument("--watch", default=None, choices=["on", "off"], help="the looks that notice disturbances "
                    "[default: on with a disturbance]")
    ap.add_argument("--pace", default="servo", help="servo (moves timed from the servo limits) or fixed (the "
                    "earlier fixed speeds and durations: the 'before' of the per-phase comparison)")
    ap.add_argument("--objects", default=",".join(OBJECTS), help="comma-separated objects to scatter (add "
                    "block_unknown for an untrained one) [default: the five trained blocks]")
    ap.add_argument("--fresh", action="store_true", help="remove the runs already in --out and start again "
                    "[default: a build whose metrics.json is there is kept, so a rerun resumes]")
    args = ap.parse_args()
    objects = tuple(o.strip() for o in args.objects.split(",") if o.strip())
    from lfd.parallel import BackendOptions, WorkerPool, WorkerSpec

    backend = BackendOptions(args.backend, args.workers, args.ray_address).validate()

    from lfd.cli.tower import model_paths
    from lfd.tasks.katana.tower import TowerConfig

    data = default_data_dir()
    out = args.out or data / "experiments" / "tower_eval"
    paths = model_paths(data)
    for key, given in (("pick", args.pick_model), ("place", args.place_model)):
        if given is not None:
            from lfd.learn.dynamical_system import is_ds_file

            if not is_ds_file(given):
                raise SystemExit(f"--{key}-model {given} is not a DS model file (SEDS or LPV-DS)")
            paths[key] = given
    check_settings(out, {"models": {k: str(v) for k, v in paths.items()}, "pace": args.pace, "watch": args.watch,
                         "objects": list(objects)}, args.fresh)
    pool = WorkerPool(WorkerSpec(setup=_load_models, work=_build, arg=paths), backend)
    load_start = os.getloadavg()
    results: dict = {"models": {k: str(v) for k, v in paths.items()}, "objects": list(objects), "pace": args.pace,
                     "disturb": list(args.disturb), "watch": args.watch,
                     "load_avg_start": load_start, "runs": {}, "summary": {}}
    lines = []
    t_all = time.perf_counter()
    watch = None if args.watch is None else args.watch == "on"
    for strategy, disturb in [(s, d) for s in args.strategies for d in args.disturb]:
        key = strategy if disturb == "none" else f"{strategy}+{disturb}"
        runs = []
        lines += [f"\n### strategy `{strategy}`" + ("" if disturb == "none" else f", disturbance `{disturb}`") + "\n",
                  "| seed | recognised | stacked | stacked fraction | height [cm] | stood 5 s | failure | sim [s] | "
                  "wall [s] | CPU [s] |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        print(lines[-3].strip(), flush=True)
        cfgs = [TowerConfig(seed=seed, objects=objects, strategy=strategy, calibration=paths["calibration"],
                            pca=paths["pca"], pick_model=paths["pick"], place_model=paths["place"], pace=args.pace,
                            disturb=disturb, watch=watch, out=out / "runs" / f"{key.replace('+', '_')}_seed{seed}")
                for seed in range(args.seeds[0], args.seeds[1] + 1)]
        done = {c.seed: m for c in cfgs if (m := finished_run(c.out, c.seed, strategy, disturb)) is not None}
        for m in done.values():
            runs.append(m)
            print(_row(m) + " (resumed)", flush=True)
        for _, m in pool.imap([c for c in cfgs if c.seed not in done]):  # seed order with 1 local worker
            runs.append(m)
            print(_row(m), flush=True)
        runs.sort(key=lambda m: m["seed"])
        lines += [_row(m) for m in runs]
        results["runs"][key] = runs
        results["summary"][key] = summarise(runs, len(objects))
        write_metrics(out / "results.json", results)
    pool.close()
    results["load_avg_end"] = os.getloadavg()
    results["wall_s"] = time.perf_counter() - t_all
    tail = len(lines)
    lines += ["\n| strategy | full towers stood 5 s [95 % CI] | stood | mean stacked | mean stacked fraction | "
              "mean height [cm] | recognised | median wall / sim [s] | median wall/sim | median CPU/sim |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for strategy, s in results["summary"].items():
        lo, hi = s["full_rate_ci95"]
        lines.append(f"| {strategy} | {s['full_towers']}/{s['runs']} [{lo * 100:.0f}-{hi * 100:.0f} %] | "
                     f"{s['stood']}/{s['runs']} | {s['mean_stacked']:.2f} | {s['mean_stacked_fraction']:.2f} | "
                     f"{s['mean_height_m'] * 100:.1f} | "
                     f"{s['recognised_correctly']}/{s['blocks_seen']} | "
                     f"{s['median_wall_s']:.1f} / {s['median_sim_s']:.1f} | {s['median_wall_over_sim']:.3f} | "
                     f"{s['median_cpu_over_sim']:.3f} |")
    if any(d != "none" for d in args.disturb):
        lines += ["\n| strategy | disturbances applied | noticed | DS target moves while moving | re-approaches | "
                  "re-placements |", "|---|---|---|---|---|---|"]
        for key, s in results["summary"].items():
            r = s["responses"]
            lines.append(f"| {key} | {s['disturbances_applied']} | {s['disturbances_noticed']} | {r['retargets']} | "
                         f"{r['reacquisitions']} | {r['repairs']} |")
    if any(s["with_untrained"] for s in results["summary"].values()):
        lines += ["\n| strategy | builds with an untrained object | left alone (moved <= 1 cm) |", "|---|---|---|"]
        lines += [f"| {key} | {s['with_untrained']} | {s['untrained_left_alone']}/{s['with_untrained']} |"
                  for key, s in results["summary"].items()]
    lines += ["\nMedian simulated time per phase [s]:\n",
              "| strategy | " + " | ".join(PHASE_ORDER) + " | total |", "|---" * (len(PHASE_ORDER) + 2) + "|"]
    for strategy, s in results["summary"].items():
        ph = s["median_phase_s"]
        lines.append(f"| {strategy} | " + " | ".join(f"{ph.get(p, 0.0):.1f}" for p in PHASE_ORDER)
                     + f" | {s['median_sim_s']:.1f} |")
    lines.append(f"\nload average (1/5/15 min) at start {tuple(round(x, 2) for x in load_start)}, at end "
                 f"{tuple(round(x, 2) for x in results['load_avg_end'])}; 2 cores")
    write_metrics(out / "results.json", results)
    (out / "table.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines[tail:]))
    print(f"-> {out / 'results.json'}, {out / 'table.md'}")


if __name__ == "__main__":
    main()
