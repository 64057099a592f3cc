"""The tower evaluation on a two-node Ray cluster started on this machine, against the local backend.

Starts a Ray head (``ray start --head``, 1 CPU) and a second node joined by the head's address (``ray start
--address``, 1 CPU), runs ``experiments/tower_eval.py --backend ray --workers 2`` on it (each build is an actor
that needs 1 CPU, so each node runs one of the two), then the same scenes with the local backend in one
process, and compares the two ``results.json`` files field by field (every field but wall/CPU times, load
averages and paths; :func:`experiments.compare_outputs.diff`). Stops both nodes at the end (``ray stop``
stops every Ray process of this machine).

Writes ``data/experiments/ray_two_nodes/{ray,local}/`` (the two evaluations) and ``comparison.json``
(scenes, per-scene outcome of each backend, the differences found).

    python experiments/ray_two_nodes.py --seeds 40 45
    python experiments/ray_two_nodes.py --seeds 0 99 --port 6391
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from compare_outputs import diff  # noqa: E402

from lfd.paths import default_data_dir  # noqa: E402


def _ray(*args: str) -> None:
    subprocess.run(["ray", *args, "--disable-usage-stats"] if args[0] == "start" else ["ray", *args],
                   check=True, stdout=subprocess.DEVNULL)


def _evaluate(out: Path, seeds: tuple[int, int], extra: list[str]) -> dict:
    cmd = [sys.executable, str(HERE / "tower_eval.py"), "--seeds", str(seeds[0]), str(seeds[1]),
           "--strategies", "height", "--out", str(out), *extra]
    print("$", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True)
    return json.loads((out / "results.json").read_text())


def _by_scene(results: dict) -> dict[str, dict]:
    """Each build's metrics by scene seed (the Ray backend returns them in the order they finish), without the
    names of the files it wrote (the two evaluations write to their own folders)."""
    return {str(r["seed"]): {k: v for k, v in r.items() if k != "files"} for r in results["runs"]["height"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, nargs=2, default=(40, 45), metavar=("FIRST", "LAST"))
    ap.add_argument("--port", type=int, default=6391, help="the head's port")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    out = args.out or default_data_dir() / "experiments" / "ray_two_nodes"
    address = f"127.0.0.1:{args.port}"
    os.environ.setdefault("MUJOCO_GL", "egl")  # the nodes' workers inherit it: they render
    _ray("start", "--head", "--port", str(args.port), "--num-cpus", "1", "--include-dashboard", "false")
    try:
        _ray("start", "--address", address, "--num-cpus", "1")
        ray_results = _evaluate(out / "ray", args.seeds, ["--backend", "ray", "--ray-address", address,
                                                          "--workers", "2"])
    finally:
        _ray("stop")
    local_results = _evaluate(out / "local", args.seeds, ["--workers", "1"])
    local_runs, ray_runs = _by_scene(local_results), _by_scene(ray_results)
    differences = diff(local_runs, ray_runs)
    outcome = {seed: {k: r[k] for k in ("full_tower", "stacked", "stood", "sim_time_s")}
               for seed, r in ray_runs.items()}
    summary = {"seeds": list(args.seeds), "nodes": 2, "cpus_per_node": 1, "scenes": len(local_runs),
               "ray_outcomes": outcome, "differences": differences, "identical": not differences}
    (out / "comparison.json").write_text(json.dumps(summary, indent=2) + "\n")
    full = sum(r["full_tower"] for r in ray_runs.values())
    print(f"{len(ray_runs)} scenes on two Ray nodes: {full} full towers; "
          f"{'the same per-scene results as the local backend' if not differences else 'DIFFERENCES:'}")
    for line in differences:
        print("  ", line)
    print(f"-> {out / 'comparison.json'}")


if __name__ == "__main__":
    main()
