"""Push-effect models on the six push datasets (the study's chapter 4 and 5.2), every model and baseline.

What it shows:

1. For each object x surface (its first 50 trials, the study's size): every feature set (phi0..phi3,
   push-frame) x model (linear, knn, gbr, gp) and the four baselines (random, no motion, linear
   extrapolation, mean travel): combined RMSE on the seeded 80:20 test split and 5-fold CV (mean, std).
2. The study's tables for brick (its yellow "lego block") on wood and duck on rubber: RMSE X / Y /
   combined of random, extrapolation, mean travel, the pre-declared model and the best one, next to
   the study's numbers; the must-show checks (>= 45 % below extrapolation, below mean travel).
3. Universal models (phi1 and push-frame features + one-hot object/surface, all six datasets) against
   the per-dataset models on the same test pushes.
4. Learning curves (test RMSE vs training pushes) on brick/wood and duck/rubber with all their trials.
5. If ``<data>/brick_wood_var/pushes.h5`` exists (pushes of 4-12 cm): models with and without the push
   length as an input.
6. Orientation-aware models (``push-frame-yaw``: push-frame + the push direction relative to the
   object's vision yaw before the push, from its points), every model kind, same split and CV; the
   accuracy of the vision yaw against the simulator's (after removing the constant body offset); and
   the same protocol (seed-0 80:20 split, 5-fold CV) on all trials of brick/wood and duck/rubber.

The **pre-declared model** (one configuration for every dataset, fixed before looking at test scores)
is the configuration with the lowest mean CV RMSE over the six datasets (of the five original feature
sets, as before); the **pre-declared yaw model** is, by the same rule, the push-frame-yaw configuration
with the lowest mean CV RMSE over the six datasets. Scores are against ground truth; inputs and
training targets are vision.

Prints the tables; writes ``results.json``, ``table.md`` and figures (``arrows_<ds>.png``,
``learning_curves.png``, ``residuals_<ds>.png``, ``test_rmse.png``) into ``--out`` (default
``data/experiments/push_models``). Run: ``python experiments/push_models.py [--seed 0]``.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):  # small problems: threads only cost
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

from lfd.io.metrics import write_metrics  # noqa: E402
from lfd.io.push_dataset import PushArrays, PushDataset, stack_pushes, vector_attr  # noqa: E402
from lfd.learn.push_baselines import ExtrapolationBaseline, MeanTravelBaseline  # noqa: E402
from lfd.learn.push_regression import YAW_SETS  # noqa: E402
from lfd.learn.push_regressors import MODEL_KINDS  # noqa: E402
from lfd.tasks.ur10.training import (  # noqa: E402
    STUDY_TEST_RMSE,
    cross_validate,
    fit_baselines,
    fit_model,
    learning_curve,
    predict_arrays,
    score,
    split_all,
    split_arrays,
)
from lfd.viz.push_model_plots import plot_arrows, plot_learning_curves, plot_residuals  # noqa: E402

DATASETS = [f"{o}_{s}" for o in ("ball", "duck", "brick") for s in ("wood", "rubber")]
HEADLINE = ("brick_wood", "duck_rubber")
#: the original feature sets (the main table and the pre-declared model); the yaw sets are added rows
FEATURE_SETS = ("phi0", "phi1", "phi2", "phi3", "push-frame")
UNIVERSAL_FEATURES = ("phi1", "push-frame")
CURVE_MODELS = (("linear", "phi1"), ("linear", "push-frame"), ("knn", "push-frame"), ("gbr", "push-frame"),
                ("gp", "push-frame"), ("gp", "phi1"))


def cfg_name(kind: str, features: str) -> str:
    return f"{kind}-{features}"


def first_trials(arr: PushArrays, path: Path, n: int) -> PushArrays:
    """The rows of trials ``0..n-1``, with the left-out counts of those trials."""
    attrs = {i: a for i, a in PushDataset.open(path).trial_attrs().items() if i < n}
    counts = {"trials": len(attrs), "used": int(np.sum(arr.index < n)),
              "skipped": sum(1 for a in attrs.values() if not a["executed"]),
              "toppled": sum(1 for a in attrs.values() if a["executed"] and a["toppled"]),
              "stuck": sum(1 for a in attrs.values() if a["executed"] and not a["toppled"] and a["stuck"])}
    counts["no_vision"] = counts["trials"] - counts["used"] - counts["skipped"] - counts["toppled"] - counts["stuck"]
    sub = arr.subset(np.flatnonzero(arr.index < n))
    return PushArrays(sub.start_xy, sub.theta, sub.distance, sub.end_xy, sub.start_true, sub.end_true, sub.index,
                      sub.object, sub.surface, counts, sub.object_yaw)


def baseline_refitter(name: str, baseline: Any) -> Any:
    """The fit function cross-validation uses for a baseline: mean travel is refitted on each fold's
    training pushes; the others have nothing to learn (the fitted baseline is returned as it is)."""
    if name == "mean-travel":
        return lambda a: MeanTravelBaseline.fit(a.start_xy, a.theta, a.end_xy, a.distance)
    return lambda a: baseline


def per_dataset(parts: dict[str, PushArrays], seed: int, log: Any) -> dict[str, Any]:
    """Every configuration and baseline on every dataset: train/test scores and CV."""
    out: dict[str, Any] = {}
    for key, arr in parts.items():
        t0 = time.perf_counter()
        tr, te = split_arrays(arr, seed)
        res: dict[str, Any] = {"n_train": len(tr), "n_test": len(te), "counts": arr.counts}
        for kind in MODEL_KINDS:
            for feat in (*FEATURE_SETS, *YAW_SETS):
                def fit(a: PushArrays, kind: str = kind, feat: str = feat) -> Any:
                    return fit_model(kind, feat, a, seed=seed)
                m = fit(tr)
                res[cfg_name(kind, feat)] = {"train": score(m, tr), "test": score(m, te),
                                             "cv": cross_validate([arr], fit, seed=seed)}
        for name, b in fit_baselines(tr, seed).items():
            fitb = baseline_refitter(name, b)
            res[name] = {"train": score(b, tr), "test": score(b, te), "cv": cross_validate([arr], fitb, seed=seed)}
        out[key] = res
        log(f"{key}: {len(arr)} pushes, {time.perf_counter() - t0:.0f} s")
    return out


def universal(parts: dict[str, PushArrays], seed: int, log: Any) -> dict[str, Any]:
    """Universal models (one-hot object/surface) scored per dataset on the per-dataset test pushes."""
    keys = list(parts)
    group = [parts[k] for k in keys]
    train, test = split_all(group, seed, 0.2)
    out: dict[str, Any] = {}
    for kind in MODEL_KINDS:
        for feat in UNIVERSAL_FEATURES:
            t0 = time.perf_counter()

            def fit(a: PushArrays, kind: str = kind, feat: str = feat) -> Any:
                return fit_model(kind, feat, a, seed=seed, universal=True)
            m = fit(train)
            rows = {k: np.flatnonzero((test.object == k.split("_")[0]) & (test.surface == k.split("_")[1]))
                    for k in keys}
            cv = cross_validate(group, fit, seed=seed)
            out[cfg_name(kind, feat)] = {"test": {k: score(m, test.subset(r)) for k, r in rows.items()},
                                         "test_all": score(m, test), "cv": cv}
            log(f"universal {cfg_name(kind, feat)}: {time.perf_counter() - t0:.0f} s")
    return out


def curves(full: dict[str, PushArrays], seed: int, log: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key in HEADLINE:
        if key not in full:
            continue
        arr = full[key]
        tr, te = split_arrays(arr, seed)
        res: dict[str, Any] = {"n": len(arr), "n_test": len(te)}
        for kind, feat in CURVE_MODELS:
            def fit(a: PushArrays, kind: str = kind, feat: str = feat) -> Any:
                return fit_model(kind, feat, a, seed=seed)
            res[cfg_name(kind, feat)] = learning_curve(tr, te, fit, seed=seed, repeats=5)
        base = fit_baselines(tr, seed)
        res["baselines"] = {n: score(base[n], te)["rmse"] for n in ("extrapolation", "mean-travel")}
        out[key] = res
        log(f"learning curves {key} ({len(arr)} pushes)")
    return out


def variable_length(path: Path, seed: int) -> dict[str, Any] | None:
    if not path.is_file():
        return None
    arr = stack_pushes(path, min_trials=10)
    tr, te = split_arrays(arr, seed)
    out: dict[str, Any] = {"n": len(arr), "distance_range_m": [float(arr.distance.min()), float(arr.distance.max())],
                           "counts": arr.counts}
    for kind in MODEL_KINDS:
        for use_d in (False, True):
            m = fit_model(kind, "push-frame", tr, seed=seed, uses_distance=use_d)
            out[f"{cfg_name(kind, 'push-frame')}{'+d' if use_d else ''}"] = score(m, te)
    out["extrapolation (uses d)"] = score(ExtrapolationBaseline(), te)
    out["mean-travel (fixed)"] = score(MeanTravelBaseline.fit(tr.start_xy, tr.theta, tr.end_xy), te)
    out["mean-travel (+d)"] = score(MeanTravelBaseline.fit(tr.start_xy, tr.theta, tr.end_xy, tr.distance), te)
    return out


def yaw_accuracy(arr: PushArrays, path: Path) -> dict[str, Any]:
    """Vision yaw vs the simulator's body yaw (``start_pose`` quaternion w, x, y, z) before each push,
    modulo the object's symmetry, after removing the constant offset (circular mean) between them."""
    from lfd.perception.object_orientation import symmetry_of, yaw_resolved

    sym = symmetry_of(str(arr.object[0]))
    if sym == "round" or arr.object_yaw is None:
        return {"symmetry": sym, "n": 0}
    attrs = PushDataset.open(path).trial_attrs()
    true = []
    for i in arr.index:
        w, x, y, z = vector_attr(attrs[int(i)]["start_pose"])[3:7]
        true.append(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))
    k = 1.0 if yaw_resolved(sym) else 2.0  # compare k * yaw: full turn (duck) or modulo pi (brick)
    d = np.exp(1j * k * (arr.object_yaw - np.asarray(true)))
    ok = np.isfinite(d)
    off = np.angle(np.mean(d[ok]))
    err = np.abs(np.angle(d[ok] * np.exp(-1j * off))) / k
    return {"symmetry": sym, "n": int(ok.sum()), "n_nan": int((~ok).sum()), "offset_deg": float(np.degrees(off / k)),
            "median_abs_err_deg": float(np.degrees(np.median(err))),
            "p95_abs_err_deg": float(np.degrees(np.percentile(err, 95))),
            "share_over_90deg": float(np.mean(err > np.pi / 2))}


def full_data(full: dict[str, PushArrays], seed: int, log: Any) -> dict[str, Any]:
    """The main protocol (seed split, 5-fold CV) on all trials of the headline datasets."""
    out: dict[str, Any] = {}
    configs = [("linear", "phi1"), *((k, f) for f in ("push-frame", *YAW_SETS) for k in MODEL_KINDS)]
    for key in HEADLINE:
        if key not in full:
            continue
        arr = full[key]
        tr, te = split_arrays(arr, seed)
        res: dict[str, Any] = {"n": len(arr), "n_train": len(tr), "n_test": len(te)}
        for kind, feat in configs:
            def fit(a: PushArrays, kind: str = kind, feat: str = feat) -> Any:
                return fit_model(kind, feat, a, seed=seed)
            res[cfg_name(kind, feat)] = {"test": score(fit(tr), te), "cv": cross_validate([arr], fit, seed=seed)}
        for name, b in fit_baselines(tr, seed).items():
            if name not in ("extrapolation", "mean-travel"):
                continue
            fitb = baseline_refitter(name, b)
            res[name] = {"test": score(b, te), "cv": cross_validate([arr], fitb, seed=seed)}
        out[key] = res
        log(f"all trials {key} ({len(arr)} pushes)")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=Path("data/pushes"))
    ap.add_argument("--out", type=Path, default=Path("data/experiments/push_models"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--n-trials", type=int, default=50, help="trials per dataset for the main table (first n)")
    ap.add_argument("--skip-curves", action="store_true")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()

    def log(msg: str) -> None:
        print(f"[{time.perf_counter() - t_start:6.0f} s] {msg}", flush=True)

    full = {k: stack_pushes(args.data / k / "pushes.h5", min_trials=10) for k in DATASETS
            if (args.data / k / "pushes.h5").is_file()}
    parts = {k: first_trials(a, args.data / k / "pushes.h5", args.n_trials) for k, a in full.items()}
    main_res = per_dataset(parts, args.seed, log)
    configs = [cfg_name(k, f) for k in MODEL_KINDS for f in FEATURE_SETS]
    baselines = ["random", "no-motion", "extrapolation", "mean-travel"]
    cv_mean = {c: float(np.mean([main_res[d][c]["cv"]["rmse"] for d in parts])) for c in configs}
    declared = min(cv_mean, key=lambda c: cv_mean[c])
    log(f"pre-declared model (lowest mean CV RMSE over {len(parts)} datasets): {declared}")
    yaw_configs = [cfg_name(k, f) for k in MODEL_KINDS for f in YAW_SETS]
    cv_mean.update({c: float(np.mean([main_res[d][c]["cv"]["rmse"] for d in parts])) for c in yaw_configs})
    declared_yaw = min(yaw_configs, key=lambda c: cv_mean[c])
    log(f"pre-declared yaw model (lowest mean CV RMSE over {len(parts)} datasets): {declared_yaw}")
    yaw_acc = {k: yaw_accuracy(a, args.data / k / "pushes.h5") for k, a in full.items()}
    all_trials = full_data(full, args.seed, log)
    uni = universal(parts, args.seed, log)
    lc = {} if args.skip_curves else curves(full, args.seed, log)
    var = variable_length(args.data / "brick_wood_var" / "pushes.h5", args.seed)

    # ------------------------------------------------------------------ tables
    lines = ["### Test RMSE, combined [m] (seeded 80:20 split; 5-fold CV mean +- std in brackets)", "",
             "| model | " + " | ".join(parts) + " |", "|---|" + "---|" * len(parts)]
    for c in [*configs, *yaw_configs, *baselines]:
        cells = []
        for d in parts:
            r = main_res[d][c]
            cells.append(f"{r['test']['rmse']:.4f} ({r['cv']['rmse']:.3f} +- {r['cv']['rmse_std']:.3f})")
        mark = " **(pre-declared)**" if c == declared else (" **(pre-declared yaw)**" if c == declared_yaw else "")
        lines.append(f"| {c}{mark} | " + " | ".join(cells) + " |")
    lines.append("| pushes train / test | " + " | ".join(f"{main_res[d]['n_train']} / {main_res[d]['n_test']}"
                                                      for d in parts) + " |")
    checks: dict[str, Any] = {}
    study_lines = ["", "### The study's tables (test split, RMSE [m]: X / Y / combined)", ""]
    for d in HEADLINE:
        if d not in parts:
            continue
        r = main_res[d]
        best = min(configs, key=lambda c: r[c]["test"]["rmse"])
        best_cv = min(configs, key=lambda c: r[c]["cv"]["rmse"])
        ext, mt = r["extrapolation"]["test"]["rmse"], r["mean-travel"]["test"]["rmse"]
        checks[d] = {
            "best_by_test": best, "best_by_test_rmse": r[best]["test"]["rmse"],
            "best_by_cv": best_cv, "best_by_cv_test_rmse": r[best_cv]["test"]["rmse"],
            "declared": declared, "declared_test_rmse": r[declared]["test"]["rmse"],
            "extrapolation": ext, "mean_travel": mt,
            "reduction_vs_extrapolation": {k: 1 - r[c]["test"]["rmse"] / ext for k, c in
                                           (("best_by_test", best), ("best_by_cv", best_cv), ("declared", declared))},
            "below_mean_travel": {k: r[c]["test"]["rmse"] < mt for k, c in
                                  (("best_by_test", best), ("best_by_cv", best_cv), ("declared", declared))},
            "declared_yaw": declared_yaw, "declared_yaw_test_rmse": r[declared_yaw]["test"]["rmse"],
            "declared_yaw_reduction_vs_extrapolation": 1 - r[declared_yaw]["test"]["rmse"] / ext,
            "declared_yaw_below_mean_travel": r[declared_yaw]["test"]["rmse"] < mt,
        }
        if d in all_trials:
            a = all_trials[d]
            a_ext, a_mt = a["extrapolation"]["test"]["rmse"], a["mean-travel"]["test"]["rmse"]
            checks[d]["all_trials"] = {
                "n": a["n"], "extrapolation": a_ext, "mean_travel": a_mt,
                "declared": declared, "declared_test_rmse": a[declared]["test"]["rmse"] if declared in a else None,
                "declared_yaw_test_rmse": a[declared_yaw]["test"]["rmse"],
                "declared_yaw_reduction_vs_extrapolation": 1 - a[declared_yaw]["test"]["rmse"] / a_ext,
                "declared_yaw_below_mean_travel": a[declared_yaw]["test"]["rmse"] < a_mt}
        study_lines += [f"**{d}** ({r['n_train']} train / {r['n_test']} test pushes)", "",
                        "| | X | Y | combined | beats extrapolation | study (combined) |", "|---|---|---|---|---|---|"]
        s = STUDY_TEST_RMSE[d]
        for label, c, st in (("random", "random", s["random"]), ("linear extrapolation", "extrapolation",
                                                                  s["extrapolation"]),
                             ("mean travel", "mean-travel", None), ("study's model (linear-phi1)", "linear-phi1",
                                                                    s["model"]),
                             (f"pre-declared ({declared})", declared, None), (f"best by CV ({best_cv})", best_cv, None),
                             (f"best on test ({best})", best, None),
                             (f"pre-declared yaw ({declared_yaw})", declared_yaw, None)):
            t = r[c]["test"]
            study_lines.append(f"| {label} | {t['rmse_x']:.4f} | {t['rmse_y']:.4f} | {t['rmse']:.4f} | "
                               f"{t['beats_extrapolation'] * 100:.0f}% | {'' if st is None else f'{st:.4f}'} |")
        study_lines.append("")
    uni_lines = ["### Universal model vs per-dataset models (test RMSE, combined [m], same test pushes)", "",
                 "| model | " + " | ".join(parts) + " | mean ratio universal / per-dataset |",
                 "|---|" + "---|" * (len(parts) + 1)]
    uni_ratio: dict[str, float] = {}
    for c, u in uni.items():
        ratios = [u["test"][d]["rmse"] / main_res[d][c]["test"]["rmse"] for d in parts]
        uni_ratio[c] = float(np.mean(ratios))
        uni_lines.append(f"| {c} universal | " + " | ".join(
            f"{u['test'][d]['rmse']:.4f} (per-dataset {main_res[d][c]['test']['rmse']:.4f})" for d in parts)
            + f" | {uni_ratio[c]:.3f} |")
    calib = ["", "### GP calibration (test residuals within 2 sigma, per axis)", "",
             "| model | " + " | ".join(parts) + " |", "|---|" + "---|" * len(parts)]
    for f in FEATURE_SETS:
        c = cfg_name("gp", f)
        calib.append(f"| {c} | " + " | ".join(f"{main_res[d][c]['test']['within_2sigma'] * 100:.0f}%" for d in parts)
                     + " |")
    lc_lines = []
    if lc:
        lc_lines = ["", "### Learning curves (test RMSE, combined [m], mean of 5 subsets per size)", ""]
        for d, res in lc.items():
            sizes = res[cfg_name(*CURVE_MODELS[0])]["sizes"]
            lc_lines += [f"**{d}** ({res['n']} pushes, {res['n_test']} test)", "",
                         "| model | " + " | ".join(str(s) for s in sizes) + " |", "|---|" + "---|" * len(sizes)]
            for kind, feat in CURVE_MODELS:
                c = res[cfg_name(kind, feat)]
                lc_lines.append(f"| {cfg_name(kind, feat)} | " + " | ".join(f"{v:.4f}" for v in c["rmse"]) + " |")
            lc_lines.append(f"| extrapolation / mean travel | {res['baselines']['extrapolation']:.4f} / "
                            f"{res['baselines']['mean-travel']:.4f} |" + " |" * (len(sizes) - 1))
            lc_lines.append("")
    var_lines = []
    if var:
        lo, hi = var["distance_range_m"]
        var_lines = ["", f"### Variable push length (brick on wood, {var['n']} pushes of "
                     f"{lo * 100:.1f}-{hi * 100:.1f} cm; test RMSE [m])",
                     "", "| model | combined | error / push length |", "|---|---|---|"]
        for k, v in var.items():
            if isinstance(v, dict) and "rmse" in v:
                var_lines.append(f"| {k} | {v['rmse']:.4f} | {v['err_per_push_length']:.2f} |")
    yaw_lines = ["", "### Orientation-aware models: vision yaw accuracy (vs simulator yaw, constant offset removed)",
                 "",
                 "| dataset | symmetry | pushes | NaN | median abs error [deg] | 95 % [deg] | > 90 deg |",
                 "|---|---|---|---|---|---|---|"]
    for k, v in yaw_acc.items():
        if v["n"]:
            yaw_lines.append(f"| {k} | {v['symmetry']} | {v['n']} | {v['n_nan']} | {v['median_abs_err_deg']:.1f} | "
                             f"{v['p95_abs_err_deg']:.1f} | {v['share_over_90deg'] * 100:.0f}% |")
        else:
            yaw_lines.append(f"| {k} | {v['symmetry']} | - | - | - | - | - |")
    for d, a in all_trials.items():
        yaw_lines += ["", f"**{d}, all trials** ({a['n_train']} train / {a['n_test']} test pushes; test RMSE, "
                      "5-fold CV mean +- std [m])", "", "| model | test | CV |", "|---|---|---|"]
        for c, v in a.items():
            if isinstance(v, dict) and "test" in v:
                mark = " (pre-declared yaw)" if c == declared_yaw else (" (pre-declared)" if c == declared else "")
                yaw_lines.append(f"| {c}{mark} | {v['test']['rmse']:.4f} | {v['cv']['rmse']:.4f} +- "
                                 f"{v['cv']['rmse_std']:.4f} |")
    text = "\n".join([*lines, *study_lines, *uni_lines, *calib, *lc_lines, *var_lines, *yaw_lines])
    print(text)
    (args.out / "table.md").write_text(text + "\n")

    # ------------------------------------------------------------------ figures
    for d in HEADLINE:
        if d not in parts:
            continue
        tr, te = split_arrays(parts[d], args.seed)
        kind, feat = declared.split("-", 1)
        m = fit_model(kind, feat, tr, seed=args.seed)
        base = fit_baselines(tr, args.seed)
        preds = {declared: predict_arrays(m, te)[0], "extrapolation": predict_arrays(base["extrapolation"], te)[0],
                 "mean-travel": predict_arrays(base["mean-travel"], te)[0]}
        plot_arrows(args.out / f"arrows_{d}.png", te.start_xy, te.end_true, preds, title=f"{d}: test pushes")
        plot_residuals(args.out / f"residuals_{d}.png", {k: v - te.end_true for k, v in preds.items()},
                       title=f"{d}: test residuals")
    for d, res in lc.items():
        plot_learning_curves(args.out / f"learning_curve_{d}.png",
                             {cfg_name(k, f): res[cfg_name(k, f)] for k, f in CURVE_MODELS}, res["baselines"],
                             title=f"{d}: test RMSE vs training pushes ({res['n']} pushes)")
    _bar(args.out / "test_rmse.png", main_res, list(parts), [declared, "linear-phi1", "extrapolation", "mean-travel"])
    wall = time.perf_counter() - t_start
    write_metrics(args.out / "results.json", {"per_dataset": main_res, "declared": declared, "cv_mean": cv_mean,
                                              "declared_yaw": declared_yaw, "yaw_accuracy": yaw_acc,
                                              "all_trials": all_trials,
                                              "checks": checks, "universal": uni, "universal_ratio": uni_ratio,
                                              "learning_curves": lc, "variable_length": var, "seed": args.seed,
                                              "n_trials": args.n_trials, "wall_s": wall})
    print(f"\nchecks: {checks}\nuniversal/per-dataset ratio: {uni_ratio}\nwall {wall:.0f} s; wrote {args.out}")


def _bar(path: Path, res: dict[str, Any], keys: list[str], models: list[str]) -> None:
    from lfd.viz.push_model_plots import plot_test_rmse_bars

    plot_test_rmse_bars(path, {k: {m: res[k][m]["test"]["rmse"] for m in models} for k in keys}, keys, models)


if __name__ == "__main__":
    main()
