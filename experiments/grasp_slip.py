"""Friction grasps and rest drift on the Katana: the foundation section's slip and drift figures.

1. For each catalogue block: from ``home``, a top-down grasp (``solve_top_down``), close the gripper, lift 10 cm
   (``move_straight``), hold 3 s; the **slip** is how far the block moved in the tool frame from closing to
   the end of the hold [mm] (the MJCF has no weld or mocap: only contact friction holds it), and the **rise**
   how far it went up [mm].
2. From ``home``, 5 s with the motors holding: how far each block and the tool drift [mm].

Ground-truth poses are read for scoring only. Writes ``results.json`` into ``--out`` (default
``data/experiments/grasp_slip``). Run: ``python experiments/grasp_slip.py``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from lfd.control.motion import actuate_gripper, move_straight, move_to_joints, wait
from lfd.paths import default_data_dir
from lfd.robots.arm import Arm
from lfd.robots.ik import IKSolver
from lfd.robots.katana import KATANA, solve_top_down
from lfd.sim.cell import Cell
from lfd.sim.katana_scene import BLOCKS, grasp_tool_height, grasp_yaw


def _in_tool(cell: Cell, arm: Arm, name: str) -> np.ndarray:
    tool_pos, tool_rot = arm.tool_pose()
    return tool_rot.T @ (cell.body_pose(name).position - tool_pos)


def grasp_slip(cell: Cell, arm: Arm, ik: IKSolver, name: str, lift: float = 0.10, hold_s: float = 3.0) -> dict:
    """Slip [mm] of ``name`` in the tool frame over lift + hold, and its rise [mm] (see the module doc)."""
    cell.reset("home")
    block = cell.body_pose(name)
    z_grasp = grasp_tool_height(name)
    above = np.array([block.position[0], block.position[1], z_grasp + 0.06])
    sol = solve_top_down(ik, above, grasp_yaw(name, block.yaw), cell=cell)
    if not (sol.success and move_to_joints(arm, sol.q).success):
        return {"ok": False, "reason": "approach"}
    rot = ik.fk(sol.q)[1]
    if not move_straight(arm, ik, [above[0], above[1], z_grasp], rot).success:
        return {"ok": False, "reason": "descend"}
    actuate_gripper(arm, KATANA.gripper_closed, 0.8)
    in_hand, z0 = _in_tool(cell, arm, name), cell.body_pose(name).position[2]
    if not move_straight(arm, ik, [above[0], above[1], z_grasp + lift], rot).success:
        return {"ok": False, "reason": "lift"}
    wait(arm, hold_s)
    return {"ok": True, "slip_mm": float(np.linalg.norm(_in_tool(cell, arm, name) - in_hand) * 1000),
            "rise_mm": float((cell.body_pose(name).position[2] - z0) * 1000)}


def rest_drift(cell: Cell, arm: Arm, seconds: float = 5.0) -> dict:
    """Drift [mm] of every block and of the tool over ``seconds`` at ``home``, motors holding."""
    cell.reset("home")
    start = {n: cell.body_pose(n).position for n in BLOCKS}
    tool0 = arm.tool_pose()[0]
    cell.step(int(round(seconds / cell.timestep)))
    out = {n: float(np.linalg.norm(cell.body_pose(n).position - start[n]) * 1000) for n in BLOCKS}
    out["tool"] = float(np.linalg.norm(arm.tool_pose()[0] - tool0) * 1000)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=default_data_dir() / "experiments" / "grasp_slip")
    args = ap.parse_args(argv)
    t0, c0 = time.perf_counter(), time.process_time()
    cell = Cell.load("katana")
    arm, ik = Arm(cell, KATANA), IKSolver(cell, KATANA)
    grasps = {name: grasp_slip(cell, arm, ik, name) for name in sorted(BLOCKS)}
    drift = rest_drift(cell, arm)
    slips = [g["slip_mm"] for g in grasps.values() if g["ok"]]
    blocks_drift = [v for k, v in drift.items() if k != "tool"]
    res = {"command": "python experiments/grasp_slip.py", "grasps": grasps, "rest_drift_5s_mm": drift,
           "slip_mm_min": min(slips) if slips else None, "slip_mm_max": max(slips) if slips else None,
           "grasps_ok": len(slips), "rest_drift_block_max_mm": max(blocks_drift),
           "wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "results.json").write_text(json.dumps(res, indent=2) + "\n")
    for name, g in grasps.items():
        print(f"{name:18s} " + (f"slip {g['slip_mm']:.2f} mm, rise {g['rise_mm']:.1f} mm" if g["ok"]
                                  else f"FAILED at {g['reason']}"))
    print(f"slip {res['slip_mm_min']:.2f}-{res['slip_mm_max']:.2f} mm over {len(slips)} grasps; rest drift in 5 s: "
          f"blocks max {res['rest_drift_block_max_mm']:.3f} mm, tool {drift['tool']:.3f} mm -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
