"""Push-effect models scored on held-out datasets collected with seeds never used for training or tuning.

Per object/surface pair: a training dataset (``--train-seed``) and a test dataset (``--test-seed``), both
collected with ``lfd collect pushes --record end`` (the same trials a full record would give, at half the
CPU), 10 cm pushes. Candidate models, fixed before any test set existed: linear and GP on the push-frame
features, with and without the object's vision yaw; baselines linear extrapolation and mean travel. The
"best" model of a pair is chosen by 5-fold cross-validation on its training set alone. Every model is then
scored once on the test set (:func:`lfd.learn.push_scoring.score_table`: RMSE and NMSE (push frame) against
the true end, bootstrap 95 % intervals, RMSE ratios to extrapolation), beside the pair's repeatability floor when
``lfd push-floor`` has written it (``data/floor/<pair>/metrics.json``).

Beside them: the analytical model (:mod:`lfd.tasks.ur10.push_physics_facts`: limit-surface pushing of the
brick and the duck, the rolling ball, every number from the MJCF, nothing fitted) with the vision yaw
(``limit-surface``), with the yaw left unknown (``limit-surface/no-yaw``), and with its travel along the push
set by the training pushes (``limit-surface+offset``, one number). And the feature study: a GP on the
push-frame features plus each group of camera features (:mod:`lfd.learn.push_features`, from the same
``object_start/points`` the vision uses) and the analytical model's prediction as two more columns
(``physics``), each scored with its RMSE ratio to the GP without extra features (``feat:none``).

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


FEATURE_SETS = (("none",), ("yaw",), ("contact",), ("face",), ("footprint",), ("physics",),
                ("yaw", "contact", "face", "footprint"), ("yaw", "contact", "face", "footprint", "physics"))


def camera_rows(path: Path, arrays: Any) -> list[dict[str, float]]:
    """:func:`lfd.learn.push_features.camera_features` of every push of ``arrays`` (read from ``path``)."""
    from lfd.io.push_dataset import PushDataset
    from lfd.learn.push_features import camera_features

    ds = PushDataset.open(path)
    yaw = arrays.yaw_or_nan()
    return [camera_features(ds.read_dataset(int(i), "object_start/points"), arrays.start_xy[k],
                            float(arrays.theta[k]), float(arrays.distance[k]), float(yaw[k]))
            for k, i in enumerate(arrays.index)]


def feature_gp(train: Any, test: Any, x_train: np.ndarray, x_test: np.ndarray, seed: int) -> np.ndarray:
    """A GP (the ``gp`` settings of :mod:`lfd.learn.push_regressors`) on push-frame + extra columns: test ends."""
    from lfd.learn.push_regression import from_push_frame, push_features, to_push_frame
    from lfd.learn.push_regressors import make_estimator

    def design(a: Any, extra: np.ndarray) -> np.ndarray:
        return np.hstack([push_features("push-frame", a.start_xy, a.theta)[:, 1:], extra])

    xa, xb = design(train, x_train), design(test, x_test)
    y = to_push_frame(train.start_xy, train.end_xy, train.theta)
    out = np.zeros((len(test), 2))
    for j in range(2):
        est = make_estimator("gp", xa.shape[1], seed)
        est.fit(xa, y[:, j])
        out[:, j] = est.predict(xb)
    return from_push_frame(test.start_xy, out, test.theta)


def score_pair(train_path: Path, test_path: Path, floor_path: Path, n_boot: int, seed: int,
               features: bool = True, cv_known: dict[str, float] | None = None) -> dict[str, Any]:
    from lfd.io.push_dataset import stack_pushes
    from lfd.learn.push_features import feature_matrix, fill_missing
    from lfd.learn.push_regression import to_push_frame
    from lfd.learn.push_scoring import intervals_disjoint, score_table
    from lfd.tasks.ur10.push_physics_facts import physics_model
    from lfd.tasks.ur10.training import cross_validate, fit_baselines, fit_model, predict_arrays

    train, test = stack_pushes(train_path, min_trials=10), stack_pushes(test_path, min_trials=10)
    models: dict[str, Any] = {}
    cv: dict[str, float] = {}
    for kind, feats in CANDIDATES:
        name = f"{kind}/{feats}"

        def fit(a: Any, kind: str = kind, feats: str = feats) -> Any:
            return fit_model(kind, feats, a, seed=seed)

        cv[name] = (cv_known[name] if cv_known and name in cv_known
                    else cross_validate([train], fit, seed=seed, folds=5)["rmse"])
        models[name] = fit(train)
    base = fit_baselines(train, seed=seed)
    models["extrapolation"], models["mean-travel"] = base["extrapolation"], base["mean-travel"]
    best = min(cv, key=lambda k: cv[k])
    preds = {k: predict_arrays(m, test)[0] for k, m in models.items()}
    obj, surf = str(train.object[0]), str(train.surface[0])
    phys = physics_model(obj, surf)
    preds["limit-surface"] = phys.predict(test.start_xy, test.theta, test.distance, object_yaw=test.yaw_or_nan())
    preds["limit-surface/no-yaw"] = phys.predict(test.start_xy, test.theta, test.distance)
    along = to_push_frame(train.start_xy, train.end_xy, train.theta)[:, 0]
    cal = phys.calibrated(train.theta, train.distance, along, object_yaw=train.yaw_or_nan())
    preds["limit-surface+offset"] = cal.predict(test.start_xy, test.theta, test.distance,
                                                object_yaw=test.yaw_or_nan())
    feat: dict[str, Any] = {}
    if features:
        rows_tr, rows_te = camera_rows(train_path, train), camera_rows(test_path, test)
        phys_tr = phys.displacement(train.theta, train.distance, train.yaw_or_nan())
        phys_te = phys.displacement(test.theta, test.distance, test.yaw_or_nan())
        for groups in FEATURE_SETS:
            cam = tuple(g for g in groups if g not in ("none", "physics"))
            xa, xb = feature_matrix(rows_tr, cam), feature_matrix(rows_te, cam)
            if "physics" in groups:
                xa, xb = np.hstack([xa, phys_tr]), np.hstack([xb, phys_te])
            xa, xb = fill_missing(xa, xb)
            keep = np.ptp(xa, axis=0) > 1e-9 if xa.size else np.zeros(0, dtype=bool)
            preds["feat:" + "+".join(groups)] = feature_gp(train, test, xa[:, keep], xb[:, keep], seed)
        fr = [k for k in preds if k.startswith("feat:")]
        feat = score_table(test.start_true, test.end_true, {k: preds[k] for k in fr}, theta=test.theta,
                           reference="feat:none", n_boot=n_boot, rng=np.random.default_rng(seed + 1))
    table = score_table(test.start_true, test.end_true, preds, theta=test.theta, reference="extrapolation",
                        n_boot=n_boot, rng=np.random.default_rng(seed))
    out: dict[str, Any] = {"train": str(train_path), "test": str(test_path), "train_counts": train.counts,
                           "test_counts": test.counts, "n_train": len(train), "n_test": len(test), "cv_rmse": cv,
                           "best_by_cv": best, "along_offset_m": cal.along_offset, **table}
    if feat:
        out["features_vs_none"] = feat["models"]
    b = table["models"][best]
    out["best_below_extrapolation"] = 1.0 - b["ratio_to_reference"]
    for other in ("mean-travel", "extrapolation", "limit-surface", "limit-surface+offset"):
        out[f"best_ci_disjoint_from_{other}"] = intervals_disjoint(b["rmse_ci_m"], table["models"][other]["rmse_ci_m"])
    if floor_path.is_file():
        f = json.loads(floor_path.read_text())["by_distance"].get("0.10")
        if f:
            out["floor_m"], out["floor_ci95_m"] = f["floor_m"], f["floor_ci95_m"]
            out["best_over_floor"] = b["rmse_m"] / f["floor_m"]
            out["best_over_floor_ci"] = [b["rmse_ci_m"][0] / f["floor_m"], b["rmse_ci_m"][1] / f["floor_m"]]
            for m in table["models"].values():
                m["over_floor"] = m["rmse_m"] / f["floor_m"]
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
    lines += ["", "| pair | limit-surface cm | no yaw cm | +offset cm | best cm | best below limit-surface | "
              "NMSE limit-surface | NMSE +offset | limit-surface / floor |", "|---|---|---|---|---|---|---|---|---|"]
    for key, r in res["pairs"].items():
        m = r["models"]
        b = m[r["best_by_cv"]]
        p, q, o = m["limit-surface"], m["limit-surface/no-yaw"], m["limit-surface+offset"]
        fl = f"{p['over_floor']:.1f}" if "over_floor" in p else "-"
        lines.append(
            f"| {key} | {p['rmse_m'] * 100:.2f} [{ci(p['rmse_ci_m'])}] | "
            f"{q['rmse_m'] * 100:.2f} [{ci(q['rmse_ci_m'])}] | "
            f"{o['rmse_m'] * 100:.2f} [{ci(o['rmse_ci_m'])}] | {b['rmse_m'] * 100:.2f} | "
            f"{'yes' if r['best_ci_disjoint_from_limit-surface'] and b['rmse_m'] < p['rmse_m'] else 'no'} | "
            f"{p['nmse']:.2f} [{ci(p['nmse_ci'], 1.0)}] | {o['nmse']:.2f} [{ci(o['nmse_ci'], 1.0)}] | {fl} |")
    if any("features_vs_none" in r for r in res["pairs"].values()):
        names = list(next(r for r in res["pairs"].values() if "features_vs_none" in r)["features_vs_none"])
        lines += ["", "| pair | " + " | ".join(n.removeprefix("feat:") for n in names) + " |",
                  "|---|" + "---|" * len(names)]
        for key, r in res["pairs"].items():
            f = r.get("features_vs_none")
            if not f:
                continue
            cells = [f"{f[n]['rmse_m'] * 100:.2f} ({f[n]['ratio_to_reference']:.2f} [{ci(f[n]['ratio_ci'], 1.0)}])"
                     for n in names]
            lines.append(f"| {key} | " + " | ".join(cells) + " |")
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
    p.add_argument("--no-features", action="store_true", help="skip the camera-feature study")
    p.add_argument("--merge", action="store_true", help="keep the other pairs already in the output's metrics.json")
    p.add_argument("--cv-from", type=Path, default=None,
                   help="take the candidates' CV RMSE from an earlier metrics.json of the same datasets and --seed")
    args = p.parse_args(argv)
    res: dict[str, Any] = {"command": " ".join(["python", *sys.argv]), "train_seed": args.train_seed,
                           "test_seed": args.test_seed, "n_train": args.n_train, "n_test": args.n_test,
                           "candidates": [f"{k}/{f}" for k, f in CANDIDATES], "pairs": {}}
    if args.merge and (args.out / "metrics.json").is_file():
        res["pairs"] = json.loads((args.out / "metrics.json").read_text()).get("pairs", {})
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
        known = None
        if args.cv_from is not None:
            known = json.loads(args.cv_from.read_text()).get("pairs", {}).get(key, {}).get("cv_rmse")
        res["pairs"][key] = score_pair(paths["train"], paths["test"], ROOT / "data" / "floor" / key / "metrics.json",
                                       args.n_boot, args.seed, features=not args.no_features, cv_known=known)
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "metrics.json").write_text(json.dumps(res, indent=2) + "\n")
    (args.out / "heldout.md").write_text(markdown(res))
    print(markdown(res))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
