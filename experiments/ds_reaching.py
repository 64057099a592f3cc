"""DS-driven reaching on the simulated Katana: the issue's "must show" figures for the pick and place DS.

For each task, with the SEDS models of ``data/models/seds_<task>.h5`` (``lfd train-seds``) and the
demonstrations of ``data/demos/<task>.h5`` (``lfd collect demos``):

1. **Grid**: 10 random initial postures x 10 random reachable targets on the table (every pair, 100
   runs). Initial postures: gripper down, pick 10-16 cm above the table, place at grasp height (2-3 cm);
   targets: pick at grasp height, place 2.5-9 cm above the table, radius 0.18-0.27 m from the base
   axis, within +-0.5 rad of straight ahead (same region for the postures), each checked top-down
   reachable. As in ``lfd run-ds``, the DS reference is kept 2 cm above the table and out of the
   region where the gripper cannot point down or would touch the pedestal (``katana_keep_out``; a
   convex projection, so the DS still converges). A run succeeds when the tool ends within 5 mm of
   the target, with no joint-limit violation and no arm/table (or pedestal) contact.
2. **Moved target**: for the first 10 pairs, the target jumps 5 cm (random horizontal direction,
   still reachable) at half the unperturbed run's duration; success = within 5 mm of the new target.
3. **Learned vs demonstrated**: for each demonstration, the DS's own simulated reproduction from the
   demonstration's start, and the DS executed on the arm from the demonstration's initial joints;
   DTW distance per sample [mm] of each against the demonstration (positions relative to the target).
4. **Executed vs simulated** (the practical's exercise 3): for every grid run, DTW per sample [mm] and
   the largest distance between the executed tool path and the DS's simulated reproduction.

Writes ``data/experiments/ds_reaching/{table.md, metrics.json, runs.csv, errors.png}`` and prints
the table. Run: ``python experiments/ds_reaching.py [--n-postures 10] [--n-targets 10] [--seed 0]
[--no-keep-out] [--no-floor]`` (the last two measure without those execution safeguards).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

TOL_M = 0.005
#: Keep the DS reference 2 cm above the table (as ``lfd run-ds`` does); ``--no-floor`` measures without.
FLOOR = True
#: Keep the DS reference out of the region where the gripper cannot point down or would touch the
#: pedestal (``katana_keep_out``, as ``lfd run-ds`` does); ``--no-keep-out`` measures without.
KEEP_OUT = True
#: Sampling region (base frame): radius [m] and azimuth [rad] of targets and initial postures. The
#: gripper can point down only for radius >= ~0.16 m; a chord between two points at +-AZ_MAX passes at
#: R_MIN cos(AZ_MAX) from the base axis, so a wider azimuth range sends straight DS paths through the
#: inner region where the top-down IK fails (measured: see docs/katana/ds-execution.md).
R_MIN, R_MAX, AZ_MAX = 0.18, 0.27, 0.5


def draw_targets(cell, spec, ik, task, n, rng):
    from lfd.errors import UnreachableError
    from lfd.tasks.katana.ds.loop import reach_check

    out = []
    while len(out) < n:
        r, az = rng.uniform(R_MIN, R_MAX), rng.uniform(-AZ_MAX, AZ_MAX)
        z = rng.uniform(-0.098, -0.09) if task == "pick" else rng.uniform(-0.095, -0.03)
        p = np.array([r * np.cos(az), r * np.sin(az), z])
        try:
            reach_check(cell, spec, ik, p, 0.0)
        except UnreachableError:
            continue
        out.append(p)
    return out


def draw_postures(cell, spec, ik, task, n, rng):
    from lfd.sim.base_frame import base_to_world

    out = []
    down = np.array([0.0, 0.0, -1.0])
    while len(out) < n:
        r, az = rng.uniform(R_MIN, R_MAX), rng.uniform(-AZ_MAX, AZ_MAX)
        z = rng.uniform(-0.02, 0.04) if task == "pick" else rng.uniform(-0.098, -0.088)
        res = ik.solve(base_to_world(cell, spec.base_body, [r * np.cos(az), r * np.sin(az), z]), axis=down, restarts=3)
        if res.success:
            out.append(res.q)
    return out


def run_one(cell, spec, ik, model, q0, target, park, **kwargs):
    from lfd.robots.arm import Arm
    from lfd.tasks.katana.ds.constraints import katana_keep_out, table_floor
    from lfd.tasks.katana.ds.loop import current_yaw, run_ds, simulate_ds, tracking_deviation
    from lfd.tasks.katana.setup import park_blocks

    cell.reset()
    park_blocks(cell, at_xy=park)
    arm = Arm(cell, spec)
    arm.teleport(q0)  # scene set-up: the arm waits at its initial posture
    floor = table_floor(cell, spec) if FLOOR else None
    keep_out = katana_keep_out(cell, spec, current_yaw(arm)) if KEEP_OUT else None
    run = run_ds(cell, spec, model, target, ik=ik, check_reach=False, floor_z=floor, keep_out=keep_out, **kwargs)
    sim = simulate_ds(model, run.pos[0], run.target_t[0], move_target_at=kwargs.get("move_target_at"),
                      new_target=kwargs.get("new_target"), floor_z=floor, keep_out=keep_out)
    return run, sim, tracking_deviation(run.pos, sim)


def dtw_mm(a, b) -> float:
    from lfd.learn.metrics import dtw_distance

    return 1000.0 * dtw_distance(a[::2], b[::2]) / max(len(a[::2]), len(b[::2]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-postures", type=int, default=10)
    parser.add_argument("--n-targets", type=int, default=10)
    parser.add_argument("--n-moved", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tasks", nargs="+", default=["pick", "place"])
    parser.add_argument("--out", type=Path, default=Path("data/experiments/ds_reaching"))
    parser.add_argument("--no-floor", action="store_true", help="no table floor for the DS reference")
    parser.add_argument("--no-keep-out", action="store_true",
                        help="no keep-out region (reach hole, pedestal) for the DS reference")
    args = parser.parse_args()
    global FLOOR, KEEP_OUT
    FLOOR = not args.no_floor
    KEEP_OUT = not args.no_keep_out

    from lfd.io.metrics import write_metrics
    from lfd.learn.dynamical_system import load_ds
    from lfd.paths import default_data_dir
    from lfd.robots.ik import IKSolver
    from lfd.robots.katana import KATANA
    from lfd.sim.cell import Cell
    from lfd.tasks.katana.demo_recording import katana_teaching_setup, read_demo_file
    from lfd.tasks.katana.ds.loop import simulate_ds

    cell = Cell.load("katana")
    ik = IKSolver(cell, KATANA)
    rows, summary = [], {}
    for ti, task in enumerate(args.tasks):
        model_file = default_data_dir() / "models" / f"seds_{task}.h5"
        model = load_ds(model_file)  # SEDS or LPV-DS, by the file's tag
        park = katana_teaching_setup(task).park_xy
        rng = np.random.default_rng([args.seed, ti])
        targets = draw_targets(cell, KATANA, ik, task, args.n_targets, rng)
        postures = draw_postures(cell, KATANA, ik, task, args.n_postures, rng)
        t0 = time.perf_counter()
        grid = []
        for i, q0 in enumerate(postures):
            for j, tgt in enumerate(targets):
                run, _sim, dev = run_one(cell, KATANA, ik, model, q0, tgt, park)
                ok = (run.final_error_m < TOL_M and run.joint_limit_violations == 0 and run.contact_steps == 0)
                row = {"task": task, "kind": "grid", "posture": i, "target_index": j, "ok": ok,
                       **{k: v for k, v in run.metrics().items() if k not in ("start", "target", "frame")},
                       "start_to_target_m": float(np.linalg.norm(run.pos[0] - tgt)),
                       "sim_dtw_mm": 1000 * dev["dtw_per_sample_m"],
                       "sim_max_dev_mm": 1000 * dev["max_path_deviation_m"]}
                grid.append(row)
            print(f"{task}: posture {i + 1}/{len(postures)} done ({time.perf_counter() - t0:.0f} s)", flush=True)
        # moved targets
        moved = []
        for j in range(min(args.n_moved, len(grid))):
            base_row = grid[j * (len(targets) + 1) % len(grid)]
            i, k = base_row["posture"], base_row["target_index"]
            tgt = targets[k]
            for _ in range(50):
                ang = rng.uniform(0, 2 * np.pi)
                new = tgt + 0.05 * np.array([np.cos(ang), np.sin(ang), 0.0])
                r_xy = float(np.hypot(new[0], new[1]))
                if 0.16 <= r_xy <= 0.29:
                    from lfd.errors import UnreachableError
                    from lfd.tasks.katana.ds.loop import reach_check

                    try:
                        reach_check(cell, KATANA, ik, new, 0.0)
                        break
                    except UnreachableError:
                        continue
            at = max(0.2, 0.5 * base_row["duration_s"])
            run, _sim, dev = run_one(cell, KATANA, ik, model, postures[i], tgt, park, move_target_at=at,
                                     new_target=new)
            ok = run.final_error_m < TOL_M and run.joint_limit_violations == 0 and run.contact_steps == 0
            moved.append({"task": task, "kind": "moved", "posture": i, "target_index": k, "ok": ok,
                          "moved_at_s": at, **{kk: v for kk, v in run.metrics().items()
                                               if kk not in ("start", "target", "frame")},
                          "sim_dtw_mm": 1000 * dev["dtw_per_sample_m"],
                          "sim_max_dev_mm": 1000 * dev["max_path_deviation_m"]})
        # learned vs demonstrated
        demos, _ = read_demo_file(default_data_dir() / "demos" / f"{task}.h5")
        per_demo = []
        for n, d in enumerate(demos):
            rel = d.pos - d.target
            sim = simulate_ds(model, d.pos[0], d.target)
            run, _s, _dev = run_one(cell, KATANA, ik, model, d.joints[0], d.target, park)
            per_demo.append({"demo": n, "sim_vs_demo_dtw_mm": dtw_mm(sim - d.target, rel),
                             "executed_vs_demo_dtw_mm": dtw_mm(run.pos - d.target, rel),
                             "executed_final_error_mm": run.final_error_m * 1000, "demo_duration_s": float(d.t[-1]),
                             "executed_duration_s": run.duration_s})
        rows += grid + moved
        g_err = np.array([r["final_error_mm"] for r in grid])
        summary[task] = {
            "grid_runs": len(grid), "grid_success": int(sum(r["ok"] for r in grid)),
            "grid_within_5mm": int((g_err < 5).sum()),
            "grid_final_error_mm_median": float(np.median(g_err)), "grid_final_error_mm_max": float(g_err.max()),
            "grid_joint_limit_violation_runs": int(sum(r["joint_limit_violations"] > 0 for r in grid)),
            "grid_contact_runs": int(sum(r["arm_table_contact_steps"] > 0 for r in grid)),
            "grid_converged": int(sum(r["converged"] for r in grid)),
            "grid_duration_s_median": float(np.median([r["duration_s"] for r in grid])),
            "grid_duration_s_max": float(np.max([r["duration_s"] for r in grid])),
            "grid_ik_fallback_runs": int(sum(r["ik_fallback_steps"] > 0 for r in grid)),
            "sim_vs_executed_dtw_mm_median": float(np.median([r["sim_dtw_mm"] for r in grid])),
            "sim_vs_executed_max_dev_mm_median": float(np.median([r["sim_max_dev_mm"] for r in grid])),
            "sim_vs_executed_max_dev_mm_max": float(np.max([r["sim_max_dev_mm"] for r in grid])),
            "moved_runs": len(moved), "moved_success": int(sum(r["ok"] for r in moved)),
            "moved_final_error_mm_max": float(max(r["final_error_mm"] for r in moved)) if moved else None,
            "per_demo": per_demo,
            "sim_vs_demo_dtw_mm_mean": float(np.mean([p["sim_vs_demo_dtw_mm"] for p in per_demo])),
            "executed_vs_demo_dtw_mm_mean": float(np.mean([p["executed_vs_demo_dtw_mm"] for p in per_demo])),
            "wall_s": time.perf_counter() - t0,
        }
    cell.close()
    args.out.mkdir(parents=True, exist_ok=True)
    keys = sorted({k for r in rows for k in r})
    with open(args.out / "runs.csv", "w") as fh:
        fh.write(",".join(keys) + "\n")
        for r in rows:
            fh.write(",".join(_csv(r.get(k)) for k in keys) + "\n")
    lines = ["| task | grid success (5 mm, no limit, no contact) | within 5 mm | final error median / max [mm] | "
             "limit-violation runs | contact runs | duration median / max [s] | moved target success | "
             "sim vs executed DTW [mm/sample] | sim vs executed max dev. median / max [mm] |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for task, s in summary.items():
        lines.append(
            f"| {task} | {s['grid_success']}/{s['grid_runs']} | {s['grid_within_5mm']}/{s['grid_runs']} | "
            f"{s['grid_final_error_mm_median']:.2f} / {s['grid_final_error_mm_max']:.2f} | "
            f"{s['grid_joint_limit_violation_runs']} | {s['grid_contact_runs']} | "
            f"{s['grid_duration_s_median']:.2f} / {s['grid_duration_s_max']:.2f} | "
            f"{s['moved_success']}/{s['moved_runs']} (max {s['moved_final_error_mm_max']:.2f} mm) | "
            f"{s['sim_vs_executed_dtw_mm_median']:.2f} | {s['sim_vs_executed_max_dev_mm_median']:.2f} / "
            f"{s['sim_vs_executed_max_dev_mm_max']:.2f} |")
    lines += ["", "| task | demo | DS simulation vs demo DTW [mm/sample] | executed vs demo DTW [mm/sample] | "
              "executed final error [mm] | demo / executed duration [s] |", "|---|---|---|---|---|---|"]
    for task, s in summary.items():
        for p in s["per_demo"]:
            lines.append(f"| {task} | {p['demo']} | {p['sim_vs_demo_dtw_mm']:.2f} | {p['executed_vs_demo_dtw_mm']:.2f} "
                         f"| {p['executed_final_error_mm']:.2f} | {p['demo_duration_s']:.2f} / "
                         f"{p['executed_duration_s']:.2f} |")
    (args.out / "table.md").write_text("\n".join(lines) + "\n")
    write_metrics(args.out / "metrics.json", {"summary": summary, "tolerance_mm": TOL_M * 1000, "seed": args.seed,
                                              "table_floor": FLOOR, "keep_out": KEEP_OUT,
                                              "n_postures": args.n_postures, "n_targets": args.n_targets})
    _plot(rows, args.out / "errors.png")
    print("\n".join(lines))
    print(f"wrote {args.out}/table.md, metrics.json, runs.csv, errors.png")


def _csv(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v).replace(",", ";")


def _plot(rows, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = sorted({r["task"] for r in rows})
    fig, axes = plt.subplots(1, len(tasks), figsize=(5.5 * len(tasks), 3.8), squeeze=False)
    for ax, task in zip(axes[0], tasks, strict=False):
        for kind, c in (("grid", "tab:blue"), ("moved", "tab:orange")):
            e = [r["final_error_mm"] for r in rows if r["task"] == task and r["kind"] == kind]
            if e:
                ax.hist(e, bins=20, alpha=0.7, color=c, label=f"{kind} ({len(e)} runs)")
        ax.axvline(5.0, color="r", ls="--", label="5 mm")
        ax.set_title(f"{task}: final tool error")
        ax.set_xlabel("final error [mm]")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
