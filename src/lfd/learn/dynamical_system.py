"""The dynamical-system interface shared by the stable-DS learners (SEDS, LPV-DS).

A DS is a field ``xdot = f(x)`` in the data frame with one attractor. Everything that runs a DS (the
benchmarks, ``lfd eval-seds``, ``run-ds``) needs only :class:`DynamicalSystem`; :func:`euler_rollout`
is the one forward-Euler simulator both learners use, and :func:`load_ds` opens either model file.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, TypeVar, runtime_checkable

import numpy as np
import numpy.typing as npt

from lfd.validation import check_array, check_positive


@dataclass(frozen=True)
class Rollout:
    """Forward-Euler simulations of a DS from several starts.

    Attributes:
        paths: one array per start, shape (T_i + 1, d), start included, in data units; empty tuple
            when paths were not kept.
        converged: shape (M,), True where the state came within ``tol`` of the attractor.
        steps: shape (M,), Euler steps taken (until convergence or ``max_steps``).
        final: shape (M, d), last states.
        final_distance: shape (M,), distances of the last states to the attractor.
    """

    paths: tuple[np.ndarray, ...]
    converged: np.ndarray
    steps: np.ndarray
    final: np.ndarray
    final_distance: np.ndarray


@runtime_checkable
class DynamicalSystem(Protocol):
    """A stable DS ``xdot = f(x)`` (data frame and units; velocities in units per second).

    Attributes:
        d: state dimension.
        attractor: the target, shape (d,).
        metadata: training information (free-form, saved as file attributes).
    """

    d: int
    attractor: np.ndarray
    metadata: dict

    def velocity(self, X: npt.ArrayLike) -> np.ndarray:
        """Velocities at positions ``X`` (N, d) -> (N, d)."""
        ...

    def velocity_one(self, x: np.ndarray) -> np.ndarray:
        """One query for control loops: ``x`` float64 (d,), no validation -> (d,)."""
        ...

    def rollout(self, x0: npt.ArrayLike, dt: float = 0.01, max_steps: int = 20_000, tol: float = 1.0,
                keep_paths: bool = True) -> Rollout:
        """Forward-Euler simulation from one (d,) or many (M, d) starts."""
        ...

    def check_stability(self, raise_on_fail: bool = True) -> float:
        """The model's stability certificate (negative: globally asymptotically stable)."""
        ...

    def save(self, path: str | Path) -> Path:
        """Write the model file (refuses an unstable model)."""
        ...


def cap_speed(V: np.ndarray, max_speed: float | None) -> np.ndarray:
    """Scale each velocity row (N, d) down to at most ``max_speed`` [units/s], in place; None: unchanged.

    A positive scalar factor keeps the direction, so a Lyapunov function that decreases along ``f``
    still decreases along the capped field: the cap bounds speed without touching stability."""
    if max_speed is not None:
        s = np.sqrt(np.einsum("ij,ij->i", V, V))
        over = s > max_speed
        if over.any():
            V[over] *= (max_speed / s[over])[:, None]
    return V


def cap_speed_one(v: np.ndarray, max_speed: float | None) -> np.ndarray:
    """:func:`cap_speed` for one velocity (d,), in place (control-loop speed)."""
    if max_speed is not None:
        s = float(np.sqrt(v @ v))
        if s > max_speed:
            v *= max_speed / s
    return v


def euler_rollout(
    f_rel: Callable[[np.ndarray], np.ndarray],
    attractor: np.ndarray,
    x0: npt.ArrayLike,
    dt: float = 0.01,
    max_steps: int = 20_000,
    tol: float = 1.0,
    keep_paths: bool = True,
) -> Rollout:
    """Forward Euler ``x <- x + dt f(x)`` from one or many starts, each stopped within ``tol`` of the target.

    Args:
        f_rel: batch field on positions relative to the attractor, (M, d) -> (M, d) [units/s].
        attractor: shape (d,), data frame.
        x0: start(s) in the data frame, shape (d,) or (M, d).
        dt: time step in [s].
        max_steps: Euler steps at most.
        tol: a trajectory stops once within ``tol`` (data units) of the attractor.
        keep_paths: return the visited states (memory ~ steps * M * d floats).
    """
    dt = check_positive(dt, "dt")
    d = len(attractor)
    X = check_array(x0, "x0").reshape(-1, d).copy()
    M = len(X)
    steps = np.zeros(M, dtype=int)
    rel = X - attractor
    done = np.einsum("ij,ij->i", rel, rel) <= tol * tol
    hist = [rel.copy()] if keep_paths else []
    active = np.flatnonzero(~done)
    for step in range(1, int(max_steps) + 1):
        if active.size == 0:
            break
        xa = rel[active]
        xa += dt * f_rel(xa)
        rel[active] = xa
        steps[active] = step
        arrived = np.einsum("ij,ij->i", xa, xa) <= tol * tol
        if keep_paths:
            hist.append(rel.copy())
        if arrived.any():
            done[active[arrived]] = True
            active = active[~arrived]
    paths: tuple[np.ndarray, ...] = ()
    if keep_paths:
        H = np.stack(hist)  # (steps + 1, M, d)
        paths = tuple(H[: steps[i] + 1, i] + attractor for i in range(M))
    dist = np.linalg.norm(rel, axis=1)
    return Rollout(paths=paths, converged=done, steps=steps, final=rel + attractor, final_distance=dist)


def box_grid(points: npt.ArrayLike, enlarge: float = 0.2, n_per_dim: int | None = None) -> np.ndarray:
    """A regular grid over the bounding box of ``points`` (N, d) enlarged by ``enlarge`` (a fraction of
    each side, split equally on both ends); ``n_per_dim`` points per axis (default 101 in 2-D, 31 in 3-D,
    11 beyond). Returns shape (n_per_dim ** d, d)."""
    P = check_array(points, "points", (None, None))
    d = P.shape[1]
    n = n_per_dim or {1: 1001, 2: 101, 3: 31}.get(d, 11)
    lo, hi = P.min(axis=0), P.max(axis=0)
    pad = 0.5 * enlarge * (hi - lo)
    axes = [np.linspace(a, b, n) for a, b in zip(lo - pad, hi + pad, strict=True)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, d)


def speed_ratio(model: DynamicalSystem, points: npt.ArrayLike, demo_speeds: npt.ArrayLike,
                enlarge: float = 0.2) -> float:
    """Largest speed of ``model`` over a grid of the ``enlarge``-d bounding box of ``points`` (N, d),
    divided by the fastest demonstrated speed (max of ``demo_speeds``, same units)."""
    v = model.velocity(box_grid(points, enlarge))
    vmax = float(np.max(check_array(demo_speeds, "demo_speeds")))
    return float(np.linalg.norm(v, axis=1).max() / check_positive(vmax, "fastest demonstrated speed"))


#: The modules that define the shipped DS model kinds; each registers its classes with :func:`register_ds`
#: when imported. A new kind adds its module here (and decorates its class).
BUILTIN_DS_MODULES = ("lfd.learn.seds", "lfd.learn.lpvds", "lfd.learn.clfds")
#: The kind of a model file without a ``model`` tag (the layout older SEDS files have).
UNTAGGED_DS_TAG = "lfd.seds/1"

_DS_KINDS: dict[str, type[Any]] = {}

_T = TypeVar("_T", bound=type)


def register_ds(tag: str) -> Callable[[_T], _T]:
    """Class decorator: files whose ``model`` attribute is ``tag`` open with ``cls.load(path)``."""

    def register(cls: _T) -> _T:
        _DS_KINDS[tag] = cls
        return cls

    return register


def ds_kinds() -> dict[str, type[Any]]:
    """Every registered DS model class by its file tag (imports the shipped kinds' modules)."""
    import importlib

    for module in BUILTIN_DS_MODULES:
        importlib.import_module(module)
    return dict(_DS_KINDS)


def model_kind(path: str | Path) -> str:
    """The ``model`` schema tag of a model file ("" when the file is missing, not HDF5, or untagged)."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            tag = f.attrs.get("model", "")
    except OSError:
        return ""
    return tag.decode() if isinstance(tag, bytes) else str(tag)


def is_ds_file(path: str | Path) -> bool:
    """Whether ``path`` is a DS model file: a registered tag, or untagged with the SEDS datasets."""
    import h5py

    tag = model_kind(path)
    if tag:
        return tag in ds_kinds()
    try:
        with h5py.File(path, "r") as f:
            return all(k in f for k in ("priors", "means", "covariances"))
    except OSError:
        return False


def load_ds(path: str | Path) -> DynamicalSystem:
    """Open any registered DS model file (SEDS ``lfd.seds/1``, LPV-DS ``lfd.lpvds/1``, CLF-DS ``lfd.clfds/1``),
    stability checked.

    Files without a tag are read as :data:`UNTAGGED_DS_TAG` (the layout older files have).

    Raises:
        DataFileError: missing/unreadable file, an unknown tag, or a bad layout.
        TrainingError: the stored model violates its stability condition.
    """
    from lfd.errors import DataFileError

    path = Path(path)
    if not path.is_file():
        raise DataFileError(f"{path}: model file not found")
    kinds = ds_kinds()
    tag = model_kind(path) or UNTAGGED_DS_TAG
    if tag not in kinds:
        raise DataFileError(f"{path}: model {tag!r} is not a dynamical system; expected one of {sorted(kinds)}")
    model: DynamicalSystem = kinds[tag].load(path)
    return model


__all__ = ["BUILTIN_DS_MODULES", "UNTAGGED_DS_TAG", "DynamicalSystem", "Rollout", "box_grid", "ds_kinds",
           "euler_rollout", "is_ds_file", "load_ds", "model_kind", "register_ds", "speed_ratio"]
