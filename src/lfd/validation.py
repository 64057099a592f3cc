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
        dims = ["*" if s is None else str(s) for s in shape]
        expected = f"({', '.join(dims)}{',' if len(dims) == 1 else ''})"
        ok = arr.ndim == len(shape) and all(s is None or s == a for s, a in zip(shape, arr.shape, strict=True))
        if not ok:
            raise InvalidInputError(f"{name}: expected shape {expected}, got {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name}: {describe_nonfinite(arr)}; expected finite numbers")
    return arr


def describe_nonfinite(arr: np.ndarray) -> str:
    """``"contains NaN or infinite values (2 of 100, first nan at index (10, 0))"``: how many and where."""
    bad = ~np.isfinite(arr)
    n = int(bad.sum())
    if n == 0:
        return "contains no NaN or infinite values"
    first = tuple(int(i) for i in np.argwhere(bad)[0]) if arr.ndim else ()
    where = f" at index {first if len(first) != 1 else first[0]}" if arr.ndim else ""
    return f"contains NaN or infinite values ({n} of {arr.size}, first {float(arr[first])}{where})"


def _interval(minimum: float | None, maximum: float | None, min_open: bool, max_open: bool) -> str:
    """``">= 1"``, ``"> 0"``, ``"<= 5"`` or ``"in (0, 1]"``."""
    if minimum is not None and maximum is not None:
        return f"in {'(' if min_open else '['}{minimum:g}, {maximum:g}{')' if max_open else ']'}"
    if minimum is not None:
        return f"{'>' if min_open else '>='} {minimum:g}"
    if maximum is not None:
        return f"{'<' if max_open else '<='} {maximum:g}"
    return ""


def check_number(
    value: float,
    name: str,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    min_open: bool = False,
    max_open: bool = False,
    integer: bool = False,
    unit: str = "",
) -> float:
    """Return ``value`` if it is a finite number (an integer if ``integer``) in the given range, else raise.

    ``min_open`` / ``max_open`` exclude the bound itself; ``unit`` (``"m"``, ``"px"``) is shown in brackets.
    The message names the option, what was expected and what was given:
    ``--n: expected an integer >= 1, got 0``; ``--view-noise: expected a finite number >= 0 [m], got nan``.

    Raises:
        InvalidInputError: ``value`` is NaN/inf, not an integer where one is needed, or out of range.
    """
    kind = "an integer" if integer else "a finite number"
    rng = _interval(minimum, maximum, min_open, max_open)
    expected = f"{kind}{' ' + rng if rng else ''}{f' [{unit}]' if unit else ''}"
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name}: expected {expected}, got {value!r}") from None
    ok = bool(np.isfinite(v)) and not (integer and v != int(v))
    ok = ok and not (minimum is not None and (v < minimum or (min_open and v == minimum)))
    ok = ok and not (maximum is not None and (v > maximum or (max_open and v == maximum)))
    if not ok:
        raise InvalidInputError(f"{name}: expected {expected}, got {value}")
    return value


def check_seed(seed: int, name: str = "--seed") -> int:
    """Return ``seed`` if it is an integer >= 0 (what ``np.random.default_rng`` accepts), else raise."""
    check_number(seed, name, minimum=0, integer=True)
    return int(seed)


def check_positive(value: float, name: str) -> float:
    """Return ``value`` as float if it is finite and > 0, else raise :class:`InvalidInputError`."""
    return float(check_number(value, name, minimum=0, min_open=True))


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
