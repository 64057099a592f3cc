"""push-to from an empty data root, as a new user runs it: the time to the first push, then the evaluation.

For each evaluated object/surface (brick on wood, duck on rubber, ball on rubber) it runs, as a subprocess and
in a data root that holds no model of that object::

    lfd --data-dir ROOT push-to --goal 0.3 0.2 --object O --surface S --seed 0

which makes its own model first (three seeded collections and one pooled ``train-push``, each printed) and then
pushes. The command's ``metrics.json`` records the set-up's steps (``model_setup_s``) and when its first push was
done (``first_push_after_s``, from the command's start). With ``--eval-seed N`` it then runs
``experiments/push_to_eval.py --seed N --model-dir ROOT/models/push/push-frame_linear`` on those models only.

Writes ``--out`` (default ``data/experiments/push_to_fresh/``): ``first_push.json`` (per object: wall time of the
command, first push, set-up steps, reached) and, with ``--eval-seed``, ``eval_seed<N>/`` (the evaluation's
results and ``summary.md``/``summary.json``).

    python experiments/push_to_fresh.py --root /tmp/lfd_fresh --eval-seed 7
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

OBJECTS = ("brick:wood", "duck:rubber", "ball:rubber")
GOAL = ("0.3", "0.2")


def first_push(root: Path, spec: str, seed: int, log: Path) -> dict:
    """Run push-to for ``spec`` in ``root`` (its model missing) and return its timings and result."""
    obj, surf = spec.split(":")
    model = root / "models" / "push" / "push-frame_linear" / f"{obj}_{surf}" / "model.h5"
    if model.exists():
        raise SystemExit(f"{model} exists: give a --root without a model of the {obj} on {surf}")
    out = root / "push_to" / f"{obj}_{surf}"
    cmd = [sys.executable, "-m", "lfd", "--data-dir", str(root), "push-to", "--goal", *GOAL, "--object", obj,
           "--surface", surf, "--seed", str(seed), "--out", str(out)]
    t0 = time.perf_counter()
    with log.open("a") as fh:
        fh.write("$ " + " ".join(cmd[2:]) + "\n")
        fh.flush()
        code = subprocess.call(cmd, stdout=fh, stderr=subprocess.STDOUT, env={**os.environ, "COLUMNS": "160"})
    wall = time.perf_counter() - t0
    if code != 0:
        raise SystemExit(f"push-to for the {obj} on {surf} failed (exit {code}); see {log}")
    metrics = json.loads((out / "metrics.json").read_text())
    return {"object": obj, "surface": surf, "command_wall_s": round(wall, 1),
            "first_push_after_s": metrics.get("first_push_after_s"), "model_setup_s": metrics.get("model_setup_s"),
            "reached_true": metrics.get("reached_true"), "pushes": metrics.get("pushes"),
            "final_err_true_m": metrics.get("final_err_true_m")}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", required=True, help="data root without models (made if missing)")
    ap.add_argument("--objects", default=",".join(OBJECTS))
    ap.add_argument("--seed", type=int, default=0, help="push-to's --seed (placement, depth noise)")
    ap.add_argument("--eval-seed", type=int, default=None, help="then evaluate the models on these fresh pairs")
    ap.add_argument("--eval-workers", type=int, default=1, help="objects evaluated at once")
    ap.add_argument("--out", default="data/experiments/push_to_fresh")
    args = ap.parse_args(argv)
    root, out = Path(args.root), Path(args.out)
    root.mkdir(parents=True, exist_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    rows = [first_push(root, s, args.seed, out / "push_to.log") for s in args.objects.split(",") if s]
    (out / "first_push.json").write_text(json.dumps({"cpus": os.cpu_count(), "runs": rows}, indent=1) + "\n")
    for r in rows:
        print(f"{r['object']}/{r['surface']}: first push {r['first_push_after_s']} s after the command started "
              f"(set-up {sum((r['model_setup_s'] or {}).values()):.0f} s); reached {r['reached_true']}")
    if args.eval_seed is None:
        return 0
    import push_to_eval

    return push_to_eval.main(["--seed", str(args.eval_seed), "--objects", args.objects,
                              "--model-dir", str(root / "models" / "push" / "push-frame_linear"),
                              "--workers", str(args.eval_workers), "--out", str(out / f"eval_seed{args.eval_seed}")])


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    sys.exit(main())
