"""Where lfd finds its MJCF assets and writes its outputs."""

from __future__ import annotations

import os
from pathlib import Path

from lfd.errors import SceneError

_PACKAGE_DIR = Path(__file__).resolve().parent


def assets_dir() -> Path:
    """The folder holding the MJCF scenes (``assets/mjcf``).

    Looked up in order: ``$LFD_ASSETS``, the repository checkout (editable install), the copy
    packaged inside the wheel.
    """
    candidates = []
    if env := os.environ.get("LFD_ASSETS"):
        candidates.append(Path(env))
    candidates.append(_PACKAGE_DIR.parents[1] / "assets" / "mjcf")
    candidates.append(_PACKAGE_DIR / "_assets" / "mjcf")
    for path in candidates:
        if path.is_dir():
            return path
    raise SceneError(f"MJCF assets not found; looked in {[str(p) for p in candidates]}. Set LFD_ASSETS.")


def default_data_dir() -> Path:
    """Default output folder: ``$LFD_DATA`` or ``./data`` in the current working directory."""
    return Path(os.environ.get("LFD_DATA", "data"))
