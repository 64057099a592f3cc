"""LASA handwriting benchmark of SEDS, following ``../shared/lasa/PROTOCOL.md``.

For every ``*.mat`` shape in the folder given by ``--lasa`` (or env ``LFD_LASA``): demos 1-4 train,
5-7 test, every 2nd sample; K by GMM-BIC (up to 15); SEDS with the ``mse`` objective; RMSE, e_dot and
DTWD on train and test demos; training time of one fit at the chosen K; and the stable fraction: rollouts
from the test demos' starts and from 100 random starts in the 20%-enlarged bounding box that end within
1.0 of the target within 20,000 forward-Euler steps of 0.01 s.

Prints a table next to the published baseline and writes ``lasa_benchmark.md`` and ``metrics.json``
under ``--out`` (default ``data/benchmarks/lasa``).

    python benchmarks/lasa_benchmark.py --lasa ../shared/lasa
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

# One fit is many small (K, N, d) products: multithreaded BLAS only adds synchronisation, and on the shared
# 2-core machine it doubled the training time (GShape K=5: 1.2 s vs 0.6 s). Pin it to one thread unless the
# caller sets these variables; must happen before numpy is imported.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

from lfd.io.demos import load_lasa, stack_demos  # noqa: E402
from lfd.io.metrics import write_metrics  # noqa: E402
from lfd.learn.metrics import converged_fraction, evaluate_ds, random_starts  # noqa: E402
from lfd.learn.seds import choose_k, fit_seds_trials  # noqa: E402

# Published SEDS baseline (PROTOCOL.md): K, RMSE test, e_dot test, DTWD test.
BASELINE = {
    "Angle": (5.0, 9.24, 0.028, 1171), "CShape": (7.5, 7.51, 0.104, 19540),
    "DoubleBendedLine": (5.4, 2.96, 0.149, 7120), "GShape": (5.8, 4.32, 0.055, 3364),
    "heee": (4.9, 6.01, 0.071, 5972), "JShape": (5.0, 5.06, 0.111, 819), "Leaf_1": (5.5, 5.81, 0.216, 7768),
    "Line": (4.1, 14.41, 0.078, 244), "LShape": (4.0, 7.07, 0.060, 624), "NShape": (6.0, 9.60, 0.117, 4621),
    "PShape": (4.7, 3.62, 0.039, 1900), "RShape": (4.7, 4.84, 0.101, 935), "Saeghe": (4.8, 5.39, 0.192, 1705),
    "Sharpc": (4.0, 7.29, 0.069, 2359), "Snake": (4.0, 5.02, 0.144, 4505), "Spoon": (4.9, 2.52, 0.025, 486),
    "Sshape": (4.0, 7.81, 0.102, 5392), "Trapezoid": (8.1, 4.43, 0.043, 864), "Worm": (5.2, 2.19, 0.035, 396),
    "WShape": (5.5, 5.65, 0.112, 1716),
}


def run_shape(path: Path, args: argparse.Namespace) -> dict:
    demos = [d.subsample(2) for d in load_lasa(path)]
    train, test = demos[:4], demos[4:7]
    X, Xd, att = stack_demos(train)
    K = args.K or choose_k(X, Xd, k_max=15, seed=args.seed, subsample=args.bic_subsample)
    best, runs = fit_seds_trials(X, Xd, K, trials=args.trials, seed=args.seed, objective=args.objective,
                                 max_iter=args.max_iter, attractor=att, margin=args.margin, init=args.init,
                                 gating_iter=args.gating_iter)
    model = best.model
    ev_train = evaluate_ds(model, [(d.pos, d.vel) for d in train])
    ev_test = evaluate_ds(model, [(d.pos, d.vel) for d in test])
    rng = np.random.default_rng(args.seed)
    starts = np.vstack([np.array([d.pos[0] for d in test]),
                        random_starts(np.vstack([d.pos for d in demos]), 100, rng, enlarge=0.2)])
    stable = converged_fraction(model, starts, dt=0.01, max_steps=20_000, tol=1.0)
    return {
        "shape": path.stem, "K": K, "rmse_train": ev_train.rmse, "rmse_test": ev_test.rmse,
        "edot_train": ev_train.edot, "edot_test": ev_test.edot, "dtwd_train": ev_train.dtwd,
        "dtwd_test": ev_test.dtwd, "train_s": statistics.median(r.time_s for r in runs),
        "stable_fraction": stable, "max_eig": best.max_eig, "final_error": best.final_error,
        "iterations": best.iterations,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lasa", default=os.environ.get("LFD_LASA"), help="folder of LASA .mat files")
    ap.add_argument("--out", default="data/benchmarks/lasa")
    ap.add_argument("--K", type=int, default=None, help="fixed K (default: GMM-BIC up to 15)")
    ap.add_argument("--objective", default="mse", choices=["mse", "likelihood"])
    ap.add_argument("--max-iter", type=int, default=300)
    ap.add_argument("--trials", type=int, default=1)
    ap.add_argument("--margin", type=float, default=0.05, help="SEDS contraction margin (relative)")
    ap.add_argument("--init", default="ls", choices=["ls", "em"],
                    help="A_k initialisation: least squares under the EM gating (ls) or EM's own (em)")
    ap.add_argument("--gating-iter", type=int, default=None,
                    help="first iterations with the EM gating fixed (default max_iter // 3; 0: none)")
    ap.add_argument("--bic-subsample", type=int, default=20, help="BIC on every n-th training sample")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--shapes", nargs="*", default=None, help="subset of shape names")
    args = ap.parse_args()
    if not args.lasa or not Path(args.lasa).is_dir():
        print("error: give the LASA folder with --lasa DIR or LFD_LASA", file=sys.stderr)
        return 2
    files = sorted(Path(args.lasa).glob("*.mat"), key=lambda p: p.stem.lower())
    if args.shapes:
        files = [f for f in files if f.stem in args.shapes]
    rows = []
    t0 = time.perf_counter()
    for f in files:
        row = run_shape(f, args)
        rows.append(row)
        print(f"{row['shape']:>17s} K={row['K']:2d} rmse {row['rmse_train']:.2f}/{row['rmse_test']:.2f} "
              f"edot {row['edot_test']:.3f} dtwd {row['dtwd_test']:.0f} train {row['train_s']:.2f}s "
              f"stable {row['stable_fraction']:.2f}", flush=True)
    head = ("| shape | K | RMSE train | RMSE test | e_dot test | DTWD test | train s | stable | "
            "base K | base RMSE test | base e_dot test | base DTWD test |")
    lines = [head, "|" + "---|" * 12]
    for r in rows:
        b = BASELINE.get(r["shape"], (float("nan"),) * 4)
        lines.append(f"| {r['shape']} | {r['K']} | {r['rmse_train']:.2f} | {r['rmse_test']:.2f} | "
                     f"{r['edot_test']:.3f} | {r['dtwd_test']:.0f} | {r['train_s']:.2f} | "
                     f"{r['stable_fraction']:.2f} | {b[0]} | {b[1]:.2f} | {b[2]:.3f} | {b[3]:.0f} |")
    based = [BASELINE[r["shape"]] for r in rows if r["shape"] in BASELINE]
    summary = {
        "n_shapes": len(rows),
        "mean_rmse_test": float(np.mean([r["rmse_test"] for r in rows])),
        "mean_edot_test": float(np.mean([r["edot_test"] for r in rows])),
        "mean_dtwd_test": float(np.mean([r["dtwd_test"] for r in rows])),
        "median_train_s": float(np.median([r["train_s"] for r in rows])),
        "stable_models": int(sum(r["max_eig"] < 0 for r in rows)),
        "min_stable_fraction": float(min(r["stable_fraction"] for r in rows)),
        "baseline_mean_rmse_test": float(np.mean([b[1] for b in based])) if based else None,
        "baseline_mean_dtwd_test": float(np.mean([b[3] for b in based])) if based else None,
        "wall_s": time.perf_counter() - t0,
        "settings": {"objective": args.objective, "max_iter": args.max_iter, "trials": args.trials,
                     "seed": args.seed, "K": args.K or "bic", "margin": args.margin, "init": args.init,
                     "gating_iter": args.gating_iter if args.gating_iter is not None else args.max_iter // 3,
                     "bic_subsample": args.bic_subsample},
    }
    lines.append(f"| **mean** | | | {summary['mean_rmse_test']:.2f} | {summary['mean_edot_test']:.3f} | "
                 f"{summary['mean_dtwd_test']:.0f} | {summary['median_train_s']:.2f} (median) | "
                 f"{summary['min_stable_fraction']:.2f} (min) | | {summary['baseline_mean_rmse_test'] or 0:.2f} | | "
                 f"{summary['baseline_mean_dtwd_test'] or 0:.0f} |")
    table = "\n".join(lines)
    print(table)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "lasa_benchmark.md").write_text(table + "\n")
    write_metrics(out / "metrics.json", {"summary": summary, "shapes": rows})
    print(f"wrote {out / 'lasa_benchmark.md'} and {out / 'metrics.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
