"""The repeatability floor of every object/surface pair, and one summary of them for the docs.

Runs ``lfd push-floor`` for each pair (resumable: a pair already complete is only re-summarised) with the
settings chosen once: 10 repeats per start state, push lengths 10 and 5 cm alternating over the states,
start perturbation 1 mm per axis and 1.5 deg, 2 mm depth noise, seed 0. Then writes
``data/floor/summary.json`` (every pair's metrics) and ``data/floor/summary.md``.

    python experiments/push_floor_all.py                    # 30 states per pair (15 per push length)
    python experiments/push_floor_all.py --states 60        # resumes each pair up to 60 states
    python experiments/push_floor_all.py --pairs brick:wood --summary-only
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
PAIRS = ("brick:wood", "duck:rubber", "ball:wood", "brick:rubber", "duck:wood", "ball:rubber")


def markdown(summary: dict[str, Any]) -> str:
    lines = ["| pair | push | states x repeats | floor mm [95 % CI] | along / across mm | vision start error "
             "median mm | extrapolation RMSE mm | floor / extrapolation |", "|---|---|---|---|---|---|---|---|"]
    for key, m in summary["pairs"].items():
        for d, f in m["by_distance"].items():
            if d == "all":
                continue
            lo, hi = f["floor_ci95_m"]
            lines.append(f"| {key} | {float(d) * 100:.0f} cm | {f['groups']} x {m['repeats']} | "
                         f"{f['floor_m'] * 1000:.1f} [{lo * 1000:.1f}..{hi * 1000:.1f}] | "
                         f"{f['along_m'] * 1000:.1f} / {f['across_m'] * 1000:.1f} | "
                         f"{f['vision_err_start_median_m'] * 1000:.1f} | {f['extrapolation_rmse_m'] * 1000:.1f} | "
                         f"{f['floor_over_extrapolation']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--pairs", nargs="*", default=list(PAIRS), help="object:surface pairs")
    p.add_argument("--states", type=int, default=30)
    p.add_argument("--repeats", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--summary-only", action="store_true", help="only summarise the pairs already run")
    p.add_argument("--out", type=Path, default=ROOT / "data" / "floor")
    args = p.parse_args(argv)
    summary: dict[str, Any] = {"command": " ".join(["python", *sys.argv]), "pairs": {}}
    for pair in args.pairs:
        obj, surf = pair.split(":")
        folder = args.out / f"{obj}_{surf}"
        if not args.summary_only:
            subprocess.run(["lfd", "push-floor", "--object", obj, "--surface", surf, "--states", str(args.states),
                            "--repeats", str(args.repeats), "--distance", "0.10", "--distance", "0.05",
                            "--seed", str(args.seed), "--out", str(folder)], check=True)
        mfile = folder / "metrics.json"
        if mfile.is_file():
            m = json.loads(mfile.read_text())
            summary["pairs"][f"{obj}_{surf}"] = {k: m[k] for k in ("states", "repeats", "seed", "options", "rows",
                                                                   "usable", "by_distance")}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    (args.out / "summary.md").write_text(markdown(summary))
    print(markdown(summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
