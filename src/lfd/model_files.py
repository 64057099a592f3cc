"""HDF5 files of learned models: named datasets plus scalar/array attributes at the root.

The learners in :mod:`lfd.learn` (GMM, SEDS, LPV-DS, PCA) save and load through these two functions (a top-level
module: below both :mod:`lfd.learn` and :mod:`lfd.io`), so every
model file is readable with plain ``h5py`` (``docs/reference/file-formats.md`` gives the layout of each model).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import DataFileError


def write_model_h5(path: str | Path, datasets: Mapping[str, Any], attrs: Mapping[str, Any]) -> Path:
    """Write ``datasets`` (arrays) and root ``attrs`` (str, numbers, arrays; None skipped) to ``path``."""
    import h5py

    from lfd.atomic import atomic_write

    path = Path(path)
    with atomic_write(path) as tmp, h5py.File(tmp, "w") as f:  # a kill never leaves half a model
        for name, value in datasets.items():
            arr = np.asarray(value)
            if arr.dtype.kind in "UO":
                f.create_dataset(name, data=np.asarray(arr, dtype=h5py.string_dtype()))
            else:
                f.create_dataset(name, data=arr)
        for name, value in attrs.items():
            if value is None:
                continue
            f.attrs[name] = value
    return path


def read_model_h5(path: str | Path, required: Iterable[str]) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read every dataset and root attribute of ``path``.

    Raises:
        DataFileError: the file is missing, not HDF5, or lacks one of the ``required`` datasets.
    """
    import h5py

    path = Path(path)
    if not path.is_file():
        raise DataFileError(f"{path}: model file not found")
    try:
        with h5py.File(path, "r") as f:
            data: dict[str, np.ndarray] = {}
            for name, obj in f.items():
                if isinstance(obj, h5py.Dataset):
                    arr = obj[()]
                    if isinstance(arr, np.ndarray) and arr.dtype.kind == "O":
                        arr = np.array([a.decode() if isinstance(a, bytes) else a for a in arr.ravel()])
                    data[name] = np.asarray(arr)
            attrs = {k: _plain(v) for k, v in f.attrs.items()}
    except OSError as exc:
        raise DataFileError(f"{path}: not a readable HDF5 file ({exc})") from None
    missing = [r for r in required if r not in data]
    if missing:
        raise DataFileError(f"{path}: missing dataset(s) {missing}; found {sorted(data)}")
    return data, attrs


def _plain(value: Any) -> Any:
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    return value


__all__ = ["read_model_h5", "write_model_h5"]
