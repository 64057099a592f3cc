"""Is the push-to models' predictive spread honest? Scored on held-out pushes the models never saw.

For each ``--pair OBJECT:SURFACE``: the push-to model (``--model-dir``, ``{kind}`` replaced by the held-out rule's
kind, :mod:`lfd.tasks.ur10.push_model_choice`) predicts the end and its standard deviation for every push of the
pair's held-out test dataset (``--test``, ``{pair}`` replaced by ``<object>_<surface>``; 10 cm pushes collected
with a seed never used for training). Reported per pair: the RMSE of the end against ground truth, the
root-mean predictive standard deviation (``sqrt(mean(sx^2 + sy^2))``, comparable to the RMSE), the mean squared
standardised error per axis (1 for a calibrated Gaussian), and the share of ends inside the 1- and 2-sigma
circles of radius ``k * sqrt((sx^2 + sy^2) / 2)`` (39 % and 86 % for a calibrated isotropic Gaussian).

    python experiments/push_spread_calibration.py --model-dir data/push_planning/models/push-frame_{kind}_nudge \\
        --test data/heldout/{pair}/seed200.h5 --out data/experiments/push_spread_calibration/metrics.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def main(argv: list[str] | None = None) -> int:
    from lfd.io.push_dataset import stack_pushes
    from lfd.io.push_models import load_push_model
    from lfd.tasks.ur10.push_model_choice import push_to_model_kind
    from lfd.tasks.ur10.training import predict_arrays

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pairs", nargs="+", default=["brick:wood", "duck:rubber", "ball:rubber"])
    ap.add_argument("--model-dir", required=True)
    ap.add_argument("--test", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--seed", type=int, default=0, help="unused (nothing is random); recorded")
    args = ap.parse_args(argv)
    rows: dict[str, dict] = {}
    for spec in args.pairs:
        obj, surf = spec.split(":")
        pair = f"{obj}_{surf}"
        mpath = Path(args.model_dir.replace("{kind}", push_to_model_kind(obj, surf))) / pair / "model.h5"
        model = load_push_model(mpath)
        arrays = stack_pushes(args.test.replace("{pair}", pair))
        pred, std = predict_arrays(model, arrays)
        res = pred - arrays.end_true
        row = {"model": str(mpath), "model_name": model.name, "test": args.test.replace("{pair}", pair),
               "n": len(arrays), "rmse_m": float(np.sqrt(np.mean(np.sum(res ** 2, axis=1))))}
        if std is not None:
            z2 = (res / np.maximum(std, 1e-9)) ** 2
            r_iso = np.sqrt(0.5 * np.sum(std ** 2, axis=1))
            dist = np.linalg.norm(res, axis=1)
            row.update({"rms_std_m": float(np.sqrt(np.mean(np.sum(std ** 2, axis=1)))),
                        "mean_z2_x": float(z2[:, 0].mean()), "mean_z2_y": float(z2[:, 1].mean()),
                        "inside_1sigma": float(np.mean(dist <= r_iso)),
                        "inside_2sigma": float(np.mean(dist <= 2 * r_iso))})
        rows[pair] = row
        print(json.dumps({pair: row}))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"command": " ".join(sys.argv), "pairs": rows}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
