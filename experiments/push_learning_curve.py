"""Learning curves against physics: how many pushes a learned model needs to beat the analytical model.

Per object/surface pair, on the held-out datasets of ``experiments/push_heldout.py`` (training seed 100,
test seed 200, 10 cm pushes): the pair's best learned model (the one 5-fold cross-validation on the whole
training set chose, read from ``data/heldout/metrics.json``; gp/push-frame if that file is missing) is fitted
on random subsets of the training pushes (sizes 10, 20, 40, 80, 120 and all of them; 5 seeded subsets each
but one of all) and scored on the whole test set against the true end. Beside it: mean travel and the
analytical model with its travel offset, fitted on the same subsets; linear extrapolation and the analytical
model (nothing fitted) as flat lines; the pair's 10 cm floor. The training sets hold 137-150 pushes, not 300:
the curve ends there.

A diagnostic beside it (``nearest_yaw``): for each test push of the brick and the duck, the training push whose
vision yaw relative to the push is nearest (modulo the outline's symmetry) and the correlation of their true
sideways displacements; if the sideways slip were a function of the relative yaw, neighbours less than a
degree apart would agree.

The crossing is the number of training pushes from which the learned model's mean RMSE stays below the
analytical model's at every larger size, linearly interpolated between the two sizes around it ("<= 10" if it
is below at every size; none if it is not below with all the training pushes).

    python experiments/push_learning_curve.py [--pairs brick:wood ...] [--repeats 5] [--seed 0]

Writes ``data/experiments/push_learning_curve/results.json`` and ``learning_curve.png``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PAIRS = ("brick:wood", "duck:rubber", "ball:wood", "brick:rubber", "duck:wood", "ball:rubber")
SIZES = (10, 20, 40, 80, 120)


def rmse(pred: np.ndarray, true: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((pred - true) ** 2, axis=1))))


def crossing(sizes: list[int], learned: list[float], target: float) -> float | str | None:
    """The training size from which ``learned`` (per size) stays below ``target`` at every larger size,
    interpolated between the last size at or above it and the next one; None if the last size is not below."""
    above = [k for k, v in enumerate(learned) if v >= target]
    if not above:
        return f"<= {sizes[0]}"
    k = above[-1]
    if k == len(sizes) - 1:
        return None
    n0, v0, n1, v1 = sizes[k], learned[k], sizes[k + 1], learned[k + 1]
    return float(n0 + (v0 - target) / (v0 - v1) * (n1 - n0))


def curve_pair(key: str, heldout: Path, best: str, repeats: int, seed: int) -> dict[str, Any]:
    from lfd.io.push_dataset import stack_pushes
    from lfd.learn.push_baselines import ExtrapolationBaseline, MeanTravelBaseline
    from lfd.learn.push_regression import to_push_frame
    from lfd.tasks.ur10.push_physics_facts import physics_model
    from lfd.tasks.ur10.training import fit_model, predict_arrays

    train = stack_pushes(heldout / key / "seed100.h5", min_trials=10)
    test = stack_pushes(heldout / key / "seed200.h5", min_trials=10)
    obj, surf = key.split("_")
    phys = physics_model(obj, surf)
    kind, feats = best.split("/")
    n = len(train)
    sizes = sorted({s for s in SIZES if s < n} | {n})
    rng = np.random.default_rng(seed + 7)
    yaw_te = test.yaw_or_nan()
    curves: dict[str, dict[str, list[float]]] = {f"learned ({best})": {"rmse": [], "rmse_std": []},
                                                 "mean-travel": {"rmse": [], "rmse_std": []},
                                                 "limit-surface+offset": {"rmse": [], "rmse_std": []}}
    for size in sizes:
        vals: dict[str, list[float]] = {k: [] for k in curves}
        for _ in range(1 if size == n else repeats):
            sub = train.subset(np.sort(rng.choice(n, size=size, replace=False)))
            model = fit_model(kind, feats, sub, seed=seed)
            vals[f"learned ({best})"].append(rmse(predict_arrays(model, test)[0], test.end_true))
            mt = MeanTravelBaseline.fit(sub.start_xy, sub.theta, sub.end_xy, sub.distance)
            vals["mean-travel"].append(rmse(mt.predict(test.start_xy, test.theta, test.distance), test.end_true))
            along = to_push_frame(sub.start_xy, sub.end_xy, sub.theta)[:, 0]
            cal = phys.calibrated(sub.theta, sub.distance, along, object_yaw=sub.yaw_or_nan())
            vals["limit-surface+offset"].append(
                rmse(cal.predict(test.start_xy, test.theta, test.distance, object_yaw=yaw_te), test.end_true))
        for k, v in vals.items():
            curves[k]["rmse"].append(float(np.mean(v)))
            curves[k]["rmse_std"].append(float(np.std(v)))
        print(f"{key} n={size}: " + ", ".join(f"{k} {curves[k]['rmse'][-1] * 100:.2f}" for k in curves), flush=True)
    flat = {"extrapolation": rmse(ExtrapolationBaseline().predict(test.start_xy, test.theta, test.distance),
                                  test.end_true),
            "limit-surface": rmse(phys.predict(test.start_xy, test.theta, test.distance, object_yaw=yaw_te),
                                  test.end_true)}
    learned = curves[f"learned ({best})"]["rmse"]
    nearest: dict[str, float] | None = None
    if obj in ("brick", "duck"):
        span = np.pi if obj == "brick" else 2 * np.pi
        rt, re = (train.yaw_or_nan() - train.theta) % span, (yaw_te - test.theta) % span
        side_tr = to_push_frame(train.start_true, train.end_true, train.theta)[:, 1]
        side_te = to_push_frame(test.start_true, test.end_true, test.theta)[:, 1]
        gap = np.abs((re[:, None] - rt[None, :] + span / 2) % span - span / 2)
        gap = np.where(np.isfinite(gap), gap, np.inf)
        k = np.argmin(gap, axis=1)
        ok = np.isfinite(gap[np.arange(len(k)), k])
        nearest = {"median_gap_deg": float(np.degrees(np.median(gap[np.arange(len(k)), k][ok]))),
                   "side_correlation": float(np.corrcoef(side_te[ok], side_tr[k][ok])[0, 1]),
                   "side_rmse_m": float(np.sqrt(np.mean((side_te[ok] - side_tr[k][ok]) ** 2))),
                   "side_rms_m": float(np.sqrt(np.mean(side_te[ok] ** 2)))}
    floor_path = ROOT / "data" / "floor" / key / "metrics.json"
    floor = None
    if floor_path.is_file():
        f = json.loads(floor_path.read_text())["by_distance"].get("0.10")
        floor = f["floor_m"] if f else None
    cross = crossing(sizes, learned, flat["limit-surface"])
    cross_cal = crossing(sizes, learned, curves["limit-surface+offset"]["rmse"][-1])
    return {"n_train": n, "n_test": len(test), "best": best, "sizes": sizes, "curves": curves, "flat": flat,
            "floor_m": floor, "nearest_yaw": nearest, "crossing": cross if isinstance(cross, float) else None,
            "crossing_label": cross if cross is not None else f"not within {n}",
            "crossing_vs_offset_label": cross_cal if cross_cal is not None else f"not within {n}"}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--pairs", nargs="*", default=list(PAIRS), help="object:surface pairs")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--seed", type=int, default=0, help="subset and model seed")
    p.add_argument("--heldout", type=Path, default=ROOT / "data" / "heldout")
    p.add_argument("--out", type=Path, default=ROOT / "data" / "experiments" / "push_learning_curve")
    args = p.parse_args(argv)
    from lfd.viz.push_curve_plots import plot_physics_curves

    chosen: dict[str, str] = {}
    mpath = args.heldout / "metrics.json"
    if mpath.is_file():
        chosen = {k: v["best_by_cv"] for k, v in json.loads(mpath.read_text()).get("pairs", {}).items()}
    res: dict[str, Any] = {"command": " ".join(["python", *sys.argv]), "seed": args.seed, "repeats": args.repeats,
                           "train_seed": 100, "test_seed": 200, "pairs": {}}
    for pair in args.pairs:
        key = pair.replace(":", "_")
        res["pairs"][key] = curve_pair(key, args.heldout, chosen.get(key, "gp/push-frame"), args.repeats,
                                       args.seed)
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "results.json").write_text(json.dumps(res, indent=2) + "\n")
    plot_physics_curves(args.out / "learning_curve.png", res["pairs"])
    for key, r in res["pairs"].items():
        print(f"{key}: learned passes limit-surface at {r['crossing_label']} pushes "
              f"(limit-surface+offset at all pushes: {r['crossing_vs_offset_label']})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
