"""Where the tests find the LASA handwriting data (``../shared/lasa`` beside the repository).

Looked up in order: ``$LFD_LASA``, ``<repo>/../shared/lasa``, ``/work/shared/lasa``. With
``LFD_REQUIRE_LASA=1`` (set by ``.ci/run``) a missing folder stops the test run at collection with a
clear error instead of silently skipping the LASA tests.
"""

from __future__ import annotations

import os
from pathlib import Path

_REPO = Path(__file__).resolve().parents[1]
_CANDIDATES = [os.environ.get("LFD_LASA") or "", str(_REPO.parent / "shared" / "lasa"), "/work/shared/lasa"]


def lasa_dir() -> Path:
    """The first candidate folder holding ``Angle.mat`` (else the conventional, missing, one)."""
    for c in _CANDIDATES:
        if c and (Path(c) / "Angle.mat").is_file():
            return Path(c)
    if os.environ.get("LFD_REQUIRE_LASA", "") not in ("", "0"):
        raise RuntimeError(f"LFD_REQUIRE_LASA is set but no LASA folder with Angle.mat was found (looked in "
                           f"{[c for c in _CANDIDATES if c]}); set LFD_LASA to the folder of the .mat files")
    return _REPO.parent / "shared" / "lasa"


LASA = lasa_dir()
