"""Where a tower build's CPU time goes: ``lfd build-tower`` per seed with CPU timers round its parts.

Each build runs exactly as ``lfd build-tower --seed S`` runs it (the stages' default models under ``$LFD_DATA`` or
``./data``, no video), with a CPU-clock timer (``time.process_time``, a microsecond per call) wrapped round:

- the motions: the DS legs (``TowerMotion.reach``: the learned field, the IK of every control step and the
  physics under them) and the straight lines (``TowerMotion.straight``: their IK plan, ``plan_straight``, and
  their execution);
- the looks: wrist recognition (``TowerSensing.recognise``), overhead images (``TowerSensing.overhead``) and
  the watch's wrist looks (``TowerSensing.wrist_look``);
- what runs inside them: every IK solve (``IKSolver.solve``), every physics step (``Cell.step``) and every
  render (``Cell.render_rgb`` / ``render_depth``).

The first two groups do not overlap each other; the third cuts across them. A timer counts a part once even
when it calls itself. The shares are of the build's CPU time (``build_tower``), which includes loading the cell
and the models.

    python benchmarks/tower_cpu_profile.py --seeds 103 105

Writes ``data/benchmarks/tower_cpu_profile/profile.json`` and ``profile.md``.
"""

from __future__ import annotations

import argparse
import functools
import json
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

OUT_DIR = Path(__file__).resolve().parents[1] / "data" / "benchmarks" / "tower_cpu_profile"


def parts() -> list[tuple[str, Any, str]]:
    """(label, owner, attribute) of every timed part."""
    from lfd.robots.ik import IKSolver
    from lfd.sim.cell import Cell
    from lfd.tasks.katana.tower import motion
    from lfd.tasks.katana.tower.sensing import TowerSensing

    return [
        ("DS legs (field, IK per control step, physics)", motion.TowerMotion, "reach"),
        ("straight lines (IK plan and execution)", motion.TowerMotion, "straight"),
        ("  of which the lines' IK plans", motion, "plan_straight"),
        ("wrist recognition", TowerSensing, "recognise"),
        ("overhead images", TowerSensing, "overhead"),
        ("wrist looks of the watch", TowerSensing, "wrist_look"),
        ("across: IK solves", IKSolver, "solve"),
        ("across: physics steps", Cell, "step"),
        ("across: colour renders", Cell, "render_rgb"),
        ("across: depth renders", Cell, "render_depth"),
    ]


@contextmanager
def timed(spec: list[tuple[str, Any, str]]) -> Iterator[dict[str, list[float]]]:
    """Wrap each part in a CPU timer while inside; yields label -> [seconds, calls]."""
    totals: dict[str, list[float]] = {label: [0.0, 0] for label, _, _ in spec}
    saved = []
    for label, owner, attr in spec:
        fn = getattr(owner, attr)
        saved.append((owner, attr, fn))

        def wrap(fn: Callable, label: str = label) -> Callable:
            depth = [0]

            @functools.wraps(fn)
            def inner(*a: Any, **k: Any) -> Any:
                depth[0] += 1
                t0 = time.process_time()
                try:
                    return fn(*a, **k)
                finally:
                    depth[0] -= 1
                    if depth[0] == 0:
                        totals[label][0] += time.process_time() - t0
                    totals[label][1] += 1
            return inner

        setattr(owner, attr, wrap(fn))
    try:
        yield totals
    finally:
        for owner, attr, fn in saved:
            setattr(owner, attr, fn)


def profile_build(seed: int) -> dict:
    """One build with the timers: its outcome, CPU time and the seconds and calls of each part."""
    from lfd.cli.tower import model_paths
    from lfd.paths import default_data_dir
    from lfd.tasks.katana.tower import TowerConfig, build_tower

    paths = model_paths(default_data_dir())
    with tempfile.TemporaryDirectory() as tmp, timed(parts()) as totals:
        cfg = TowerConfig(seed=seed, calibration=paths["calibration"], pca=paths["pca"], pick_model=paths["pick"],
                          place_model=paths["place"], out=Path(tmp))
        t0 = time.process_time()
        res = build_tower(cfg)
        cpu = time.process_time() - t0
    return {"seed": seed, "full_tower": res.full, "sim_time_s": res.sim_time_s, "cpu_s": cpu,
            "parts_s": {k: v[0] for k, v in totals.items()}, "calls": {k: int(v[1]) for k, v in totals.items()},
            "shares": {k: v[0] / cpu for k, v in totals.items()}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, nargs=2, default=(103, 105), metavar=("FIRST", "LAST"))
    args = ap.parse_args()
    runs = []
    for seed in range(args.seeds[0], args.seeds[1] + 1):
        runs.append(profile_build(seed))
        r = runs[-1]
        print(f"seed {seed}: {r['cpu_s']:.1f} s CPU for {r['sim_time_s']:.1f} s simulated", flush=True)
    labels = list(runs[0]["shares"])
    mean = {k: sum(r["shares"][k] for r in runs) / len(runs) for k in labels}
    per_call = {k: sum(r["parts_s"][k] for r in runs) / max(sum(r["calls"][k] for r in runs), 1) for k in labels}
    cpu_over_sim = sum(r["cpu_s"] / r["sim_time_s"] for r in runs) / len(runs)
    OUT_DIR.mkdir(parents=True, exist_ok=True)
    (OUT_DIR / "profile.json").write_text(json.dumps({"runs": runs, "mean_shares": mean, "cpu_per_call_s": per_call,
                                                      "mean_cpu_over_sim": cpu_over_sim}, indent=1))
    lines = [f"seeds {args.seeds[0]}-{args.seeds[1]}: CPU / simulated {cpu_over_sim:.3f} (mean)", "",
             "| part | share of a build's CPU (mean) | CPU per call [ms] |", "|---|---|---|"]
    lines += [f"| {k} | {100 * mean[k]:.0f} % | {1000 * per_call[k]:.2f} |" for k in labels]
    (OUT_DIR / "profile.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"-> {OUT_DIR / 'profile.json'}")


if __name__ == "__main__":
    main()
