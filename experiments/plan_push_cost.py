"""What one push plan costs: the CPU and wall time of ``plan_push`` as the reachability map calls it.

Plans the 32 push directions at a few seeded points of the pushable region (the map's own planner,
:class:`lfd.tasks.ur10.reachability._Planner`, from home) and reports the CPU time (``time.process_time``) and
wall time per plan, the share that can be executed, and the estimate for a map of ``--step``.

    python experiments/plan_push_cost.py --object brick --points 6 --step 0.05
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--object", default="brick")
    ap.add_argument("--points", type=int, default=6)
    ap.add_argument("--step", type=float, default=0.05, help="map step for the estimate [m]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="data/experiments/plan_push_cost/results.json")
    args = ap.parse_args(argv)

    import lfd  # noqa: F401
    from lfd.sim import ur10_scene
    from lfd.tasks.ur10.reachability import ReachabilityConfig, _Planner, planned_points

    config = ReachabilityConfig(args.object, step=args.step).validate()
    rng = np.random.default_rng(args.seed)
    pts = [ur10_scene.random_object_position(rng, args.object, margin=0.0)[:2] for _ in range(args.points)]
    planner = _Planner(config)
    try:
        planner.codes((0.3, -0.2))  # warm-up (closed-form solver set-up, caches)
        c0, w0 = time.process_time(), time.perf_counter()
        codes = [planner.codes((float(p[0]), float(p[1]))) for p in pts]
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    finally:
        planner.close()
    n = args.points * len(planner.thetas)
    n_map = len(planned_points(config)[2]) * len(planner.thetas)
    res = {"object": args.object, "plans": n, "cpu_per_plan_s": cpu / n, "wall_per_plan_s": wall / n,
           "executable_share": float(np.mean(np.concatenate(codes) == 0)), "map_step": args.step,
           "map_plans": n_map, "map_cpu_estimate_s": cpu / n * n_map, "seed": args.seed}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=1))
    print(f"{args.object}: {n} plans, {res['cpu_per_plan_s'] * 1000:.1f} ms CPU / "
          f"{res['wall_per_plan_s'] * 1000:.1f} ms wall per plan ({res['executable_share'] * 100:.0f} % executable); "
          f"a {args.step * 100:.0f} cm map = {n_map} plans ~ {res['map_cpu_estimate_s'] / 60:.1f} CPU-min")
    return 0


if __name__ == "__main__":
    sys.exit(main())
