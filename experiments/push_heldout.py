"""Push-effect models scored on held-out datasets collected with seeds never used for training or tuning.

Per object/surface pair: a training dataset (``--train-seed``) and a test dataset (``--test-seed``), both
collected with ``lfd collect pushes --record end`` (the same trials a full record would give, at half the
CPU), 10 cm pushes. Candidate models, fixed before any test set existed: linear and GP on the push-frame
features, with and without the object's vision yaw; baselines linear extrapolation and mean travel. The
"best" model of a pair is chosen by 5-fold cross-validation on its training set alone. Every model is then
scored once on the test set (:func:`lfd.learn.push_scoring.score_table`: RMSE and NMSE (push frame) against
the true end, bootstrap 95 % intervals, RMSE ratios to extrapolation), beside the pair's repeatability floor when
``lfd push-floor`` has written it (``data/floor/<pair>/metrics.json``).

    python experiments/push_heldout.py --collect --pairs brick:wood duck:rubber   # collects what is missing
    python experiments/push_heldout.py                                            # scores what is there

Writes ``data/heldout/metrics.json`` and ``data/heldout/heldout.md``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PAIRS = ("brick:wood", "duck:rubber", "ball:wood", "brick:rubber", "duck:wood", "ball:rubber")
CANDIDATES = (("linear", "push-frame"), ("gp", "push-frame"), ("linear", "push-frame-yaw"), ("gp", "push-frame-yaw"))


def collect(obj: str, surf: str, seed: int, n: int, path: Path, workers: int) -> None:
    from lfd.tasks.ur10.collection import CollectionConfig, collect_pushes

    path.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    s = collect_pushes(CollectionConfig(object=obj, surface=surf, n=n, out=str(path), seed=seed, workers=workers,
                                        record="end").validate())
    print(f"{obj}/{surf} seed {seed}: {s.trials} trials ({s.new_trials} new) in {time.perf_counter() - t0:.0f} s",
          flush=True)


def score_pair(train_path: Path, test_path: Path, floor_path: Path, n_boot: int, seed: int) -> dict[str, Any]:
    from lfd.io.push_dataset import stack_pushes
    from lfd.learn.push_scoring import intervals_disjoint, score_table
    from lfd.tasks.ur10.training import cross_validate, fit_baselines, fit_model, predict_arrays

    train, test = stack_pushes(train_path, min_trials=10), stack_pushes(test_path, min_trials=10)
    models: dict[str, Any] = {}
    cv: dict[str, float] = {}
    for kind, feats in CANDIDATES:
        name = f"{kind}/{feats}"

        def fit(a: Any, kind: str = kind, feats: str = feats) -> Any:
            return fit_model(kind, feats, a, seed=seed)

        cv[name] = cross_validate([train], fit, seed=seed, folds=5)["rmse"]
        models[name] = fit(train)
    base = fit_baselines(train, seed=seed)
    models["extrapolation"], models["mean-travel"] = base["extrapolation"], base["mean-travel"]
    best = min(cv, key=lambda k: cv[k])
    preds = {k: predict_arrays(m, test)[0] for k, m in models.items()}
    table = score_table(test.start_true, test.end_true, preds, theta=test.theta, reference="extrapolation",
                        n_boot=n_boot, rng=np.random.default_rng(seed))
    out: dict[str, Any] = {"train": str(train_path), "test": str(test_path), "train_counts": train.counts,
                           "test_counts": test.counts, "n_train": len(train), "n_test": len(test), "cv_rmse": cv,
                           "best_by_cv": best, **table}
    b = table["models"][best]
    out["best_below_extrapolation"] = 1.0 - b["ratio_to_reference"]
    for other in ("mean-travel", "extrapolation"):
        out[f"best_ci_disjoint_from_{other}"] = intervals_disjoint(b["rmse_ci_m"], table["models"][other]["rmse_ci_m"])
    if floor_path.is_file():
        f = json.loads(floor_path.read_text())["by_distance"].get("0.10")
        if f:
            out["floor_m"], out["floor_ci95_m"] = f["floor_m"], f["floor_ci95_m"]
            out["best_over_floor"] = b["rmse_m"] / f["floor_m"]
            out["best_over_floor_ci"] = [b["rmse_ci_m"][0] / f["floor_m"], b["rmse_ci_m"][1] / f["floor_m"]]
            out["floor_over_extrapolation"] = f["floor_m"] / table["models"]["extrapolation"]["rmse_m"]
    return out


def markdown(res: dict[str, Any]) -> str:
    def ci(v: list[float], scale: float = 100.0, fmt: str = ".2f") -> str:
        return f"{v[0] * scale:{fmt}}..{v[1] * scale:{fmt}}"

    lines = ["| pair | test pushes | best (by CV) | RMSE cm [95 % CI] | extrapolation cm | mean travel cm | "
             "ratio to extrapolation | NMSE | floor cm | best / floor |", "|---|---|---|---|---|---|---|---|---|---|"]
    for key, r in res["pairs"].items():
        m = r["models"]
        b = m[r["best_by_cv"]]
        fl = f"{r['floor_m'] * 100:.2f}" if "floor_m" in r else "-"
        bf = f"{r['best_over_floor']:.1f}" if "best_over_floor" in r else "-"
        lines.append(
            f"| {key} | {r['n_test']} | {r['best_by_cv']} | {b['rmse_m'] * 100:.2f} [{ci(b['rmse_ci_m'])}] | "
            f"{m['extrapolation']['rmse_m'] * 100:.2f} [{ci(m['extrapolation']['rmse_ci_m'])}] | "
            f"{m['mean-travel']['rmse_m'] * 100:.2f} [{ci(m['mean-travel']['rmse_ci_m'])}] | "
            f"{b['ratio_to_reference']:.2f} [{ci(b['ratio_ci'], 1.0)}] | {b['nmse']:.2f} [{ci(b['nmse_ci'], 1.0)}] | "
            f"{fl} | {bf} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--pairs", nargs="*", default=list(PAIRS), help="object:surface pairs")
    p.add_argument("--train-seed", type=int, default=100)
    p.add_argument("--test-seed", type=int, default=200)
    p.add_argument("--n-train", type=int, default=150)
    p.add_argument("--n-test", type=int, default=120, help="test trials (some are skipped: >= 100 pushes left)")
    p.add_argument("--collect", action="store_true", help="collect missing or short datasets first")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--n-boot", type=int, default=2000)
    p.add_argument("--seed", type=int, default=0, help="model, CV and bootstrap seed")
    p.add_argument("--out", type=Path, default=ROOT / "data" / "heldout")
    args = p.parse_args(argv)
    res: dict[str, Any] = {"command": " ".join(["python", *sys.argv]), "train_seed": args.train_seed,
                           "test_seed": args.test_seed, "n_train": args.n_train, "n_test": args.n_test,
                           "candidates": [f"{k}/{f}" for k, f in CANDIDATES], "pairs": {}}
    for pair in args.pairs:
        obj, surf = pair.split(":")
        key = f"{obj}_{surf}"
        paths = {s: args.out / key / f"seed{seed}.h5" for s, seed in (("train", args.train_seed),
                                                                      ("test", args.test_seed))}
        if args.collect:
            collect(obj, surf, args.train_seed, args.n_train, paths["train"], args.workers)
            collect(obj, surf, args.test_seed, args.n_test, paths["test"], args.workers)
        if not all(pth.is_file() for pth in paths.values()):
            print(f"{key}: datasets missing, skipped")
            continue
        res["pairs"][key] = score_pair(paths["train"], paths["test"], ROOT / "data" / "floor" / key / "metrics.json",
                                       args.n_boot, args.seed)
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "metrics.json").write_text(json.dumps(res, indent=2) + "\n")
    (args.out / "heldout.md").write_text(markdown(res))
    print(markdown(res))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
