"""What a file lfd wrote is, and which command reads it (``lfd info FILE``).

Each kind is recognised by the tag its writer stores (an HDF5 root attribute, or a JSON document's
``format``), by the same constants the writers use. :func:`describe_file` returns the kind, the schema tag,
the command that writes it and those that read it, the key attributes, and every dataset with its shape and
type (HDF5) or the top-level keys (JSON).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import DataFileError


@dataclass(frozen=True)
class FileKind:
    """A kind of file: ``name``, what writes it and which commands (options) read it."""

    name: str
    written_by: str
    read_by: tuple[str, ...]


@dataclass(frozen=True)
class FileInfo:
    """What :func:`describe_file` found.

    Attributes:
        path: the file. kind: its kind (None: not a file lfd writes). schema: the tag it was recognised by.
        attrs: the key root attributes (or JSON fields), values shortened for display.
        datasets: HDF5 dataset path -> "shape dtype" (at most 40; JSON: key -> type).
    """

    path: Path
    kind: FileKind | None
    schema: str
    attrs: dict[str, str] = field(default_factory=dict)
    datasets: dict[str, str] = field(default_factory=dict)


#: A video any stage writes (recognised by its suffix; its stream is probed by the caller).
VIDEO = FileKind("video (MP4)", "lfd run-ds, lfd build-tower --video, lfd push-to --video",
                 ("a browser or video player",))


def _kinds() -> dict[str, FileKind]:
    """Schema tag -> kind (tags from the writers' own constants)."""
    from lfd.io.calibration_file import FORMAT as CALIBRATION
    from lfd.io.calibration_points import FORMAT as POINTS
    from lfd.io.demos import SCHEMA as DEMOS
    from lfd.io.image_sets import FORMAT as IMAGE_SET
    from lfd.io.push_models import FORMAT as PUSH_MODEL
    from lfd.io.reachability_map import FORMAT as REACHABILITY
    from lfd.learn.dynamical_system import ds_kinds

    kinds = {
        DEMOS: FileKind("demonstrations (or an executed DS run)", "lfd collect demos, lfd run-ds (trajectory.h5)",
                        ("lfd train-seds --demos", "lfd eval-seds --demos", "lfd run-ds --demos")),
        IMAGE_SET: FileKind("wrist-camera image set", "lfd collect images", ("lfd train-pca --images",)),
        PUSH_MODEL: FileKind("push-effect model", "lfd train-push", ("lfd push-to --model",)),
        REACHABILITY: FileKind("push reachability map", "lfd reachability", ("lfd push-to --reachability",)),
        CALIBRATION: FileKind("camera-to-robot calibration", "lfd calibrate",
                              ("lfd build-tower --calibration", "lfd localize --calibration")),
        POINTS: FileKind("calibration point pairs", "lfd collect calibration", ("lfd calibrate --points",)),
        "lfd.pca/1": FileKind("PCA recogniser (eigen-images)", "lfd train-pca",
                              ("lfd build-tower --pca (its folder)",)),
        "lfd-pca-preprocessing": FileKind("PCA recogniser (preprocessing and thresholds)", "lfd train-pca",
                                          ("lfd build-tower --pca (its folder)",)),
        "push-dataset": FileKind("push dataset (index of one file per trial)", "lfd collect pushes",
                                 ("lfd train-push", "lfd collect pushes (resume)")),
        "metrics": FileKind("a run's figures (metrics.json)", "every lfd command", ("lfd demo (headline)",)),
    }
    for tag, cls in ds_kinds().items():
        kinds[tag] = FileKind(f"dynamical-system model ({cls.__name__})", "lfd train-seds",
                              ("lfd run-ds --model", "lfd build-tower --pick-model / --place-model",
                               "lfd eval-seds"))
    return kinds


def _short(value: Any, limit: int = 80) -> str:
    if isinstance(value, bytes):
        value = value.decode(errors="replace")
    text = np.array2string(value, precision=4, threshold=8) if isinstance(value, np.ndarray) else str(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _hdf5(path: Path) -> FileInfo:
    import h5py

    kinds = _kinds()
    with h5py.File(path, "r") as f:
        attrs = dict(f.attrs.items())
        tag = next((str(_short(attrs[k], 200)) for k in ("model", "format", "lfd_schema") if k in attrs), "")
        if not tag and "schema_version" in attrs and "object" in attrs:
            tag = "push-dataset"
        datasets: dict[str, str] = {}

        def visit(name: str, obj: Any) -> None:
            if isinstance(obj, h5py.Dataset) and len(datasets) < 40:
                datasets[name] = f"{obj.shape} {obj.dtype}"

        f.visititems(visit)
    return FileInfo(path, kinds.get(tag), tag, {k: _short(v) for k, v in attrs.items()}, datasets)


def _json(path: Path) -> FileInfo:
    try:
        doc = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise DataFileError(f"{path}: not a readable JSON document ({exc})") from None
    if not isinstance(doc, dict):
        return FileInfo(path, None, "")
    kinds = _kinds()
    tag = str(doc.get("format", "")) or ("metrics" if path.name.endswith("metrics.json") else "")
    fields = {k: _short(v) for k, v in doc.items() if not isinstance(v, dict | list)}
    keys = {k: type(v).__name__ + (f" of {len(v)}" if isinstance(v, dict | list) else "") for k, v in doc.items()}
    return FileInfo(path, kinds.get(tag), tag, fields, keys)


def describe_file(path: str | Path) -> FileInfo:
    """What ``path`` is (see the module docstring).

    Raises:
        DataFileError: missing, a folder, or unreadable as the kind its suffix names (HDF5, JSON).
    """
    import h5py

    p = Path(path)
    if not p.exists():
        raise DataFileError(f"{p}: file not found")
    if p.is_dir():
        raise DataFileError(f"{p} is a folder; give one of the files in it")
    if p.suffix.lower() == ".json":
        return _json(p)
    if h5py.is_hdf5(p):
        try:
            return _hdf5(p)
        except OSError as exc:
            raise DataFileError(f"{p}: an HDF5 file lfd cannot read ({exc})") from None
    return FileInfo(p, None, "")


__all__ = ["VIDEO", "FileInfo", "FileKind", "describe_file"]
