"""Collect the study's six push datasets (3 objects x 2 surfaces, 50 trials each) and report on them.

What it shows:

1. Throughput of ``collect_pushes`` with 1 and 2 worker processes on this machine (trials/min on
   the same 10 brick-on-wood trials, written to throwaway files).
2. The six datasets (``data/pushes/<object>_<surface>/pushes.h5``, resumable: rerun to continue)
   that feed the push-effect models.
3. Vision position error against ground truth, per object (median; at rest and while tracking).
4. That the objects behave differently: travelled distance, yaw change and outcome flags per object
   and surface (a table and ``push_travel.png``, box plots).

Prints the tables; writes ``results.json``, ``push_travel.png`` and ``summary.md`` into
``--out`` (default ``data/pushes``). Run: ``python experiments/collect_push_datasets.py [--n 50]
[--workers 2] [--bench 10]``.
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from pathlib import Path

import numpy as np

from lfd.io.metrics import write_metrics
from lfd.io.push_dataset import PushDataset
from lfd.tasks.ur10.cell import OBJECT_NAMES, SURFACE_NAMES
from lfd.tasks.ur10.collection import CollectionConfig, collect_pushes


def bench(out: Path, n: int, seed: int) -> dict[str, float]:
    """Trials per minute with 1 and 2 workers on the same trials (fresh files)."""
    rates = {}
    for workers in (1, 2):
        path = out / "bench" / f"w{workers}.h5"
        if path.exists():
            path.unlink()
        cfg = CollectionConfig("brick", "wood", n, str(path), seed=seed, workers=workers, episode_len=max(1, n // 2))
        t0 = time.perf_counter()
        s = collect_pushes(cfg)
        wall = time.perf_counter() - t0
        rates[f"workers_{workers}"] = s.new_trials / (wall / 60.0)
        print(f"  {workers} worker(s): {s.new_trials} trials in {wall:.1f} s = {rates[f'workers_{workers}']:.1f} "
              "trials/min (including start-up)")
    shutil.rmtree(out / "bench", ignore_errors=True)
    return rates


def analyse(path: Path) -> dict[str, object]:
    attrs = PushDataset.open(path).trial_attrs()
    ex = [a for a in attrs.values() if a["executed"]]
    skipped: dict[str, int] = {}
    for a in attrs.values():
        for r in json.loads(a["skipped_attempts"]):
            skipped[r] = skipped.get(r, 0) + 1

    def arr(key: str, rows: list) -> np.ndarray:
        return np.array([float(a[key]) for a in rows], dtype=float)

    travel = arr("travelled_m", ex)
    return {
        "trials": len(attrs), "executed": len(ex),
        "travel_m": travel.tolist(),
        "travel_median_m": float(np.median(travel)) if len(ex) else float("nan"),
        "travel_p90_m": float(np.percentile(travel, 90)) if len(ex) else float("nan"),
        "travel_over_10cm_frac": float(np.mean(travel > 0.10)) if len(ex) else float("nan"),
        "abs_yaw_median_deg": float(np.median(np.abs(arr("yaw_change_deg", ex)))) if len(ex) else float("nan"),
        "lateral_median_m": float(np.median(arr("lateral_m", ex))) if len(ex) else float("nan"),
        "flags": {k: int(sum(bool(a[k]) for a in attrs.values()))
                  for k in ("success", "slipped", "toppled", "stuck", "skipped")},
        "skipped_attempts": skipped,
        "resets": int(sum(int(a["resets"]) for a in attrs.values())),
        "vision_err_start_mm": arr("vision_err_start_mm", list(attrs.values())).tolist(),
        "vision_err_track_mm": arr("vision_err_median_mm", ex).tolist(),
    }


def plot(results: dict[str, dict], path: Path) -> None:
    from lfd.viz.push_model_plots import plot_push_travel

    keys = [f"{o}_{s}" for o in OBJECT_NAMES for s in SURFACE_NAMES]
    plot_push_travel(path, {k: np.array(results[k]["travel_m"]) for k in keys},
                     {k: np.asarray(results[k]["yaw_abs"]) for k in keys})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=50)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--bench", type=int, default=10, help="trials per throughput run (0 = skip)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("data/pushes"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    results: dict[str, dict] = {}
    rates = {}
    if args.bench:
        print(f"throughput on {args.bench} brick-on-wood trials:")
        rates = bench(args.out, args.bench, args.seed + 100)
    wall0 = time.perf_counter()
    for o in OBJECT_NAMES:
        for s in SURFACE_NAMES:
            path = args.out / f"{o}_{s}" / "pushes.h5"
            t0 = time.perf_counter()
            summ = collect_pushes(CollectionConfig(o, s, args.n, str(path), seed=args.seed, workers=args.workers))
            if summ.new_trials:
                write_metrics(path.parent / "metrics.json", summ.metrics())
            r = analyse(path)
            r["yaw_abs"] = [abs(float(a["yaw_change_deg"])) for a in PushDataset.open(path).trial_attrs().values()
                            if a["executed"]]
            results[f"{o}_{s}"] = r
            print(f"{o:5s} {s:6s}: {r['trials']} trials ({summ.new_trials} new in {time.perf_counter() - t0:.0f} s), "
                  f"{r['executed']} pushed")
    total_wall = time.perf_counter() - wall0

    lines = ["| object | surface | pushed | travel median [cm] | travel p90 [cm] | > 10 cm | |yaw| median "
             "[deg] | success | slipped | toppled | stuck | skipped | redrawn directions |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for k, r in results.items():
        o, s = k.split("_")
        f = r["flags"]
        redraw = ", ".join(f"{a} {b}" for a, b in sorted(r["skipped_attempts"].items())) or "-"
        lines.append(f"| {o} | {s} | {r['executed']} | {r['travel_median_m'] * 100:.1f} | "
                     f"{r['travel_p90_m'] * 100:.1f} | {r['travel_over_10cm_frac'] * 100:.0f}% | "
                     f"{r['abs_yaw_median_deg']:.1f} | {f['success']} | {f['slipped']} | {f['toppled']} | "
                     f"{f['stuck']} | {f['skipped']} | {redraw} |")
    vis = ["| object | vision error at rest, median [mm] | while tracking (push), median [mm] |",
           "|---|---|---|"]
    per_object = {}
    for o in OBJECT_NAMES:
        rest = np.concatenate([results[f"{o}_{s}"]["vision_err_start_mm"] for s in SURFACE_NAMES])
        track = np.concatenate([results[f"{o}_{s}"]["vision_err_track_mm"] for s in SURFACE_NAMES])
        per_object[o] = {"rest_mm": float(np.nanmedian(rest)), "track_mm": float(np.nanmedian(track))}
        vis.append(f"| {o} | {per_object[o]['rest_mm']:.1f} | {per_object[o]['track_mm']:.1f} |")
    total = sum(r["trials"] for r in results.values())
    rate_txt = ", ".join(f"{k.replace('_', ' ')}: {v:.1f} trials/min" for k, v in rates.items())
    text = "\n".join([*lines, "", *vis, "", f"throughput: {rate_txt or 'not measured'}",
                      f"datasets: {total} trials, this run {total_wall:.0f} s with {args.workers} workers"])
    print(text)
    plot(results, args.out / "push_travel.png")
    (args.out / "summary.md").write_text(text + "\n")
    write_metrics(args.out / "results.json", {"datasets": {k: {kk: vv for kk, vv in r.items()
                                                                if kk not in ("travel_m", "yaw_abs")}
                                                           for k, r in results.items()},
                                              "vision_per_object": per_object, "trials_per_min": rates,
                                              "wall_s": total_wall})
    print(f"wrote {args.out / 'push_travel.png'}, {args.out / 'summary.md'}, {args.out / 'results.json'}")


if __name__ == "__main__":
    main()
