"""How well the planners' fast kinematic screen agrees with the real push planner.

``lfd.tasks.ur10.feasibility.kinematic_feasibility`` judges a push from the UR-10's closed-form IK alone (pre-push
pose and push line from the planner's own IK seeds, all pushes at once). The reachability maps
(``lfd reachability``, ``data/reachability/<object>/reachability.h5``) hold the real planner's verdict
(``plan_push``: approach move, dome, descent, push and retreat lines) for every 5 cm grid point and 32
directions of the 10 cm push. This script scores the screen on those pushes: agreement, pushes the screen
passes that the planner refuses (false feasible) and the reverse (false infeasible), by reason, and its cost.

    python experiments/push_feasibility_screen.py     # -> data/experiments/push_feasibility_screen/metrics.json
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--maps", default="data/reachability")
    ap.add_argument("--objects", default="brick:wood,duck:rubber,ball:rubber")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="data/experiments/push_feasibility_screen")
    args = ap.parse_args(argv)

    import lfd  # noqa: F401  (headless rendering default before MuJoCo)
    from lfd.io.metrics import write_metrics
    from lfd.io.reachability_map import load_reachability
    from lfd.tasks.ur10.feasibility import kinematic_feasibility
    from lfd.tasks.ur10.push_to import make_push_cell
    from lfd.tasks.ur10.push_to_config import PushToConfig

    out: dict = {"maps": args.maps, "seed": args.seed, "objects": {}}
    for spec in [s for s in args.objects.split(",") if s]:
        obj, surface = spec.split(":")
        rmap = load_reachability(Path(args.maps) / obj / "reachability.h5")
        ctx = make_push_cell(PushToConfig(goal=(0.0, 0.3), object=obj, surface=surface, seed=args.seed))
        screen = kinematic_feasibility(ctx)
        iy, ix, k = np.nonzero(rmap.code >= 0)
        xy = np.column_stack([rmap.x[ix], rmap.y[iy]])
        theta = rmap.theta[k]
        code = rmap.code[iy, ix, k]
        t0 = time.process_time()
        passed = screen(xy, theta, np.full(len(xy), float(rmap.meta.get("distance", 0.10))))
        cpu = time.process_time() - t0
        ok = code == 0
        by_reason = {name: {"n": int((code == c).sum()), "screen_passes": int((passed & (code == c)).sum())}
                     for c, name in enumerate(rmap.reasons) if (code == c).any()}
        row = {"pushes": int(len(code)), "planner_ok_share": float(ok.mean()),
               "agreement": float((passed == ok).mean()), "false_feasible": float((passed & ~ok).mean()),
               "false_infeasible": float((~passed & ok).mean()), "by_reason": by_reason,
               "cpu_us_per_push": 1e6 * cpu / len(code)}
        out["objects"][obj] = row
        ctx.close()
        print(f"{obj}: {row['pushes']} pushes, planner ok {row['planner_ok_share'] * 100:.1f} %, screen agrees "
              f"{row['agreement'] * 100:.1f} % (false feasible {row['false_feasible'] * 100:.1f} %, false "
              f"infeasible {row['false_infeasible'] * 100:.1f} %), {row['cpu_us_per_push']:.0f} us CPU per push; "
              + ", ".join(f"{r} {v['screen_passes']}/{v['n']} passed" for r, v in by_reason.items()))
    write_metrics(Path(args.out) / "metrics.json", out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
