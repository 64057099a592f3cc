"""Combine a tuning-set and a confirmation-set run of ``lasa_benchmark.py --seeds ...`` (same method) into the
figures over all single-pattern motions, per seed and their mean, with the multi-pattern motions per motion.

    python benchmarks/lasa_combine.py data/benchmarks/lasa_clfds data/benchmarks/lasa_clfds_confirmation \
        --method clfds --out data/benchmarks/lasa_clfds_all

Prints a summary and writes ``metrics.json`` under ``--out``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from lfd.io.metrics import write_metrics

FIGURES = ("rmse_test", "edot_test", "dtwd_test")


def _rows(path: Path, method: str) -> dict[str, list[dict]]:
    m = json.loads((path / "metrics.json").read_text())
    per = m.get("per_seed") or {str(m["summary"]["settings"]["seed"]): m}
    return {seed: v["shapes"][method] for seed, v in per.items()}


def combine(tuning: Path, confirmation: Path, method: str) -> dict:
    """Per seed: means over the single-pattern motions of both runs (and of each set), fit times, stability,
    far-start figures over every motion; the multi-pattern rows per motion."""
    t, c = _rows(tuning, method), _rows(confirmation, method)
    out: dict = {"per_seed": {}}
    for seed in sorted(set(t) & set(c)):
        single_c = [r for r in c[seed] if not r["multi_pattern"]]
        multi = [r for r in t[seed] + c[seed] if r["multi_pattern"]]
        single = [r for r in t[seed] if not r["multi_pattern"]] + single_c
        every = single + multi
        out["per_seed"][seed] = {
            "n_single_pattern": len(single),
            "single_pattern": {f: float(np.mean([r[f] for r in single])) for f in FIGURES},
            "tuning": {f: float(np.mean([r[f] for r in t[seed]])) for f in FIGURES},
            "confirmation_single_pattern": {f: float(np.mean([r[f] for r in single_c])) for f in FIGURES},
            "median_train_s": float(np.median([r["train_s"] for r in single])),
            "median_train_cpu_s": float(np.median([r["train_cpu_s"] for r in single])),
            "stable_models": int(sum(r["max_eig"] < 0 for r in every)), "n_models": len(every),
            "min_stable_fraction": float(min(r["stable_fraction"] for r in every)),
            "far_min_arrive_fraction": float(min(r["far_arrive_fraction"] for r in every)),
            "far_max_excursion": float(max(r["far_max_excursion"] for r in every)),
            "far_max_arrive_time_s": float(max(r["far_arrive_time_max_s"] for r in every)),
            "multi_pattern": {r["shape"]: {k: r[k] for k in ("K", *FIGURES, "stable_fraction", "far_arrive_fraction",
                                                             "far_max_excursion", "n_train", "n_test")}
                              for r in multi},
        }
    seeds = list(out["per_seed"].values())
    out["mean_over_seeds_single_pattern"] = {f: float(np.mean([s["single_pattern"][f] for s in seeds]))
                                             for f in FIGURES}
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("tuning", type=Path)
    ap.add_argument("confirmation", type=Path)
    ap.add_argument("--method", default="clfds")
    ap.add_argument("--out", type=Path, default=Path("data/benchmarks/lasa_all"))
    args = ap.parse_args()
    res = combine(args.tuning, args.confirmation, args.method)
    for seed, s in res["per_seed"].items():
        sp = s["single_pattern"]
        print(f"seed {seed}: {s['n_single_pattern']} single-pattern RMSE {sp['rmse_test']:.2f} e_dot "
              f"{sp['edot_test']:.4f} DTWD {sp['dtwd_test']:.0f}; median fit {s['median_train_cpu_s']:.2f} s cpu; "
              f"stable {s['stable_models']}/{s['n_models']}, min arrive {s['min_stable_fraction']:.2f}, 48 starts "
              f"{s['far_min_arrive_fraction']:.2f}, excursion {s['far_max_excursion']:.2f}")
    args.out.mkdir(parents=True, exist_ok=True)
    write_metrics(args.out / "metrics.json", res)
    print(f"wrote {args.out / 'metrics.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
