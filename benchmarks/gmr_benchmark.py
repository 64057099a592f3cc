"""GMR speed: lfd.learn.GMR vs the ``gmr`` PyPI package on the same model (K = 6, 3-D in, 3-D out).

Fits one GMM (EM, seeded) to a synthetic 6-D data set, then times on the same parameters:
a batch of 100,000 queries (best of several repeats) and a single query (mean over many calls).
Prints a table, checks that both libraries give the same conditional means, and writes the figures (wall
times, and the process's CPU time and load average so that a run under load is recognisable) to
``--out``/results.json (default ``data/benchmarks/gmr``).

    python benchmarks/gmr_benchmark.py [--n 100000] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

from lfd.learn import GMR, GaussianMixture


def best_of(f, repeats: int) -> float:
    f()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def per_call(f, n: int) -> float:
    f()
    t = time.perf_counter()
    for _ in range(n):
        f()
    return (time.perf_counter() - t) / n


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None, help="folder of results.json [default: data/benchmarks/gmr]")
    args = ap.parse_args()
    cpu0 = time.process_time()
    rng = np.random.default_rng(args.seed)
    X = rng.standard_normal((5000, 3))
    Y = np.column_stack([np.sin(X[:, 0]) + X[:, 1], np.cos(X[:, 1]) * X[:, 2], X[:, 0] * X[:, 2]])
    gmm = GaussianMixture().fit(np.hstack([X, Y + 0.1 * rng.standard_normal(Y.shape)]), 6, seed=args.seed)
    ours = GMR.from_gmm(gmm, [0, 1, 2], [3, 4, 5])
    Q = rng.standard_normal((args.n, 3))
    q1 = Q[0].copy()
    rows = [("lfd batch", best_of(lambda: ours.predict(Q), 7)), ("lfd single (predict_one)",
            per_call(lambda: ours.predict_one(q1), 20_000))]
    ref_mean = None
    try:
        from gmr import GMM

        theirs = GMM(6, priors=gmm.priors, means=gmm.means, covariances=gmm.covariances,
                     random_state=np.random.RandomState(args.seed))
        idx = np.array([0, 1, 2])
        rows.append(("gmr batch", best_of(lambda: theirs.predict(idx, Q), 3)))
        rows.append(("gmr single", per_call(lambda: theirs.predict(idx, q1[None]), 500)))
        ref_mean = theirs.predict(idx, Q[:1000])
    except ImportError:
        print("gmr not installed (pip install gmr): lfd numbers only")
    print(f"| what | time | (N = {args.n}, K = 6, 3-D in, 3-D out) |")
    print("|---|---|---|")
    for name, t in rows:
        unit = f"{t * 1e3:.2f} ms" if "batch" in name else f"{t * 1e6:.1f} us"
        print(f"| {name} | {unit} | |")
    err = None
    if ref_mean is not None:
        err = float(np.abs(ours.predict(Q[:1000]) - ref_mean).max())
        print(f"max |lfd - gmr| over 1000 queries: {err:.2e}")
    from lfd.paths import default_data_dir

    out = args.out or default_data_dir() / "benchmarks" / "gmr"
    out.mkdir(parents=True, exist_ok=True)
    res = {"command": f"python benchmarks/gmr_benchmark.py --n {args.n} --seed {args.seed}", "n": args.n, "K": 6,
           "seconds": {name: t for name, t in rows}, "max_abs_diff": err, "cpu_s": time.process_time() - cpu0,
           "load_average_1min": os.getloadavg()[0]}
    (out / "results.json").write_text(json.dumps(res, indent=2) + "\n")
    print(f"load average {res['load_average_1min']:.1f} -> {out / 'results.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
