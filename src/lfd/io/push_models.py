"""Push-effect model files (``lfd.push_model/1``): one HDF5 file per model, readable with plain h5py.

Layout::

    /  attrs  format         "lfd.push_model/1"
              kind           "linear" | "knn" | "gbr" | "gp" | "no-motion" | "extrapolation" | "mean-travel"
              name           label in tables ("linear-phi1", "gp-push-frame-universal", ...)
              features       "phi0" | "phi1" | "phi2" | "phi3" | "push-frame" | "push-frame-yaw" ("" for baselines)
              yaw_resolved   bool (push-frame-yaw): the cos phi, sin phi columns are present (head/tail yaw)
              target         "world" (Xf, Yf) | "push-frame" (along, side) | ""
              uses_distance  bool: the push length [m] is an input
              mean_travel_m  mean displacement along the push of the training pushes [m]
              per_metre, reference_distance_m   mean-travel baseline fitted on several push lengths
              universal      bool; categories: JSON {"objects": [...], "surfaces": [...], "pairs": [[o, s], ...]}
              seed, lfd_version, meta (JSON: training files, counts, ...)
    /feature_names  (D,) str    the design-matrix columns (incl. one-hot columns of a universal model)
    /coef           (D, 2) f8   linear models: targets = design @ coef
    /estimator_skops (B,) u1    scikit-learn models: a skops archive (zip) of the two fitted estimators,
                                 loaded with an explicit list of trusted scikit-learn types (never pickle)

:func:`load_push_model` returns a :class:`~lfd.learn.push_effect.PushEffectModel`; a universal model is
returned unbound unless ``object_name``/``surface`` are given (then ``.bind`` is applied).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

import lfd
from lfd.errors import DataFileError, InvalidInputError
from lfd.io.models import read_model_h5, write_model_h5
from lfd.learn.push_baselines import ExtrapolationBaseline, MeanTravelBaseline, NoMotionBaseline
from lfd.learn.push_effect import DEFAULT_PUSH_DISTANCE, PushEffectModel
from lfd.learn.push_regression import PUSH_FRAME_SETS, Categories, LinearPushModel, feature_names
from lfd.learn.push_regressors import SKLEARN_KINDS, SklearnPushModel

FORMAT = "lfd.push_model/1"

#: scikit-learn/numpy types a push-model skops archive may contain (anything else is refused on load).
TRUSTED_SKOPS_TYPES = (
    "sklearn.gaussian_process.kernels.ConstantKernel",
    "sklearn.gaussian_process.kernels.Product",
    "sklearn.gaussian_process.kernels.RBF",
    "sklearn.gaussian_process.kernels.Sum",
    "sklearn.gaussian_process.kernels.WhiteKernel",
    "sklearn.metrics._dist_metrics.EuclideanDistance64",
    "sklearn.neighbors._kd_tree.KDTree",
    "sklearn.neighbors._ball_tree.BallTree",
    "sklearn.tree._tree.Tree",
    "sklearn._loss.loss.HalfSquaredError",
    "sklearn.ensemble._gb.GradientBoostingRegressor",
    "sklearn.ensemble._gb_losses.LeastSquaresError",
)


def _categories_json(c: Categories | None) -> str:
    if c is None:
        return ""
    return json.dumps({"objects": list(c.objects), "surfaces": list(c.surfaces),
                       "pairs": [list(p) for p in c.pairs]})


def _categories(text: str) -> Categories | None:
    if not text:
        return None
    d = json.loads(text)
    return Categories(tuple(d["objects"]), tuple(d["surfaces"]), tuple((str(a), str(b)) for a, b in d["pairs"]))


def save_push_model(path: str | Path, model: Any, *, seed: int = 0, meta: dict[str, Any] | None = None) -> Path:
    """Write ``model`` (a linear or scikit-learn push model, or the no-motion / extrapolation /
    mean-travel baseline) to ``path`` in the layout of the module docstring.

    Raises:
        InvalidInputError: a model this format cannot hold (e.g. the random baseline).
    """
    attrs: dict[str, Any] = {"format": FORMAT, "name": model.name, "uses_distance": bool(model.uses_distance),
                             "seed": int(seed), "lfd_version": lfd.__version__, "meta": json.dumps(meta or {}),
                             "features": "", "target": "", "universal": False, "categories": "",
                             "mean_travel_m": float(getattr(model, "mean_travel", DEFAULT_PUSH_DISTANCE))}
    datasets: dict[str, Any] = {}
    if isinstance(model, LinearPushModel | SklearnPushModel):
        cats = model.categories
        attrs.update(kind="linear" if isinstance(model, LinearPushModel) else model.kind,
                     features=model.features,
                     target="push-frame" if model.features in PUSH_FRAME_SETS else "world",
                     universal=cats is not None, categories=_categories_json(cats),
                     yaw_resolved=bool(model.yaw_resolved))
        names = feature_names(model.features, model.uses_distance, model.yaw_resolved)
        if isinstance(model, SklearnPushModel):
            names = names[1:]
        datasets["feature_names"] = np.array(names + (cats.names() if cats else []), dtype=object)
        if isinstance(model, LinearPushModel):
            datasets["coef"] = np.asarray(model.coef, dtype=float)
        else:
            import zipfile

            import skops.io as sio

            blob = sio.dumps(list(model.estimators), compression=zipfile.ZIP_DEFLATED)
            datasets["estimator_skops"] = np.frombuffer(blob, dtype=np.uint8)
    elif isinstance(model, MeanTravelBaseline):
        attrs.update(kind="mean-travel", mean_travel_m=float(model.mean_travel),
                     reference_distance_m=float(model.reference_distance))
        if model.per_metre is not None:
            attrs["per_metre"] = float(model.per_metre)
    elif isinstance(model, ExtrapolationBaseline):
        attrs["kind"] = "extrapolation"
    elif isinstance(model, NoMotionBaseline):
        attrs["kind"] = "no-motion"
    else:
        raise InvalidInputError(f"cannot save push model {getattr(model, 'name', model)!r}: only linear, "
                                f"{', '.join(SKLEARN_KINDS)}, no-motion, extrapolation and mean-travel models")
    return write_model_h5(path, datasets, attrs)


def load_push_model(path: str | Path, *, object_name: str | None = None,
                    surface: str | None = None) -> PushEffectModel:
    """Read a model file written by :func:`save_push_model` (``lfd train-push``).

    Args:
        path: the ``.h5`` model file.
        object_name, surface: for a universal model, the object and surface to predict for
            (both or neither; ignored with a warning-free no-op for a per-dataset model).

    Raises:
        DataFileError: missing/corrupt file, not a push model, or an archive with untrusted types.
    """
    data, attrs = read_model_h5(path, required=())
    if attrs.get("format") != FORMAT:
        raise DataFileError(f"{path}: not a push-model file (format {attrs.get('format')!r}, expected {FORMAT!r})")
    kind = str(attrs.get("kind", ""))
    travel = float(attrs.get("mean_travel_m", DEFAULT_PUSH_DISTANCE))
    uses_d = bool(attrs.get("uses_distance", False))
    name = str(attrs.get("name", ""))
    model: Any
    if kind == "no-motion":
        return NoMotionBaseline()
    if kind == "extrapolation":
        return ExtrapolationBaseline()
    if kind == "mean-travel":
        per = attrs.get("per_metre")
        return MeanTravelBaseline(travel, None if per is None else float(per),
                                  float(attrs.get("reference_distance_m", DEFAULT_PUSH_DISTANCE)))
    cats = _categories(str(attrs.get("categories", "")))
    features = str(attrs.get("features", ""))
    yaw_res = bool(attrs.get("yaw_resolved", False))
    if kind == "linear":
        if "coef" not in data:
            raise DataFileError(f"{path}: linear push model without a 'coef' dataset")
        model = LinearPushModel(features, np.asarray(data["coef"], dtype=float), uses_d, travel, cats, name=name,
                                yaw_resolved=yaw_res)
    elif kind in SKLEARN_KINDS:
        if "estimator_skops" not in data:
            raise DataFileError(f"{path}: {kind} push model without an 'estimator_skops' dataset")
        import skops.io as sio

        blob = np.asarray(data["estimator_skops"], dtype=np.uint8).tobytes()
        try:
            untrusted = sio.get_untrusted_types(data=blob)
        except Exception as exc:  # a damaged archive: zip/JSON errors of several kinds
            raise DataFileError(f"{path}: damaged scikit-learn archive ({exc})") from None
        bad = [t for t in untrusted if t not in TRUSTED_SKOPS_TYPES]
        if bad:
            raise DataFileError(f"{path}: the scikit-learn archive holds types lfd does not trust: {bad}")
        estimators = list(sio.loads(blob, trusted=list(untrusted)))
        model = SklearnPushModel(kind, features, estimators, uses_d, travel, cats, seed=int(attrs.get("seed", 0)),
                                 name=name, yaw_resolved=yaw_res)
    else:
        raise DataFileError(f"{path}: unknown push-model kind {kind!r}")
    model.extra = json.loads(str(attrs.get("meta", "{}")) or "{}")
    if (object_name is None) != (surface is None):
        raise InvalidInputError("load_push_model: give both object_name and surface, or neither")
    if object_name is not None and surface is not None and cats is not None:
        model = model.bind(object_name, surface)
    return model  # type: ignore[no-any-return]


__all__ = ["FORMAT", "TRUSTED_SKOPS_TYPES", "load_push_model", "save_push_model"]
