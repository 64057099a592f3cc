"""Small JSON documents tagged with a ``format`` field (calibration files, calibration points)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from lfd.errors import DataFileError


def load_json_document(path: str | Path, fmt: str, kind: str, produced_by: str) -> dict[str, Any]:
    """Read a JSON object whose ``"format"`` is ``fmt``.

    Raises :class:`DataFileError` naming the problem: missing (with the command ``produced_by`` that
    writes it), not JSON, or not a ``kind`` file.
    """
    path = Path(path)
    if not path.is_file():
        raise DataFileError(f"{kind} not found: {path} (run `{produced_by}` first)")
    try:
        doc = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise DataFileError(f"{kind} {path} is not valid JSON: {exc}") from exc
    if not isinstance(doc, dict) or doc.get("format") != fmt:
        raise DataFileError(f"{path} is not an lfd {kind} (expected \"format\": \"{fmt}\")")
    return doc


def json_format(path: str | Path) -> str | None:
    """The ``"format"`` tag of an existing JSON document (``None``: missing file; ``""``: not an lfd JSON)."""
    p = Path(path)
    if not p.is_file():
        return None
    try:
        doc = json.loads(p.read_text())
    except (OSError, UnicodeDecodeError, ValueError):
        return ""
    return str(doc.get("format", "")) if isinstance(doc, dict) else ""


__all__ = ["json_format", "load_json_document"]
