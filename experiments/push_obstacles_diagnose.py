"""Diagnosis only: which geom of the arm touches an obstacle, and in which phase of the push cycle.

Replays the executed pushes of recorded ``push_obstacles_eval.py`` runs (their vision start, direction and
length) one by one from the recorded true start, in the same layout, and lists by ground truth (read here for
diagnosis only, never by a decision) the arm geoms in contact with a box per phase (approach, descent, push,
retreat) with the tool's height and its distance along the push at first contact.

    python experiments/push_obstacles_diagnose.py brick:wood:2 ball:rubber:1
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import mujoco
import numpy as np


def replay(spec: str, root: Path, condition: str) -> list[dict]:
    from lfd.plan.obstacle_clearance import footprint_distance
    from lfd.tasks.ur10.cycle import CycleSettings, plan_cycle_push
    from lfd.tasks.ur10.push_obstacles import ARM_ROOT, layout_for
    from lfd.tasks.ur10.push_primitive import follow_joint_path, wait
    from lfd.tasks.ur10.push_to import make_push_cell
    from lfd.tasks.ur10.push_to_config import PushToConfig

    sys.path.insert(0, str(Path(__file__).parent))
    from push_obstacles_eval import pair

    obj, surface, k = spec.split(":")
    p = pair(obj, int(k))
    m = json.loads((root / "runs" / obj / f"pair{k}_{condition}" / "metrics.json").read_text())
    cfg = PushToConfig(obj, surface, tuple(p["goal"]), start=tuple(p["start"]), seed=int(k), obstacles=p["obstacles"])
    layout = layout_for(int(k), p["obstacles"], obj, p["goal"], p["start"], clearance=cfg.obstacle_clearance,
                        crossing=True)
    ctx = make_push_cell(cfg, layout)
    cell = ctx.cell
    boxes = {cell.geom_id(b.name) for b in layout.boxes}
    arm = cell.body_geoms([ARM_ROOT])
    out = []
    try:
        for i, s in enumerate(m["steps"]):
            true0 = m["true_path"][i]
            ctx.place(np.array([true0[0], true0[1], ctx.catalogue.rest_z]), np.array([1.0, 0, 0, 0]))
            ctx.settle(0.3)
            plan = plan_cycle_push(ctx, np.asarray(s["start"]), s["theta"], s["distance"], CycleSettings())
            if not plan.success:
                out.append({"step": i, "plan": plan.reason})
                continue
            u = np.array([np.cos(s["theta"]), np.sin(s["theta"])])
            hits: dict[str, dict] = {}

            def obs(c, phase, hits=hits, s=s, u=u, plan=plan):
                for ci in range(c.data.ncon):
                    con = c.data.contact[ci]
                    g1, g2 = int(con.geom1), int(con.geom2)
                    if con.dist > 0 or not ((g1 in boxes and g2 in arm) or (g2 in boxes and g1 in arm)):
                        continue
                    g = g2 if g1 in boxes else g1
                    tool = ctx.arm.tool_pose()[0]
                    fp = next(bx for bx in layout.boxes if c.geom_id(bx.name) in (g1, g2)).footprint()
                    b = g1 if g1 in boxes else g2
                    name = mujoco.mj_id2name(c.model, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
                    key = f"{phase}:{name}"
                    h = hits.setdefault(key, {"steps": 0, "tool_z_above_table": float(tool[2] - ctx.vision.table_z),
                                              "tool_along_from_object_m": float((tool[:2] - s["start"]) @ u),
                                              "tool_lateral_m": float((tool[:2] - s["start"]) @ [-u[1], u[0]]),
                                              "geom_centre_from_tool": [float(v) for v in (c.data.geom_xpos[g] - tool)],
                                              "tool_target_end": [float(v) for v in plan.command.end],
                                              "contact_pos": [float(v) for v in con.pos],
                                              "tool_xy_to_box_m": float(footprint_distance(tool[None, :2], [fp])[0]),
                                              "contact_lateral_of_line_m": float(
                                                  (con.pos[:2] - s["start"]) @ np.array([-u[1], u[0]])),
                                              "contact_along_from_object_m": float((con.pos[:2] - s["start"]) @ u),
                                              "box_top_m": float(fp.top),
                                              "box": mujoco.mj_id2name(c.model, mujoco.mjtObj.mjOBJ_GEOM, b)})
                    h["steps"] += 1
            for phase, path in (("approach", plan.approach_path), ("descent", plan.descent.q_path),
                                ("push", plan.push.q_path), ("retreat", plan.retreat.q_path)):
                follow_joint_path(ctx.arm, path, control_dt=0.01, observer=lambda c, ph=phase: obs(c, ph),
                                  check_collisions=False)
                if phase == "descent":
                    wait(ctx.arm, 0.3, control_dt=0.01, observer=lambda c: obs(c, "descent"))
            out.append({"step": i, "theta": s["theta"], "distance": s["distance"], "push_back": s["push_back"],
                        "hits": hits})
            print(spec, condition, i, hits, flush=True)
    finally:
        ctx.close()
    return out


def main(argv: list[str] | None = None) -> int:
    from lfd.paths import default_data_dir

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", help="object:surface:pair")
    ap.add_argument("--condition", default="avoid")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    root = Path(args.out or default_data_dir() / "experiments" / "push_obstacles")
    res = {r: replay(r, root, args.condition) for r in args.runs}
    (root / f"diagnose_{args.condition}.json").write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
