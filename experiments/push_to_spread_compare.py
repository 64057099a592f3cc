"""Side by side: closed-loop push-to runs with two model configurations on the same pairs (``push_to_eval.py`` folders).

Reads ``summary.json`` of each ``--run LABEL=DIR`` (rebuilding it from the folder's results at the tolerance the
runs used) and writes one results file (``--out``, JSON) and a markdown table beside it: per run the runs, the
share within the tolerance by ground truth with its Wilson 95 % interval, the ratio of mean pushes to the mean
direct-line count, the final errors within 1 / 2 / 3 cm, the wall time per run, and the per-object counts.

    python experiments/push_to_spread_compare.py --run best=data/experiments/push_to_spread/best_seed7 \\
        --run linear=data/experiments/push_to_spread/linear_seed7 --out data/experiments/push_to_spread/compare.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))


def main(argv: list[str] | None = None) -> int:
    from push_to_eval import summarize

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", action="append", required=True, metavar="LABEL=DIR", help="a push_to_eval.py folder")
    ap.add_argument("--out", required=True, help="the results file (.json); the table goes beside it (.md)")
    ap.add_argument("--command", action="append", default=[], help="the command that made a run (recorded)")
    args = ap.parse_args(argv)
    runs: dict[str, dict] = {}
    lines = ["| run | tolerance | runs | within tolerance (true) | Wilson 95 % | ratio pushes / direct line | "
             "final within 1 / 2 / 3 cm | ball / brick / duck | forward / inverse | wall per run (mean / median) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for spec in args.run:
        label, _, folder = spec.partition("=")
        rows = [r for f in sorted(Path(folder).glob("results_*.json")) for r in json.loads(f.read_text())]
        if not rows:
            print(f"--run {spec}: no results_<object>.json in {folder}", file=sys.stderr)
            return 2
        tol = float(rows[0].get("tolerance", 0.03))
        s = summarize(Path(folder), tol)
        per_obj = {o: sum(r["reached_true"] for r in rows if r["object"] == o) for o in ("ball", "brick", "duck")}
        n_obj = {o: sum(r["object"] == o for r in rows) for o in ("ball", "brick", "duck")}
        per_pl = {p: sum(r["reached_true"] for r in rows if r["planner"] == p) for p in ("forward", "inverse")}
        n_pl = {p: sum(r["planner"] == p for r in rows) for p in ("forward", "inverse")}
        o = s["overall"]
        runs[label] = {"folder": folder, "tolerance_m": tol, "overall": o, "per_object_reached": per_obj,
                       "per_object_runs": n_obj, "per_planner_reached": per_pl, "per_planner_runs": n_pl,
                       "per_object_planner": s["per_object_planner"],
                       "models": sorted({r.get("model_name", "") for r in rows}),
                       "use_spread": sorted({bool(r.get("use_spread", False)) for r in rows})}
        lo, hi = o["reached_true_wilson95"]
        fw = o["final_within_true"]
        lines.append(f"| {label} | {tol * 100:g} cm | {o['runs']} | {o['reached_true']} "
                     f"({o['reached_true_share'] * 100:.1f} %) | {lo * 100:.1f}-{hi * 100:.1f} % | "
                     f"{o['ratio_mean_pushes_to_direct']:.2f} | {fw['0.01']} / {fw['0.02']} / {fw['0.03']} | "
                     + " / ".join(f"{per_obj[k]} of {n_obj[k]}" for k in per_obj) + " | "
                     + " / ".join(f"{per_pl[k]} of {n_pl[k]}" for k in per_pl)
                     + f" | {o['mean_wall_s']:.0f} / {o['median_wall_s']:.0f} s |")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"runs": runs, "commands": args.command}, indent=1))
    out.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
