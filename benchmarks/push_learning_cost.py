"""The cost of learning by doing: what ``push-to --learn`` adds to each push, without the simulation.

Per push, ``--learn`` writes one record to the experience file (its own part file, renamed into place, and the
index rebuilt) and updates the model (running sums and one 8 x 8 solve). This times both on ``--pushes`` made-up
pushes into a fresh file, and the start-up cost of reopening a file of that many pushes (learning them all first).
Writes ``data/benchmarks/push_learning_cost/metrics.json``.

    python benchmarks/push_learning_cost.py --pushes 200
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pushes", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="data/benchmarks/push_learning_cost")
    args = ap.parse_args(argv)
    from lfd.io.metrics import write_metrics
    from lfd.learn.push_learning import travel_prior
    from lfd.tasks.ur10 import push_experience as pe
    from lfd.tasks.ur10.cycle import Outcome

    rng = np.random.default_rng(args.seed)
    prior = travel_prior((0.02, 0.12))
    record_s, update_s = [], []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "experience.h5"
        exp = pe.PushExperience(path, "slab", "wood", prior)
        for _ in range(args.pushes):
            s, t, d = rng.uniform(-0.4, 0.4, 2), rng.uniform(-np.pi, np.pi), rng.uniform(0.02, 0.12)
            e = s + (0.8 * d + 0.01) * np.array([np.cos(t), np.sin(t)])
            oc = Outcome(True, False, False, False, 0.8 * d + 0.01, 0.0, 0.8 * d + 0.01, 0.04)
            cycle = SimpleNamespace(start=np.r_[s, 0.02], end=np.r_[e, 0.02], theta=t, distance=d, outcome=oc,
                                    executed=True, still=True, settle_s=0.4, reason="pushed",
                                    track_time=np.linspace(0, 1, 20), track_pos=np.zeros((20, 3)))
            t0 = time.perf_counter()
            exp.record(cycle, np.r_[s, 0.02], np.r_[e, 0.02], goal=(0.3, 0.2), seed=0)
            t1 = time.perf_counter()
            exp.model()
            update_s.append(time.perf_counter() - t1)
            record_s.append(t1 - t0)
        t0 = time.perf_counter()
        again = pe.PushExperience(path, "slab", "wood", prior)
        reopen_s = time.perf_counter() - t0
        assert again.prior_pushes == args.pushes
    r, u = np.array(record_s), np.array(update_s)
    metrics = {"pushes": args.pushes, "record_ms_median": float(np.median(r) * 1e3),
               "record_ms_last10": float(np.mean(r[-10:]) * 1e3), "update_ms_median": float(np.median(u) * 1e3),
               "reopen_s": reopen_s}
    Path(args.out).mkdir(parents=True, exist_ok=True)
    write_metrics(Path(args.out) / "metrics.json", metrics)
    print(json.dumps(metrics, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
