"""Ray backend overhead: push-collection trials/min with the local and the Ray backend, 1 and 2 workers.

What it shows: the same seeded UR-10 push trials (``lfd collect pushes --object brick --surface wood
--n 30 --seed 2001``, through :func:`lfd.tasks.ur10.collection.collect_pushes`, each run into a fresh
temporary file) with ``--backend local`` and ``--backend ray`` (a local Ray started with ``--workers``
CPUs, as the CLI does without ``$RAY_ADDRESS``), 1 and 2 workers. For each run: wall-clock
trials/min as a user sees it (Ray start-up and cell loading included), the time to the first
written trial, the rate over the trial phase (first to last written trial), the driver's CPU
seconds, the load average before and after, and whether its trials equal the first run's trial for
trial (direction, poses, labels). It prints a table and writes ``results.json``.

    python benchmarks/backend_overhead.py                      # brick / wood, n 30, seed 2001, all four runs
    python benchmarks/backend_overhead.py --repeat 2           # twice, interleaved (medians; for a loaded machine)
    python benchmarks/backend_overhead.py --n 10 --runs local:1 ray:1   # a quick look

Timings on a loaded machine are distorted by the other load (the load average is recorded with each
run); Ray actors are not children of this process, so their CPU time is not in ``driver_cpu_s``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

OUT_DIR = Path(__file__).resolve().parents[1] / "data" / "benchmarks" / "backend_overhead"
COMPARED = ("theta", "executed", "success", "slipped", "toppled", "stuck", "skipped", "start_pose", "end_pose",
            "next_pose", "start_pos_vision", "end_pos_vision")


def _cpu(who: int) -> float:
    r = resource.getrusage(who)
    return r.ru_utime + r.ru_stime


def _trials(path: Path) -> dict[int, dict[str, Any]]:
    import numpy as np

    from lfd.io.push_dataset import PushDataset

    def plain(v: Any) -> Any:  # vectors are arrays in schema 2: compare them as lists
        return v.tolist() if isinstance(v, np.ndarray) else v

    return {i: {k: plain(a.get(k)) for k in COMPARED} for i, a in PushDataset.open(path).trial_attrs().items()}


def run_one(args: argparse.Namespace, backend: str, workers: int, out: Path) -> tuple[dict[str, Any], dict]:
    """One collection into ``out``: its timing figures and its trials' compared attributes."""
    from lfd.tasks.ur10.collection import CollectionConfig, collect_pushes

    config = CollectionConfig(object=args.object, surface=args.surface, n=args.n, out=str(out), seed=args.seed,
                              workers=workers).validate()
    stamps: list[float] = []

    def progress(done: int, total: int) -> None:
        if done > 0:
            stamps.append(time.perf_counter())

    load0 = os.getloadavg()
    cpu0, kids0 = _cpu(resource.RUSAGE_SELF), _cpu(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    summary = collect_pushes(config, progress=progress, backend=backend)
    wall = time.perf_counter() - t0
    row = {
        "backend": backend, "workers": workers, "n": summary.new_trials, "wall_s": wall,
        "trials_per_min": summary.new_trials / (wall / 60.0),
        "first_trial_s": stamps[0] - t0 if stamps else float("nan"),
        "trial_phase_per_min": (len(stamps) - 1) / ((stamps[-1] - stamps[0]) / 60.0)
        if len(stamps) > 1 and stamps[-1] > stamps[0] else float("nan"),
        "driver_cpu_s": _cpu(resource.RUSAGE_SELF) - cpu0,
        "local_worker_cpu_s": _cpu(resource.RUSAGE_CHILDREN) - kids0 if backend == "local" else None,
        "executed": summary.executed, "load_avg_start": load0, "load_avg_end": os.getloadavg(),
    }
    return row, _trials(out)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--object", default="brick")
    p.add_argument("--surface", default="wood")
    p.add_argument("--n", type=int, default=30)
    p.add_argument("--seed", type=int, default=2001)
    p.add_argument("--runs", nargs="+", default=["local:1", "ray:1", "local:2", "ray:2"],
                   help="BACKEND:WORKERS, in the order run")
    p.add_argument("--repeat", type=int, default=1, help="passes over --runs (interleaved); medians are reported")
    p.add_argument("--out", type=Path, default=OUT_DIR)
    args = p.parse_args()
    runs = [(r.split(":")[0], int(r.split(":")[1])) for r in args.runs] * args.repeat
    import lfd

    print(f"lfd from {Path(lfd.__file__).parent}; python {sys.version.split()[0]}", flush=True)
    rows, reference = [], None
    with tempfile.TemporaryDirectory() as tmp:
        for k, (backend, workers) in enumerate(runs):  # a fresh file per run (never a resume)
            row, trials = run_one(args, backend, workers, Path(tmp) / f"run{k}_{backend}_{workers}.h5")
            reference = reference or trials
            row["same_trials_as_first_run"] = trials == reference
            rows.append(row)
            print(f"{backend:5s} {workers} worker(s): {row['trials_per_min']:5.1f} trials/min "
                  f"(wall {row['wall_s']:.1f} s, first trial after {row['first_trial_s']:.1f} s, trial phase "
                  f"{row['trial_phase_per_min']:.1f}/min), load {row['load_avg_start'][0]:.1f}, same trials: "
                  f"{row['same_trials_as_first_run']}", flush=True)
    summary = []
    for backend, workers in dict.fromkeys(runs):
        mine = [r for r in rows if (r["backend"], r["workers"]) == (backend, workers)]
        summary.append({"backend": backend, "workers": workers, "runs": len(mine),
                        **{k: statistics.median(r[k] for r in mine)
                           for k in ("trials_per_min", "first_trial_s", "trial_phase_per_min", "wall_s")},
                        "all_same_trials": all(r["same_trials_as_first_run"] for r in mine)})
    local = {s["workers"]: s["trials_per_min"] for s in summary if s["backend"] == "local"}
    for s in summary:
        if s["backend"] == "ray" and s["workers"] in local:
            s["ray_vs_local"] = s["trials_per_min"] / local[s["workers"]]
        print(f"median {s['backend']:5s} {s['workers']}: {s['trials_per_min']:.1f} trials/min, first trial after "
              f"{s['first_trial_s']:.1f} s" + (f", ray/local {s['ray_vs_local']:.2f}" if "ray_vs_local" in s else ""))
    result = {"command": "python benchmarks/backend_overhead.py " + " ".join(sys.argv[1:]),
              "object": args.object, "surface": args.surface, "n": args.n, "seed": args.seed,
              "repeat": args.repeat, "cores": os.cpu_count(), "summary": summary, "runs": rows}
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "results.json"
    path.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
