"""Foundation benchmark: IK solve time per target for both arms and the real-time factor of both cells.

What it shows: median / 95th-percentile time of one IK solve (mink + daqp, from the arm's IK seed,
cold start) on random reachable targets — top-down grasp poses (position + yaw) for the Katana, full
6-D poses for the UR-10 — with success rate and errors checked by an FK recompute; and the real-time
factor (simulated seconds per wall second, physics only, no rendering) of each cell holding its home
pose with servos active.

Prints a table and writes ``data/benchmarks/foundation/metrics.json`` with keys ``ik_ms_katana``,
``ik_ms_ur10``, ``rtf_katana``, ``rtf_ur10`` (+ details). Goals: IK < 5 ms, RTF > 20.

    python benchmarks/foundation_benchmark.py [--targets 200] [--seed 0] [--out DIR]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from lfd.io.metrics import write_metrics
from lfd.robots.ik import IKSolver
from lfd.sim.cell import Cell


def katana_targets(ik: IKSolver, rng: np.random.Generator, n: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Reachable top-down poses by construction: random J1, J2, J3, J5, then the J4 (1-D search over its
    range) that points the approach axis straight down; kept if exactly down and above the table."""
    from scipy.optimize import minimize_scalar

    out = []
    while len(out) < n:
        q = rng.uniform(ik.lower, ik.upper)

        def tilt(q4: float, q: np.ndarray = q) -> float:
            q[3] = q4
            return float(1.0 + ik.fk(q)[1][2, 0])  # 0 when the tool's +x is world -z

        res = minimize_scalar(tilt, bounds=(ik.lower[3], ik.upper[3]), method="bounded",
                              options={"xatol": 1e-10})
        q[3] = res.x
        pos, rot = ik.fk(q)
        if tilt(res.x) < 1e-9 and pos[2] > 0.03 + ik.fk(np.zeros(ik.spec.dof))[0][2] - 0.2015:
            out.append((pos, rot))
    return out


def ur10_targets(ik: IKSolver, rng: np.random.Generator, n: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Reachable 6-D poses: FK of random joints near the IK seed, keeping tools above the table."""
    seed = np.asarray(ik.spec.ik_seed)
    out = []
    while len(out) < n:
        q = seed + rng.uniform(-0.8, 0.8, seed.size)
        pos, rot = ik.fk(q)
        if 0.05 < pos[2] < 0.8:
            out.append((pos, rot))
    return out


def time_ik(cell_name: str, n: int, rng: np.random.Generator) -> dict[str, float]:
    """Cold-start IK on ``n`` reachable targets: the Katana's top-down solver (closed-form seeds refined
    by mink) or the UR-10's 6-D solver (closed-form seeds refined by mink)."""
    from lfd.robots import katana
    from lfd.robots.ur10 import UR10IKSolver

    cell = Cell.load(cell_name)
    if cell_name == "katana":
        ik = IKSolver(cell, katana.KATANA)
        targets = katana_targets(ik, rng, n)

        def solve(pos: np.ndarray, rot: np.ndarray):  # type: ignore[no-untyped-def]
            return katana.solve_top_down(ik, pos, katana.tool_yaw(rot), cell=cell)
    else:
        ik = UR10IKSolver(cell)
        targets = ur10_targets(ik, rng, n)

        def solve(pos: np.ndarray, rot: np.ndarray):  # type: ignore[no-untyped-def]
            return ik.solve(pos, rot)
    times, pos_err, ori_err, ok = [], [], [], 0
    for pos, rot in targets:
        t0 = time.perf_counter()
        res = solve(pos, rot)
        times.append(time.perf_counter() - t0)
        fk_pos, fk_rot = ik.fk(res.q)  # independent recompute of the returned joints
        perr = float(np.linalg.norm(fk_pos - pos))
        # the two-finger grasp is symmetric under yaw + pi: compare the approach axis and the finger line
        if cell_name == "katana":
            oerr = float(np.degrees(max(np.arccos(np.clip(fk_rot[:, 0] @ rot[:, 0], -1, 1)),
                                        np.arccos(np.clip(abs(fk_rot[:, 1] @ rot[:, 1]), -1, 1)))))
        else:
            oerr = float(np.degrees(np.arccos(np.clip((np.trace(fk_rot.T @ rot) - 1) / 2, -1, 1))))
        ok += int(res.success and perr <= 1e-3 and oerr <= 1.0)
        pos_err.append(perr)
        ori_err.append(oerr)
    t = np.array(times) * 1000
    return {"ik_ms_median": float(np.median(t)), "ik_ms_p95": float(np.percentile(t, 95)),
            "success_rate": ok / n, "max_pos_err_mm": float(np.max(pos_err) * 1000),
            "max_ori_err_deg": float(np.max(ori_err)), "targets": n}


def real_time_factor(cell_name: str, sim_seconds: float = 10.0) -> float:
    cell = Cell.load(cell_name)
    n = int(sim_seconds / cell.timestep)
    cell.step(100)
    t0 = time.perf_counter()
    cell.step(n)
    return n * cell.timestep / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("data/benchmarks/foundation"))
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    katana = time_ik("katana", args.targets, rng)
    ur10 = time_ik("ur10", args.targets, rng)
    rtf_k, rtf_u = real_time_factor("katana"), real_time_factor("ur10")
    metrics = {"ik_ms_katana": katana["ik_ms_median"], "ik_ms_ur10": ur10["ik_ms_median"],
               "rtf_katana": rtf_k, "rtf_ur10": rtf_u, "katana": katana, "ur10": ur10, "seed": args.seed}
    print(f"{'arm':8s} {'IK median ms':>12s} {'p95 ms':>8s} {'success':>8s} {'max err mm':>10s} "
          f"{'max err deg':>11s} {'RTF':>7s}")
    for name, r, rtf in (("katana", katana, rtf_k), ("ur10", ur10, rtf_u)):
        print(f"{name:8s} {r['ik_ms_median']:12.2f} {r['ik_ms_p95']:8.2f} {r['success_rate']:8.1%} "
              f"{r['max_pos_err_mm']:10.4f} {r['max_ori_err_deg']:11.4f} {rtf:7.1f}")
    print(f"goals: IK < 5 ms per target, RTF > 20  -> metrics in {write_metrics(args.out, metrics)}")


if __name__ == "__main__":
    main()
