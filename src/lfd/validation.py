"""Validators for public entry points: return canonical float64 arrays or raise with the expected shape."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError


def check_array(
    value: npt.ArrayLike,
    name: str,
    shape: Sequence[int | None] | None = None,
    *,
    finite: bool = True,
) -> np.ndarray:
    """Return ``value`` as a float64 array, checking its shape (``None`` = any size) and finiteness.

    Raises:
        InvalidInputError: naming ``name``, the expected and the actual shape, or the NaN/inf found.
    """
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name}: expected a numeric array, got {type(value).__name__}") from exc
    if shape is not None:
        expected = tuple("*" if s is None else s for s in shape)
        ok = arr.ndim == len(shape) and all(s is None or s == a for s, a in zip(shape, arr.shape, strict=True))
        if not ok:
            raise InvalidInputError(f"{name}: expected shape {expected}, got {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name}: contains NaN or infinite values")
    return arr


def check_positive(value: float, name: str) -> float:
    """Return ``value`` as float if it is finite and > 0, else raise :class:`InvalidInputError`."""
    v = float(value)
    if not np.isfinite(v) or v <= 0:
        raise InvalidInputError(f"{name}: expected a positive number, got {value}")
    return v


def _check_parents(p: Path, option: str) -> None:
    """Refuse an output path below an existing file (its folder could never be made)."""
    for parent in p.parents:
        if parent.exists():
            if not parent.is_dir():
                raise InvalidInputError(f"{option} '{p}': '{parent}' is a file, not a folder; choose another path")
            return


def check_out_folder(path: str | Path, option: str = "--out") -> Path:
    """Refuse an output *folder* option that names an existing file or lies below one (nothing is written)."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise InvalidInputError(f"{option} '{p}' is a file; give a folder for the outputs")
    _check_parents(p, option)
    return p


def check_out_file(path: str | Path, suffixes: Sequence[str], option: str = "--out") -> Path:
    """Refuse an output *file* option that is a folder or lacks one of ``suffixes`` (e.g. ``(".json",)``)."""
    p = Path(path)
    if p.is_dir():
        raise InvalidInputError(f"{option} '{p}' is a folder; give a file path, e.g. {p / ('out' + suffixes[0])}")
    _check_parents(p, option)
    if p.suffix.lower() not in suffixes:
        raise InvalidInputError(f"{option} '{p}': expected a file ending in {' or '.join(suffixes)}")
    return p


def check_choice(value: str, choices: Iterable[str], what: str, *, plural: str | None = None) -> str:
    """Return ``value`` if it is one of ``choices``, else raise naming every valid choice.

    ``what`` names the option or thing (``"strategy"``, ``"--gating"``); ``plural`` its plural where adding an
    "s" is wrong (``"strategies"``). The message reads ``unknown strategy 'x'. Available strategies: [...]``.

    Raises:
        InvalidInputError: ``value`` is not among ``choices``.
    """
    options = list(choices)
    if value not in options:
        raise InvalidInputError(f"unknown {what} {value!r}. Available {plural or what + 's'}: {options}")
    return value
