"""How much of the sideways push displacement the object's vision yaw can explain (training split only).

For brick/wood and duck/rubber (all trials), on the seed-0 80:20 **training** split (the test split is
not read): the true push-frame displacement (along, side) [m], least squares on the yaw harmonics
``[1, cos 2phi, sin 2phi, cos phi, sin phi]`` (``phi = theta - vision yaw``) and its R^2; the sideways
std of pushes flagged ``slipped`` and of the others; the lateral offset of the pusher's aim point
(``push_x``, ``push_y``) from the vision centre.

Run: ``python experiments/push_slip_diagnostic.py`` -> ``data/experiments/push_models/slip_diagnostic.json``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from lfd.io.metrics import write_metrics
from lfd.io.push_dataset import PushDataset, stack_pushes
from lfd.learn.push_regression import to_push_frame
from lfd.tasks.ur10.training import split_indices


def r2(x: np.ndarray, y: np.ndarray) -> float:
    w, *_ = np.linalg.lstsq(x, y, rcond=None)
    return float(1 - np.sum((y - x @ w) ** 2) / np.sum((y - y.mean()) ** 2))


def diagnose(path: Path, seed: int) -> dict[str, Any]:
    a = stack_pushes(path, min_trials=10)
    tr = a.subset(split_indices(len(a), seed)[0])
    attrs = PushDataset.open(path).trial_attrs()
    disp = to_push_frame(tr.start_true, tr.end_true, tr.theta)
    phi = tr.theta - tr.yaw_or_nan()
    ok = np.isfinite(phi)
    x = np.column_stack([np.ones(ok.sum()), np.cos(2 * phi[ok]), np.sin(2 * phi[ok]), np.cos(phi[ok]),
                         np.sin(phi[ok])])
    slipped = np.array([bool(attrs[int(i)].get("slipped", False)) for i in tr.index])
    aim = np.array([[attrs[int(i)]["push_x"], attrs[int(i)]["push_y"]] for i in tr.index], dtype=float)
    aim_off = to_push_frame(tr.start_xy, aim, tr.theta)
    return {"n_train": len(tr), "r2_side_yaw_harmonics": r2(x, disp[ok, 1]),
            "r2_along_yaw_harmonics": r2(x, disp[ok, 0]), "side_std_m": float(disp[:, 1].std()),
            "slipped_share": float(slipped.mean()),
            "side_std_slipped_m": float(disp[slipped, 1].std()) if slipped.any() else None,
            "side_std_not_slipped_m": float(disp[~slipped, 1].std()) if (~slipped).any() else None,
            "aim_lateral_offset_std_m": float(aim_off[:, 1].std())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=Path("data/pushes"))
    ap.add_argument("--out", type=Path, default=Path("data/experiments/push_models"))
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    res = {k: diagnose(args.data / k / "pushes.h5", args.seed) for k in ("brick_wood", "duck_rubber")
           if (args.data / k / "pushes.h5").is_file()}
    for k, v in res.items():
        print(k, {n: (round(x, 4) if isinstance(x, float) else x) for n, x in v.items()})
    args.out.mkdir(parents=True, exist_ok=True)
    write_metrics(args.out / "slip_diagnostic.json", {"seed": args.seed, "datasets": res})


if __name__ == "__main__":
    main()
