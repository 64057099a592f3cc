"""``metrics.json``: the figures a command printed, written next to its outputs."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np


def _plain(value: Any) -> Any:
    """Convert numpy scalars/arrays to JSON types; NaN/inf become ``None``."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value


def write_metrics(path: str | Path, metrics: dict[str, Any]) -> Path:
    """Write ``metrics`` as pretty JSON to ``path`` (a file, or a folder to put ``metrics.json`` in)."""
    path = Path(path)
    if path.suffix != ".json":
        path = path / "metrics.json"
    from lfd.atomic import atomic_write

    with atomic_write(path) as tmp:  # a kill leaves the old figures or the new ones, never half a file
        tmp.write_text(json.dumps(_plain(metrics), indent=2, sort_keys=True) + "\n")
    return path


def read_metrics(path: str | Path) -> dict[str, Any]:
    """Read a ``metrics.json`` (file or folder).

    Raises:
        DataFileError: missing, unreadable, not JSON, or not a JSON object.
    """
    from lfd.errors import DataFileError

    path = Path(path)
    if path.is_dir():
        path = path / "metrics.json"
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise DataFileError(f"{path}: cannot read the metrics file ({exc})") from None
    except ValueError as exc:
        raise DataFileError(f"{path}: not valid JSON ({exc}); move it away to let the command rewrite it") from None
    if not isinstance(data, dict):
        raise DataFileError(f"{path}: expected a JSON object of figures, got {type(data).__name__}")
    return data


__all__ = [
    "read_metrics",
    "write_metrics",
]
