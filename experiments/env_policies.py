"""A random policy and the push-to planner as a policy, through the Gymnasium env ``lfd/UR10Push-v0``.

For each ``object:surface`` the same ``--episodes`` seeded episodes (``env.reset(seed=SEED + i)``: the
same start, yaw and goal for both policies; goals >= 15 cm from the start, both inside the pushable
region) run with each policy, at most ``--max-pushes`` steps each, ending early when the object is within
5 cm of the goal by vision (``terminate_on_success``) or left the table. Action: the push direction and
length (continuous, lengths 2-12 cm: the range of the push-planning data).

- ``random``: ``action_space.sample()`` (seeded).
- ``planner-forward`` (``--planner``): :class:`lfd.envs.policies.PlannerPolicy`, A* over a push-effect
  model from the object's vision position to the goal, the plan's first push as the action, unexecutable
  pushes excluded as ``lfd push-to`` does.

**The model** (``--model-dir``, default ``data/push_planning/models/push-frame_linear``) is
``<object>_<surface>/model.h5``, written by ``lfd train-push data/push_planning/pushes/<object>_<surface>/pushes.h5
--features push-frame --model linear --distance yes --out data/push_planning/models/push-frame_linear`` (the
push-planning section's models). When the file is missing and the dataset exists, this script runs that
command first; when the dataset is missing too it stops and prints how to collect it (``lfd collect pushes
--object O --surface S --n 80 --distance-range 0.02 0.12 --keep-reachable --seed 11 --out
data/push_planning/pushes/O_S/pushes.h5``).

Prints and writes (``--out``, default ``data/experiments/env_policies/``): ``results.json`` (the settings,
a summary per object x policy and every episode; rerunning skips the episodes already there) and
``table.md``: success by vision (the env's ``is_success``) and by ground truth (``error_true_m`` <= 5 cm),
mean steps and executed pushes, unexecutable pushes, off-table endings, median final true error, wall and
CPU seconds per episode.

    python experiments/env_policies.py --objects brick:wood --episodes 10
    python experiments/env_policies.py --report          # only rebuild the table from results.json
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

POLICIES = ("random", "planner", "planner-direction")


def model_path(model_dir: Path, obj: str, surf: str) -> Path:
    """The model file of ``obj`` on ``surf``, trained first with ``lfd train-push`` if it is missing."""
    path = model_dir / f"{obj}_{surf}" / "model.h5"
    if path.exists():
        return path
    data = Path("data/push_planning/pushes") / f"{obj}_{surf}" / "pushes.h5"
    if not data.exists():
        sys.exit(f"no model {path} and no dataset {data}: collect it first with\n  lfd collect pushes --object {obj} "
                 f"--surface {surf} --n 80 --distance-range 0.02 0.12 --keep-reachable --seed 11 --out {data}")
    cmd = ["lfd", "train-push", str(data), "--features", "push-frame", "--model", "linear", "--distance", "yes",
           "--out", str(model_dir)]
    print("training the model:", " ".join(cmd))
    subprocess.run(cmd, check=True)
    return path


def run_episode(env: Any, policy: Any, seed: int) -> dict[str, Any]:
    """One episode of ``policy`` on ``env`` from ``reset(seed=seed)``; the record of what happened."""
    wall0, cpu0 = time.perf_counter(), time.process_time()
    obs, info = env.reset(seed=seed)
    policy.reset(seed=seed)
    start, goal = info["start_xy"], obs["desired_goal"].tolist()
    steps = executed = 0
    reasons: Counter[str] = Counter()
    terminated = truncated = False
    while not (terminated or truncated):
        action = policy(obs, info)
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        executed += int(info["executed"])
        if not info["executed"]:
            reasons[info["skip_reason"]] += 1
    return {"seed": seed, "start": start, "goal": goal, "steps": steps, "executed": executed,
            "skipped": dict(reasons), "success_vision": bool(info["is_success"] > 0.5),
            "success_true": bool(info["error_true_m"] <= env.distance_threshold),
            "final_distance_vision_m": float(info["distance_m"]), "final_error_true_m": float(info["error_true_m"]),
            "off_table": bool(info["off_table"]), "terminated": bool(terminated), "truncated": bool(truncated),
            "wall_s": time.perf_counter() - wall0, "cpu_s": time.process_time() - cpu0}


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Counts and means over one object x policy's episodes."""
    n = len(rows)
    skipped: Counter[str] = Counter()
    for r in rows:
        skipped.update(r["skipped"])
    return {"episodes": n,
            "success_vision": sum(r["success_vision"] for r in rows),
            "success_true": sum(r["success_true"] for r in rows),
            "mean_steps": float(np.mean([r["steps"] for r in rows])),
            "mean_executed": float(np.mean([r["executed"] for r in rows])),
            "skipped": dict(skipped), "off_table": sum(r["off_table"] for r in rows),
            "median_final_error_true_m": float(np.median([r["final_error_true_m"] for r in rows])),
            "mean_wall_s": float(np.mean([r["wall_s"] for r in rows])),
            "mean_cpu_s": float(np.mean([r["cpu_s"] for r in rows]))}


def table(summary: dict[str, dict[str, Any]], settings: dict[str, Any]) -> str:
    lines = [f"Episodes `reset(seed={settings['seed']} + i)`, at most `max pushes` steps, success = "
             "within 5 cm of the goal; CPU shared with other jobs (wall under load).", "",
             "| object | surface | policy | max pushes | episodes | success (vision) | success (true) | mean steps | "
             "mean executed | unexecutable pushes | off table | median final error (true) [cm] | "
             "wall / CPU per episode [s] |", "|---" * 13 + "|"]
    for key, s in summary.items():
        obj, surf, pol, mp = key.split("/")
        n = s["episodes"]
        sk = ", ".join(f"{k} {v}" for k, v in sorted(s["skipped"].items())) or "0"
        sv = s["success_vision"]
        lines.append(f"| {obj} | {surf} | {pol} | {mp} | {n} | {sv}/{n} ({100 * sv / n:.0f} %) | "
                     f"{s['success_true']}/{n} | {s['mean_steps']:.1f} | {s['mean_executed']:.1f} | {sk} | "
                     f"{s['off_table']} | {100 * s['median_final_error_true_m']:.1f} | "
                     f"{s['mean_wall_s']:.0f} / {s['mean_cpu_s']:.0f} |")
    return "\n".join(lines) + "\n"


def write(out: Path, settings: dict[str, Any], episodes: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    groups: dict[str, list[dict[str, Any]]] = {}
    for e in episodes:
        groups.setdefault(f"{e['object']}/{e['surface']}/{e['policy']}/{e['max_pushes']}", []).append(e)
    summary = {k: summarise(v) for k, v in groups.items()}
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps({"settings": settings, "summary": summary, "episodes": episodes},
                                                 indent=1))
    (out / "table.md").write_text(table(summary, settings))
    return summary


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--objects", nargs="+", default=["brick:wood"], help="object:surface pairs")
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--seed", type=int, default=1000, help="episode i resets with seed SEED + i")
    p.add_argument("--max-pushes", type=int, default=10)
    p.add_argument("--planner", default="forward", choices=("forward", "inverse"))
    p.add_argument("--policies", nargs="+", default=["random", "planner"], choices=POLICIES,
                   help="planner-direction: after an unexecutable push exclude its direction, stop re-aiming")
    p.add_argument("--model-dir", type=Path, default=Path("data/push_planning/models/push-frame_linear"))
    p.add_argument("--out", type=Path, default=Path("data/experiments/env_policies"))
    p.add_argument("--report", action="store_true", help="only rebuild table.md from results.json")
    args = p.parse_args(argv)
    if args.episodes < 1 or args.max_pushes < 1:
        p.error("--episodes and --max-pushes must be >= 1")

    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from lfd.envs.policies import PlannerPolicy, RandomPolicy
    from lfd.envs.ur10_push import DEFAULT_LENGTH_RANGE, UR10PushEnv
    from lfd.io.push_models import load_push_model

    settings = {"seed": args.seed, "planner": args.planner,
                "length_range": list(DEFAULT_LENGTH_RANGE), "action_type": "continuous",
                "terminate_on_success": True, "model_dir": str(args.model_dir),
                "model_command": "lfd train-push data/push_planning/pushes/<object>_<surface>/pushes.h5 --features "
                                 "push-frame --model linear --distance yes --out " + str(args.model_dir)}
    rfile = args.out / "results.json"
    episodes: list[dict[str, Any]] = json.loads(rfile.read_text())["episodes"] if rfile.exists() else []
    if not args.report:
        for spec in args.objects:
            obj, surf = spec.split(":")
            env = UR10PushEnv(obj, surf, action_type="continuous", length_range=DEFAULT_LENGTH_RANGE,
                              max_pushes=args.max_pushes, terminate_on_success=True)
            needs_model = any(n.startswith("planner") for n in args.policies)
            model = load_push_model(model_path(args.model_dir, obj, surf)) if needs_model else None
            try:
                for name in args.policies:
                    policy = RandomPolicy(env, seed=args.seed) if name == "random" else \
                        PlannerPolicy(env, model, planner=args.planner,
                                      after_failure="direction" if name == "planner-direction" else "push-to")
                    pname = policy.name
                    have = {e["seed"] for e in episodes if e["max_pushes"] == args.max_pushes
                            and (e["object"], e["surface"], e["policy"]) == (obj, surf, pname)}
                    todo = [args.seed + i for i in range(args.episodes) if args.seed + i not in have]
                    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                                  TimeRemainingColumn()) as progress:
                        bar = progress.add_task(f"{obj} on {surf}, {pname}", total=len(todo))
                        for seed in todo:
                            row = {"object": obj, "surface": surf, "policy": pname, "max_pushes": args.max_pushes,
                                   **run_episode(env, policy, seed)}
                            episodes.append(row)
                            write(args.out, settings, episodes)
                            progress.advance(bar)
            finally:
                env.close()
    summary = write(args.out, settings, episodes)
    print(table(summary, settings))
    print(f"wrote {rfile} and {args.out / 'table.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
