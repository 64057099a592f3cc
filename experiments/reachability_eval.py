"""Reachability maps and the share of the table from which the push planner finds a plan.

For each object with a map (``lfd reachability --object O``, default ``data/reachability/<object>/``)
and a push model (``--model-dir DIR/<object>_<surface>/model.h5``), this prints and writes
(``--out``, default ``data/experiments/reachability/results.json``):

- from the map: the share of the planned (point, direction) pairs the UR-10 can execute, the share of
  the pushable region's grid points with at least one executable direction, and the reasons;
- the planner's coverage: from every point of a 15 cm grid over the pushable region to each of the
  goals (``--goals``), whether the planner finds a plan with the map as its feasibility test (pure
  planning, nothing simulated).

    python experiments/reachability_eval.py --objects brick:wood,duck:rubber,ball:rubber
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--objects", default="brick:wood,duck:rubber,ball:rubber")
    ap.add_argument("--maps", default="data/reachability")
    ap.add_argument("--model-dir", default="data/push_planning/models/push-frame_linear_short")
    ap.add_argument("--goals", default="0.3,0.3;-0.35,-0.2;0.2,-0.4", help="x,y;x,y;... [m, world]")
    ap.add_argument("--planners", default="inverse,forward")
    ap.add_argument("--out", default="data/experiments/reachability/results.json")
    args = ap.parse_args(argv)

    import lfd  # noqa: F401
    from lfd.io.push_models import load_push_model
    from lfd.io.reachability_map import load_reachability
    from lfd.tasks.ur10.reachability import planner_coverage, summarize_map

    goals = np.array([[float(v) for v in g.split(",")] for g in args.goals.split(";")])
    results = {}
    for spec in [s for s in args.objects.split(",") if s]:
        obj, surf = spec.split(":")
        mfile = Path(args.maps) / obj / "reachability.h5"
        if not mfile.exists():
            print(f"{obj}: no map at {mfile} (run `lfd reachability --object {obj}`); skipped")
            continue
        rmap = load_reachability(mfile)
        row = {"map": str(mfile), "step": rmap.meta.get("step"), **summarize_map(rmap)}
        model = load_push_model(Path(args.model_dir) / f"{obj}_{surf}" / "model.h5")
        row["model"] = model.name
        for planner in args.planners.split(","):
            row[f"coverage_{planner}"] = planner_coverage(rmap, model, goals, planner=planner)
        results[f"{obj}_{surf}"] = row
        cov = ", ".join(f"{p} {row[f'coverage_{p}']['share'] * 100:.0f} %" for p in args.planners.split(","))
        print(f"{obj} on {surf} (map every {row['step']} m): {row['region_pushable_share'] * 100:.0f} % of the "
              f"pushes in the region can be executed; {row['region_points_with_any_share'] * 100:.0f} % of its "
              f"points have at least one; planner finds a plan from {cov} of the region's 15 cm grid "
              f"(to {len(goals)} goals); reasons {row['reasons']}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=1))
    print(out)
    return 0 if results else 1


if __name__ == "__main__":
    sys.exit(main())
