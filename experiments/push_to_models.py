"""The push-to models: one push-frame linear model per object over its full, short and nudge pushes.

The push datasets of ``data/push_planning/pushes/<object>_<surface>/`` cover commanded lengths of 2-12 cm past
the object's centre; ``pushes_short/`` adds 0.5-4 cm pushes (the shortest push through the centre still moves
the object by its radius plus its slide, 5-8 cm) and ``pushes_nudge/`` -5 to 0.5 cm ones (the tool stops before
the centre: the last, corrective push of a plan, 1-5 cm). The models are made by the command a person would type,
``lfd train-push <the files> --pool --features push-frame --model linear --distance yes --fit-on all`` (one model per
object over its files, fitted to every push; its metadata records the length range, which bounds the push lengths
``push-to`` plans with): ``<out>/<object>_<surface>/model.h5`` and train-push's ``<out>/metrics.json``. This script
adds the per-band analysis: 5-fold cross-validated error of the same model, over all rows and per band of commanded
length, in ``<out>/cv_bands.json``.

    python experiments/push_to_models.py     # -> data/push_planning/models/push-frame_linear_nudge/
    python experiments/push_to_models.py --sets pushes pushes_short \
        --out data/push_planning/models/push-frame_linear_short   # the previous models (lengths >= 0.5 cm)
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

SETS = ("brick_wood", "duck_rubber", "ball_rubber")
BANDS = ((-0.06, -0.01), (-0.01, 0.0), (0.0, 0.02), (0.02, 0.045), (0.045, 0.07), (0.07, 0.095), (0.095, 0.121))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", default="data/push_planning")
    ap.add_argument("--sets", nargs="+", default=["pushes", "pushes_short", "pushes_nudge"],
                    help="dataset folders under --data, each with <object>_<surface>/pushes.h5")
    ap.add_argument("--out", default="data/push_planning/models/push-frame_linear_nudge")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--folds", type=int, default=5)
    args = ap.parse_args(argv)

    from lfd.cli.stages import run_steps
    from lfd.io.push_dataset import PushArrays, stack_pushes
    from lfd.learn.push_regression import PushRegressorBase
    from lfd.tasks.ur10.training import fit_model, fold_indices, score

    out = Path(args.out)
    files_of = {key: [Path(args.data) / name / key / "pushes.h5" for name in args.sets] for key in SETS}
    run_steps([("pooled push-to models", ["train-push", *(str(f) for fs in files_of.values() for f in fs), "--pool",
                                          "--features", "push-frame", "--model", "linear", "--distance", "yes",
                                          "--fit-on", "all", "--seed", str(args.seed), "--folds", str(args.folds),
                                          "--out", str(out)])])
    summary: dict = {"seed": args.seed, "folds": args.folds, "model": "push-frame linear, distance as input",
                     "sets": list(args.sets),
                     "objects": {}}
    for key, files in files_of.items():
        parts = [stack_pushes(f) for f in files]
        allr = PushArrays.concat(parts)

        def fit(a: PushArrays) -> PushRegressorBase:
            return fit_model("linear", "push-frame", a, seed=args.seed, uses_distance=True)

        # k-fold CV: out-of-fold predictions for every row
        pred = np.full_like(allr.end_xy, np.nan)
        for rows in fold_indices(len(allr), args.seed, args.folds):
            mask = np.zeros(len(allr), dtype=bool)
            mask[rows] = True
            m = fit(allr.subset(~mask))
            pred[mask] = np.asarray(m.predict(allr.start_xy[mask], allr.theta[mask],
                                              allr.distance[mask])).reshape(-1, 2)
        err = np.linalg.norm(pred - allr.end_xy, axis=1)
        bands = {}
        for lo, hi in BANDS:
            k = (allr.distance >= lo) & (allr.distance < hi)
            if k.any():
                travel = np.linalg.norm(allr.end_xy[k] - allr.start_xy[k], axis=1)
                bands[f"{lo:.3f}-{hi:.3f}"] = {"n": int(k.sum()), "cv_rmse_m": float(np.sqrt(np.mean(err[k] ** 2))),
                                               "mean_travel_m": float(travel.mean())}
        from lfd.io.push_models import load_push_model

        path = out / key / "model.h5"
        model = load_push_model(path)  # the model train-push made (fitted to every push, as fit(allr))
        summary["objects"][key] = {"rows": len(allr), "cv_rmse_m": float(np.sqrt(np.mean(err ** 2))),
                                   "in_sample": score(model, allr), "bands": bands, "model_file": str(path),
                                   "distance_range_m": [float(allr.distance.min()), float(allr.distance.max())]}
        print(f"{key}: {len(allr)} pushes, CV RMSE {summary['objects'][key]['cv_rmse_m'] * 100:.1f} cm; " +
              ", ".join(f"d {b}: n {v['n']}, {v['cv_rmse_m'] * 100:.1f} cm, travel {v['mean_travel_m'] * 100:.1f} cm"
                        for b, v in bands.items()))
    (out / "cv_bands.json").write_text(json.dumps(summary, indent=1, default=float))
    print(f"wrote: {out / 'cv_bands.json'} (models and train-push's metrics.json in {out}/)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
