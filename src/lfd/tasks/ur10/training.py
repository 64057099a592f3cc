"""Train and score push-effect models on push datasets (the study's chapter 4 and its evaluation).

Protocol (fixed once): per dataset a seeded 80:20 split (``default_rng(seed).permutation``), plus
5-fold cross-validation over the whole dataset (seeded shuffle). A universal model is split dataset by
dataset with the same permutations, so its test pushes are exactly the per-dataset models' test
pushes. Inputs are vision positions; scores are against the **ground-truth** end position (vision
scores are reported alongside).

Figures of a scored model (:func:`score`): RMSE of X, Y and the combined Euclidean error
``sqrt(mean(dx^2 + dy^2))`` [m] (the study's "combined"), median error, error divided by the push
length (commanded, and travelled), the share of pushes on which the model beats linear extrapolation,
and for a model with a standard deviation the fraction of residuals within 2 sigma (per axis; 95.4 %
if calibrated and Gaussian).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import InvalidInputError, TrainingError
from lfd.io.push_dataset import PushArrays, stack_pushes
from lfd.learn.push_baselines import ExtrapolationBaseline, MeanTravelBaseline, NoMotionBaseline, RandomBaseline
from lfd.learn.push_effect import DISTANCE_RANGE_META, PushEffectModel
from lfd.learn.push_regression import FEATURE_SETS, YAW_SETS, LinearPushModel, PushRegressorBase
from lfd.learn.push_regressors import MODEL_KINDS, SklearnPushModel
from lfd.validation import check_choice

#: What the saved model is fitted to (``TrainPushConfig.fit_on``).
FIT_ON = ("train", "all")
#: Learning-curve training sizes (capped at the training split).
CURVE_SIZES = (10, 20, 40, 80, 160, 320)
#: the study's numbers (test split, combined RMSE [m]) for the comparison tables (docs/ur10/push-models.md)
STUDY_TEST_RMSE = {"brick_wood": {"extrapolation": 0.0947, "model": 0.0522, "random": 0.2936},
                   "duck_rubber": {"extrapolation": 0.0996, "model": 0.0594, "random": 0.3094}}


@dataclass(frozen=True)
class TrainPushConfig:
    """Options of ``lfd train-push`` (validated before any work by :meth:`validate`).

    Attributes:
        datasets: push dataset files (``pushes.h5``); several without ``universal`` = one model each.
        features: feature set, one of :data:`~lfd.learn.push_regression.FEATURE_SETS`.
        model: ``linear``, ``knn``, ``gbr`` or ``gp``.
        universal: one model over all datasets with one-hot object/surface features.
        seed: split, CV and estimator seed.
        test_frac: test share of each dataset (0.2 = the study's 80:20).
        folds: cross-validation folds.
        distance: use the push length as an input: ``"auto"`` (when the training lengths vary by
            more than 1 mm), ``"yes"`` or ``"no"``.
        curve_repeats: random training subsets per learning-curve size.
        pool: the files of one object and surface together make one dataset (one model per object and surface,
            e.g. long pushes, short pushes and nudges); each file is still split 80:20 on its own.
        fit_on: what the saved model is fitted to after scoring: ``train`` (the training split, the scored
            model itself) or ``all`` (every push; the scores are those of the training-split model).
    """

    datasets: tuple[str, ...]
    features: str = "phi1"
    model: str = "linear"
    universal: bool = False
    seed: int = 0
    test_frac: float = 0.2
    folds: int = 5
    distance: str = "auto"
    curve_repeats: int = 5
    pool: bool = False
    fit_on: str = "train"

    def validate(self) -> TrainPushConfig:
        if not self.datasets:
            raise InvalidInputError("give at least one push dataset file (pushes.h5)")
        for p in self.datasets:
            if not Path(p).is_file():
                raise InvalidInputError(f"push dataset not found: {p}")
        if self.features not in FEATURE_SETS:
            raise InvalidInputError(f"--features: {self.features!r} is not one of {', '.join(FEATURE_SETS)}")
        if self.model not in MODEL_KINDS:
            raise InvalidInputError(f"--model: {self.model!r} is not one of {', '.join(MODEL_KINDS)}")
        if not 0.05 <= self.test_frac <= 0.5:
            raise InvalidInputError(f"test_frac: expected 0.05..0.5, got {self.test_frac}")
        if not 2 <= self.folds <= 20:
            raise InvalidInputError(f"folds: expected 2..20, got {self.folds}")
        if self.distance not in ("auto", "yes", "no"):
            raise InvalidInputError(f"--distance: expected auto, yes or no, got {self.distance!r}")
        if self.curve_repeats < 1:
            raise InvalidInputError(f"curve_repeats: expected >= 1, got {self.curve_repeats}")
        check_choice(self.fit_on, FIT_ON, "--fit-on", plural="choices")
        if self.pool and self.universal:
            raise InvalidInputError("--pool and --universal exclude each other (a universal model pools every file)")
        return self


# ---------------------------------------------------------------------------------------------- data
def load_datasets(paths: tuple[str, ...] | list[str], *, min_trials: int = 10) -> list[PushArrays]:
    """:func:`~lfd.io.push_dataset.stack_pushes` of each file (at least ``min_trials`` usable pushes each)."""
    return [stack_pushes(p, min_trials=min_trials) for p in paths]


def dataset_key(arrays: PushArrays) -> str:
    """``<object>_<surface>`` of a single-dataset array set."""
    return f"{arrays.object[0]}_{arrays.surface[0]}" if len(arrays) else "empty"


def split_indices(n: int, seed: int, test_frac: float = 0.2) -> tuple[np.ndarray, np.ndarray]:
    """Seeded train/test row indices: a permutation, the last ``round(test_frac * n)`` rows are the test set."""
    perm = np.random.default_rng(seed).permutation(n)
    n_test = max(1, int(round(test_frac * n)))
    return np.sort(perm[: n - n_test]), np.sort(perm[n - n_test:])


def split_arrays(arrays: PushArrays, seed: int, test_frac: float = 0.2) -> tuple[PushArrays, PushArrays]:
    """Train and test rows of ``arrays`` by :func:`split_indices`."""
    tr_i, te_i = split_indices(len(arrays), seed, test_frac)
    return arrays.subset(tr_i), arrays.subset(te_i)


def fold_indices(n: int, seed: int, folds: int) -> list[np.ndarray]:
    """Seeded k-fold test folds (row indices) of ``n`` rows."""
    perm = np.random.default_rng(seed + 1).permutation(n)
    return [np.sort(f) for f in np.array_split(perm, folds)]


def uses_distance_for(arrays: PushArrays, mode: str) -> bool:
    """Whether a model trained on ``arrays`` takes the push length as an input (see :class:`TrainPushConfig`)."""
    if mode == "yes":
        return True
    if mode == "no":
        return False
    return bool(len(arrays) and np.ptp(arrays.distance) > 1e-3)


# ---------------------------------------------------------------------------------------------- fitting
def fit_model(kind: str, features: str, train: PushArrays, *, seed: int = 0, universal: bool = False,
              uses_distance: bool = False) -> PushRegressorBase:
    """Fit a ``kind`` model on the ``features`` set to ``train`` (vision start -> vision end).

    push-frame-yaw takes ``train.object_yaw``; it is head/tail resolved (cos phi, sin phi) when every
    training object's yaw is (:func:`lfd.perception.object_orientation.yaw_resolved`; never for a universal
    model, which uses the pi-symmetric encoding valid for every object)."""
    from lfd.perception.object_orientation import symmetry_of, yaw_resolved

    cat: dict[str, Any] = {"objects": train.object, "surfaces": train.surface} if universal else {}
    if features in YAW_SETS:
        cat["object_yaw"] = train.yaw_or_nan()
        cat["yaw_resolved"] = (not universal and len(train) > 0
                               and all(yaw_resolved(symmetry_of(o)) for o in set(train.object.tolist())))
    if kind == "linear":
        return LinearPushModel.fit(features, train.start_xy, train.theta, train.end_xy, train.distance,
                                   uses_distance, **cat)
    return SklearnPushModel.fit(kind, features, train.start_xy, train.theta, train.end_xy, train.distance,
                                uses_distance, seed, **cat)


def pushable_region_baseline(seed: int = 0) -> RandomBaseline:
    """The random baseline over the UR-10 cell's pushable region (:mod:`lfd.sim.ur10_scene`)."""
    from lfd.sim import ur10_scene as sc

    return RandomBaseline(tuple(map(float, sc.TABLE_CENTRE)), float(sc.PUSHABLE_RADIUS),  # type: ignore[arg-type]
                          tuple(map(float, sc.ARM_AXIS_XY)), float(sc.MIN_ARM_DISTANCE), seed)  # type: ignore[arg-type]


def fit_baselines(train: PushArrays, seed: int = 0) -> dict[str, PushEffectModel]:
    """The four baselines, the mean travel measured on ``train``."""
    return {"random": pushable_region_baseline(seed), "no-motion": NoMotionBaseline(),
            "extrapolation": ExtrapolationBaseline(),
            "mean-travel": MeanTravelBaseline.fit(train.start_xy, train.theta, train.end_xy, train.distance)}


def predict_arrays(model: PushEffectModel, arrays: PushArrays) -> tuple[np.ndarray, np.ndarray | None]:
    """Predicted end points (N, 2) and std (N, 2) or None for every row (a universal model per row's
    object/surface)."""
    if isinstance(model, PushRegressorBase) and (model.categories is not None or model.features in YAW_SETS):
        yaw = arrays.yaw_or_nan() if model.features in YAW_SETS else None
        o, f = (arrays.object, arrays.surface) if model.categories is not None else (None, None)
        return (model.predict_rows(arrays.start_xy, arrays.theta, arrays.distance, o, f, yaw),
                model.std_rows(arrays.start_xy, arrays.theta, arrays.distance, o, f, yaw))
    pred = np.atleast_2d(model.predict(arrays.start_xy, arrays.theta, arrays.distance))
    std = model.predict_std(arrays.start_xy, arrays.theta, arrays.distance)
    return pred, (None if std is None else np.atleast_2d(std))


# ---------------------------------------------------------------------------------------------- scoring
def score(model: PushEffectModel, arrays: PushArrays) -> dict[str, Any]:
    """The figures of ``model`` on ``arrays`` (see the module docstring); errors against ground truth."""
    pred, std = predict_arrays(model, arrays)
    res = pred - arrays.end_true
    err = np.linalg.norm(res, axis=1)
    ext = ExtrapolationBaseline().predict(arrays.start_xy, arrays.theta, arrays.distance)
    ext_err = np.linalg.norm(np.atleast_2d(ext) - arrays.end_true, axis=1)
    travelled = np.linalg.norm(arrays.end_true - arrays.start_true, axis=1)
    vis_res = pred - arrays.end_xy
    out: dict[str, Any] = {
        "n": len(arrays),
        "rmse_x": float(np.sqrt(np.mean(res[:, 0] ** 2))),
        "rmse_y": float(np.sqrt(np.mean(res[:, 1] ** 2))),
        "rmse": float(np.sqrt(np.mean(err ** 2))),
        "median_err": float(np.median(err)),
        "rmse_vs_vision": float(np.sqrt(np.mean(np.sum(vis_res ** 2, axis=1)))),
        "err_per_push_length": float(np.mean(err / arrays.distance)),
        "err_per_travel": float(np.mean(err / np.maximum(travelled, 1e-3))),
        "beats_extrapolation": float(np.mean(err < ext_err)),
    }
    if std is not None:
        z = np.abs(res) / np.maximum(std, 1e-9)
        out["within_2sigma_x"] = float(np.mean(z[:, 0] <= 2.0))
        out["within_2sigma_y"] = float(np.mean(z[:, 1] <= 2.0))
        out["within_2sigma"] = float(np.mean(z <= 2.0))
        out["std_median"] = float(np.median(std))
    return out


def _per_dataset(arrays: PushArrays) -> dict[str, np.ndarray]:
    keys = np.char.add(np.char.add(arrays.object.astype(str), "_"), arrays.surface.astype(str))
    return {k: np.flatnonzero(keys == k) for k in dict.fromkeys(keys.tolist())}


def split_all(parts: list[PushArrays], seed: int, test_frac: float) -> tuple[PushArrays, PushArrays]:
    """Train and test arrays over several datasets, each split with :func:`split_indices`."""
    splits = [split_arrays(p, seed, test_frac) for p in parts]
    return PushArrays.concat([tr for tr, _ in splits]), PushArrays.concat([te for _, te in splits])


def cross_validate(parts: list[PushArrays], fit: Callable[[PushArrays], PushEffectModel], *, seed: int = 0,
                   folds: int = 5) -> dict[str, Any]:
    """k-fold CV (each dataset folded with :func:`fold_indices`; fold k of all datasets tested together).

    Returns ``rmse`` (mean), ``rmse_std``, ``rmse_folds``, ``rmse_x``, ``rmse_y`` (means over folds), and
    for a model over several datasets ``per_dataset`` {key: mean fold RMSE}.
    """
    fold_sets = [fold_indices(len(p), seed, folds) for p in parts]
    rm: list[float] = []
    rx: list[float] = []
    ry: list[float] = []
    per: dict[str, list[float]] = {}
    for k in range(folds):
        tr, te = [], []
        for p, fs in zip(parts, fold_sets, strict=True):
            mask = np.zeros(len(p), dtype=bool)
            mask[fs[k]] = True
            tr.append(p.subset(~mask))
            te.append(p.subset(mask))
        train, test = PushArrays.concat(tr), PushArrays.concat(te)
        model = fit(train)
        s = score(model, test)
        rm.append(s["rmse"])
        rx.append(s["rmse_x"])
        ry.append(s["rmse_y"])
        if len(parts) > 1:
            for key, rows in _per_dataset(test).items():
                per.setdefault(key, []).append(score(model, test.subset(rows))["rmse"])
    out: dict[str, Any] = {"rmse": float(np.mean(rm)), "rmse_std": float(np.std(rm)), "rmse_folds": rm,
                           "rmse_x": float(np.mean(rx)), "rmse_y": float(np.mean(ry)), "folds": folds}
    if per:
        out["per_dataset"] = {k: float(np.mean(v)) for k, v in per.items()}
    return out


def learning_curve(train: PushArrays, test: PushArrays, fit: Callable[[PushArrays], PushEffectModel], *,
                   seed: int = 0, repeats: int = 5, sizes: tuple[int, ...] = CURVE_SIZES) -> dict[str, Any]:
    """Test RMSE against training-set size: for each size (capped at the training split, which is
    always the last point) ``repeats`` seeded random subsets of the training split, mean and std."""
    n = len(train)
    grid = sorted({s for s in sizes if s < n} | {n})
    rng = np.random.default_rng(seed + 7)
    mean, std = [], []
    for size in grid:
        vals = []
        for _ in range(1 if size == n else repeats):
            rows = np.sort(rng.choice(n, size=size, replace=False))
            try:
                vals.append(score(fit(train.subset(rows)), test)["rmse"])
            except (TrainingError, ValueError):  # too few rows for this learner (e.g. knn, 5 neighbours)
                vals.append(float("nan"))
        mean.append(float(np.nanmean(vals)) if np.any(np.isfinite(vals)) else float("nan"))
        std.append(float(np.nanstd(vals)) if np.any(np.isfinite(vals)) else float("nan"))
    return {"sizes": grid, "rmse": mean, "rmse_std": std}


# ---------------------------------------------------------------------------------------------- one run
@dataclass
class TrainPushResult:
    """One trained model and its figures.

    Attributes:
        key: ``<object>_<surface>`` or ``universal``.
        model: the model trained on the training split.
        train, test: the split's arrays.
        metrics: ``train``/``test`` scores, ``cv``, ``baselines`` {name: {"train", "test", "cv"}},
            ``curve``, ``counts``, ``mean_travel_m``; a universal run adds ``per_dataset`` test scores.
    """

    key: str
    model: PushRegressorBase
    train: PushArrays
    test: PushArrays
    metrics: dict[str, Any] = field(default_factory=dict)
    saved_model: PushRegressorBase | None = None
    saved_rows: PushArrays | None = None
    datasets: tuple[str, ...] = ()

    @property
    def final(self) -> tuple[PushRegressorBase, PushArrays]:
        """The model written to ``model.h5`` and the pushes it was fitted to (the training split by default)."""
        if self.saved_model is None or self.saved_rows is None:
            return self.model, self.train
        return self.saved_model, self.saved_rows


def dataset_groups(parts: list[PushArrays], *, universal: bool = False, pool: bool = False
                   ) -> list[tuple[str, list[PushArrays]]]:
    """The model runs of a :func:`train_push`: ``(key, datasets)`` per model, in the order of the files."""
    if universal:
        return [("universal", parts)]
    if not pool:
        return [(dataset_key(p), [p]) for p in parts]
    groups: dict[str, list[PushArrays]] = {}
    for p in parts:
        groups.setdefault(dataset_key(p), []).append(p)
    return list(groups.items())


def train_push(config: TrainPushConfig, *, progress: Callable[[str], None] | None = None) -> list[TrainPushResult]:
    """``lfd train-push``: one model per dataset (or one universal model), scored with baselines, CV and
    a learning curve. Nothing is written here (see :func:`write_outputs`)."""
    config = config.validate()
    parts = load_datasets(config.datasets)
    results = []
    for key, group in dataset_groups(parts, universal=config.universal, pool=config.pool):
        if progress:
            progress(key)
        train, test = split_all(group, config.seed, config.test_frac)
        use_d = uses_distance_for(PushArrays.concat(group), config.distance)

        def fit(a: PushArrays, use_d: bool = use_d) -> PushRegressorBase:
            return fit_model(config.model, config.features, a, seed=config.seed, universal=config.universal,
                             uses_distance=use_d)

        model = fit(train)
        m: dict[str, Any] = {"train": score(model, train), "test": score(model, test),
                             "cv": cross_validate(group, fit, seed=config.seed, folds=config.folds),
                             "counts": PushArrays.concat(group).counts, "mean_travel_m": model.mean_travel,
                             "uses_distance": use_d, "model": model.name}
        base: dict[str, Any] = {}
        for sub_key, subs in ([(key, group)] if config.pool else [(dataset_key(p), [p]) for p in group]):
            tr, te = split_all(subs, config.seed, config.test_frac)
            for name, b in fit_baselines(tr, config.seed).items():
                entry = {"train": score(b, tr), "test": score(b, te)}
                if name == "mean-travel":
                    entry["cv"] = cross_validate(subs, lambda a: MeanTravelBaseline.fit(
                        a.start_xy, a.theta, a.end_xy, a.distance), seed=config.seed, folds=config.folds)
                else:
                    entry["cv"] = cross_validate(subs, lambda a, b=b: b, seed=config.seed, folds=config.folds)  # type: ignore[misc]
                base.setdefault(sub_key, {})[name] = entry
        m["baselines"] = base
        if config.universal:
            m["per_dataset"] = {k: score(model, test.subset(rows)) for k, rows in _per_dataset(test).items()}
        m["curve"] = learning_curve(train, test, fit, seed=config.seed, repeats=config.curve_repeats)
        m["fit_on"] = config.fit_on
        result = TrainPushResult(key, model, train, test, m)
        if config.pool:
            result.datasets = tuple(f for f, p in zip(config.datasets, parts, strict=True) if dataset_key(p) == key)
        if config.fit_on == "all":
            result.saved_rows = PushArrays.concat(group)
            result.saved_model = fit(result.saved_rows)
        results.append(result)
    return results


def write_outputs(results: list[TrainPushResult], config: TrainPushConfig, out: Path) -> dict[str, Any]:
    """Model files, figures and ``metrics.json`` of a :func:`train_push` run under ``out``
    (``<key>/model.h5``, ``<key>/arrows.png``, ``<key>/learning_curve.png``, ``<key>/residuals.png``, and each
    model's own figures in ``<key>/metrics.json``)."""
    from lfd.io.metrics import write_metrics
    from lfd.io.push_models import save_push_model
    from lfd.viz.push_model_plots import plot_arrows, plot_learning_curves, plot_residuals

    summary: dict[str, Any] = {"config": {k: (list(v) if isinstance(v, tuple) else v)
                                          for k, v in config.__dict__.items()}, "runs": {}}
    for r in results:
        d = out / r.key
        d.mkdir(parents=True, exist_ok=True)
        saved, rows = r.final
        meta = {"datasets": list(r.datasets or config.datasets), "counts": r.metrics["counts"], "n_train": len(rows),
                DISTANCE_RANGE_META: [float(rows.distance.min()), float(rows.distance.max())]}
        model_path = save_push_model(d / "model.h5", saved, seed=config.seed, meta=meta)
        pred, _ = predict_arrays(r.model, r.test)
        ext = np.atleast_2d(ExtrapolationBaseline().predict(r.test.start_xy, r.test.theta, r.test.distance))
        plot_arrows(d / "arrows.png", r.test.start_xy, r.test.end_true, {r.model.name: pred, "extrapolation": ext},
                    title=f"{r.key}: test pushes (start -> end)")
        ext_rmse = {k: v["extrapolation"]["test"]["rmse"] for k, v in r.metrics["baselines"].items()}
        mt_rmse = {k: v["mean-travel"]["test"]["rmse"] for k, v in r.metrics["baselines"].items()}
        lines = {"extrapolation": float(np.mean(list(ext_rmse.values()))),
                 "mean-travel": float(np.mean(list(mt_rmse.values())))}
        plot_learning_curves(d / "learning_curve.png", {r.model.name: r.metrics["curve"]}, lines,
                             title=f"{r.key}: test RMSE vs training pushes")
        plot_residuals(d / "residuals.png", {r.model.name: pred - r.test.end_true,
                                             "extrapolation": ext - r.test.end_true}, title=f"{r.key}: test residuals")
        summary["runs"][r.key] = {**r.metrics, "model_file": str(model_path),
                                  "figures": [str(d / f) for f in ("arrows.png", "learning_curve.png",
                                                                    "residuals.png")]}
        # beside its model too: a later run into the same folder (another object) keeps this model's figures
        write_metrics(d / "metrics.json", {"config": summary["config"], **summary["runs"][r.key]})
    write_metrics(out / "metrics.json", summary)
    return summary


__all__ = [
    "CURVE_SIZES",
    "STUDY_TEST_RMSE",
    "TrainPushConfig",
    "TrainPushResult",
    "FIT_ON",
    "cross_validate",
    "dataset_groups",
    "dataset_key",
    "fit_baselines",
    "fit_model",
    "fold_indices",
    "learning_curve",
    "load_datasets",
    "predict_arrays",
    "pushable_region_baseline",
    "score",
    "split_all",
    "split_arrays",
    "split_indices",
    "train_push",
    "uses_distance_for",
    "write_outputs",
]
