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
    /resid_std, /xtx_pinv (2,), (D, D) f8   linear models with their predictive spread (optional):
                                 std = resid_std * sqrt(1 + x^T xtx_pinv x) per target
    /estimator_skops (B,) u1    scikit-learn models: a skops archive (zip) of the two fitted estimators,
                                 loaded with an explicit list of trusted scikit-learn types (never pickle)

:func:`load_push_model` returns a :class:`~lfd.learn.push_effect.PushEffectModel`; a universal model is
returned unbound unless ``object_name``/``surface`` are given (then ``.bind`` is applied).

Every model kind is written and read by one :class:`PushModelCodec` subclass in a registry
(:func:`register_push_model`): saving finds the codec by the model's class, loading by the file's
``kind`` tag. A new model kind is a new codec, not a new branch.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, ClassVar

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


class PushModelCodec:
    """How one family of push models is written to and read from a model file.

    ``model_type``: the class it saves; ``kinds``: the ``kind`` tags it reads (the first one is
    written unless :meth:`kind_of` says otherwise). :meth:`to_arrays` gives the attributes to add to
    the common ones (in the order written) and the datasets; :meth:`from_file` rebuilds the model.
    """

    model_type: ClassVar[type]
    kinds: ClassVar[tuple[str, ...]]

    @classmethod
    def kind_of(cls, model: Any) -> str:
        return cls.kinds[0]

    @classmethod
    def to_arrays(cls, model: Any) -> tuple[dict[str, Any], dict[str, Any]]:
        return {"kind": cls.kind_of(model)}, {}

    @classmethod
    def from_file(cls, kind: str, data: dict[str, Any], attrs: dict[str, Any], path: str | Path, *,
                  object_name: str | None, surface: str | None) -> PushEffectModel:
        raise NotImplementedError


_BY_TYPE: dict[type, type[PushModelCodec]] = {}
_BY_KIND: dict[str, type[PushModelCodec]] = {}


def register_push_model(codec: type[PushModelCodec]) -> type[PushModelCodec]:
    """Add ``codec`` to the registry (usable as a class decorator)."""
    _BY_TYPE[codec.model_type] = codec
    for kind in codec.kinds:
        _BY_KIND[kind] = codec
    return codec


def push_model_kinds() -> tuple[str, ...]:
    """Every ``kind`` tag a model file may carry, in registration order."""
    return tuple(_BY_KIND)


class _RegressorCodec(PushModelCodec):
    """Shared by the regression models: feature set, target frame, categories; metadata and binding."""

    @classmethod
    def to_arrays(cls, model: Any) -> tuple[dict[str, Any], dict[str, Any]]:
        cats = model.categories
        attrs = {"kind": cls.kind_of(model), "features": model.features,
                 "target": "push-frame" if model.features in PUSH_FRAME_SETS else "world",
                 "universal": cats is not None, "categories": _categories_json(cats),
                 "yaw_resolved": bool(model.yaw_resolved)}
        names = cls.feature_columns(feature_names(model.features, model.uses_distance, model.yaw_resolved))
        return attrs, {"feature_names": np.array(names + (cats.names() if cats else []), dtype=object)}

    @classmethod
    def feature_columns(cls, names: list[str]) -> list[str]:
        return names

    @classmethod
    def finish(cls, model: Any, attrs: dict[str, Any], object_name: str | None,
               surface: str | None) -> PushEffectModel:
        """The stored metadata, and the binding of a universal model to ``object_name`` on ``surface``."""
        model.extra = json.loads(str(attrs.get("meta", "{}")) or "{}")
        if (object_name is None) != (surface is None):
            raise InvalidInputError("load_push_model: give both object_name and surface, or neither")
        if object_name is not None and surface is not None and model.categories is not None:
            model = model.bind(object_name, surface)
        return model  # type: ignore[no-any-return]


@register_push_model
class _LinearCodec(_RegressorCodec):
    model_type = LinearPushModel
    kinds = ("linear",)

    @classmethod
    def to_arrays(cls, model: Any) -> tuple[dict[str, Any], dict[str, Any]]:
        attrs, data = super().to_arrays(model)
        data["coef"] = np.asarray(model.coef, dtype=float)
        if model.resid_std is not None and model.xtx_pinv is not None:  # the predictive spread
            data["resid_std"] = np.asarray(model.resid_std, dtype=float)
            data["xtx_pinv"] = np.asarray(model.xtx_pinv, dtype=float)
        return attrs, data

    @classmethod
    def from_file(cls, kind: str, data: dict[str, Any], attrs: dict[str, Any], path: str | Path, *,
                  object_name: str | None, surface: str | None) -> PushEffectModel:
        if "coef" not in data:
            raise DataFileError(f"{path}: linear push model without a 'coef' dataset")
        model = LinearPushModel(str(attrs.get("features", "")), np.asarray(data["coef"], dtype=float),
                                bool(attrs.get("uses_distance", False)), _travel(attrs),
                                _categories(str(attrs.get("categories", ""))), name=str(attrs.get("name", "")),
                                yaw_resolved=bool(attrs.get("yaw_resolved", False)))
        if "resid_std" in data and "xtx_pinv" in data:  # older files have no spread (predict_std: None)
            model.resid_std = np.asarray(data["resid_std"], dtype=float)
            model.xtx_pinv = np.asarray(data["xtx_pinv"], dtype=float)
        return cls.finish(model, attrs, object_name, surface)


@register_push_model
class _SklearnCodec(_RegressorCodec):
    """The scikit-learn models: the two fitted estimators in a skops archive (never pickle)."""

    model_type = SklearnPushModel
    kinds = SKLEARN_KINDS

    @classmethod
    def kind_of(cls, model: Any) -> str:
        return str(model.kind)

    @classmethod
    def feature_columns(cls, names: list[str]) -> list[str]:
        return names[1:]

    @classmethod
    def to_arrays(cls, model: Any) -> tuple[dict[str, Any], dict[str, Any]]:
        import zipfile

        import skops.io as sio

        attrs, data = super().to_arrays(model)
        blob = sio.dumps(list(model.estimators), compression=zipfile.ZIP_DEFLATED)
        data["estimator_skops"] = np.frombuffer(blob, dtype=np.uint8)
        return attrs, data

    @classmethod
    def from_file(cls, kind: str, data: dict[str, Any], attrs: dict[str, Any], path: str | Path, *,
                  object_name: str | None, surface: str | None) -> PushEffectModel:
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
        model = SklearnPushModel(kind, str(attrs.get("features", "")), estimators,
                                 bool(attrs.get("uses_distance", False)), _travel(attrs),
                                 _categories(str(attrs.get("categories", ""))), seed=int(attrs.get("seed", 0)),
                                 name=str(attrs.get("name", "")), yaw_resolved=bool(attrs.get("yaw_resolved", False)))
        return cls.finish(model, attrs, object_name, surface)


@register_push_model
class _NoMotionCodec(PushModelCodec):
    model_type = NoMotionBaseline
    kinds = ("no-motion",)

    @classmethod
    def from_file(cls, kind: str, data: dict[str, Any], attrs: dict[str, Any], path: str | Path, *,
                  object_name: str | None, surface: str | None) -> PushEffectModel:
        return NoMotionBaseline()


@register_push_model
class _ExtrapolationCodec(PushModelCodec):
    model_type = ExtrapolationBaseline
    kinds = ("extrapolation",)

    @classmethod
    def from_file(cls, kind: str, data: dict[str, Any], attrs: dict[str, Any], path: str | Path, *,
                  object_name: str | None, surface: str | None) -> PushEffectModel:
        return ExtrapolationBaseline()


@register_push_model
class _MeanTravelCodec(PushModelCodec):
    model_type = MeanTravelBaseline
    kinds = ("mean-travel",)

    @classmethod
    def to_arrays(cls, model: Any) -> tuple[dict[str, Any], dict[str, Any]]:
        attrs: dict[str, Any] = {"kind": "mean-travel", "mean_travel_m": float(model.mean_travel),
                                 "reference_distance_m": float(model.reference_distance)}
        if model.per_metre is not None:
            attrs["per_metre"] = float(model.per_metre)
        return attrs, {}

    @classmethod
    def from_file(cls, kind: str, data: dict[str, Any], attrs: dict[str, Any], path: str | Path, *,
                  object_name: str | None, surface: str | None) -> PushEffectModel:
        per = attrs.get("per_metre")
        return MeanTravelBaseline(_travel(attrs), None if per is None else float(per),
                                  float(attrs.get("reference_distance_m", DEFAULT_PUSH_DISTANCE)))


def _travel(attrs: dict[str, Any]) -> float:
    return float(attrs.get("mean_travel_m", DEFAULT_PUSH_DISTANCE))


def save_push_model(path: str | Path, model: Any, *, seed: int = 0, meta: dict[str, Any] | None = None) -> Path:
    """Write ``model`` (any kind with a registered codec: linear or scikit-learn push models, the
    no-motion / extrapolation / mean-travel baselines) to ``path`` in the layout of the module docstring.

    Raises:
        InvalidInputError: a model this format cannot hold (e.g. the random baseline).
    """
    codec = next((_BY_TYPE[k] for k in type(model).__mro__ if k in _BY_TYPE), None)
    if codec is None:
        kinds = push_model_kinds()
        raise InvalidInputError(f"cannot save push model {getattr(model, 'name', model)!r}: only "
                                f"{', '.join(kinds[:-1])} and {kinds[-1]} models")
    attrs: dict[str, Any] = {"format": FORMAT, "name": model.name, "uses_distance": bool(model.uses_distance),
                             "seed": int(seed), "lfd_version": lfd.__version__, "meta": json.dumps(meta or {}),
                             "features": "", "target": "", "universal": False, "categories": "",
                             "mean_travel_m": float(getattr(model, "mean_travel", DEFAULT_PUSH_DISTANCE))}
    extra, datasets = codec.to_arrays(model)
    attrs.update(extra)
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
    codec = _BY_KIND.get(kind)
    if codec is None:
        raise DataFileError(f"{path}: unknown push-model kind {kind!r}; expected one of {sorted(_BY_KIND)}")
    return codec.from_file(kind, data, attrs, path, object_name=object_name, surface=surface)


__all__ = [
    "FORMAT",
    "TRUSTED_SKOPS_TYPES",
    "PushModelCodec",
    "load_push_model",
    "push_model_kinds",
    "register_push_model",
    "save_push_model",
]
