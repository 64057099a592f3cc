"""The push reachability map: which pushes the UR-10 can execute where on the table (HDF5, ``lfd.reachability/1``).

Layout::

    /            attrs: format "lfd.reachability/1", object, step [m], distance [m], seed, lfd_version,
                        reasons (JSON list: the code -> reason names; code 0 = feasible)
    x (nx,), y (ny,)        grid coordinates [m, world]
    theta (nd,)             push directions [rad]
    code (ny, nx, nd) int8  0 = the push can be executed, k > 0 = reasons[k]; -1 = not computed
    fraction (ny, nx)       share of the nd directions that can be executed (NaN where not computed)
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import numpy.typing as npt

import lfd
from lfd.errors import DataFileError

FORMAT = "lfd.reachability/1"


@dataclass(frozen=True)
class ReachabilityMap:
    """Per grid point and push direction: can the push be executed (code 0) or why not.

    Attributes:
        x, y: grid (nx,), (ny,) [m, world]; theta: directions (nd,) [rad].
        code: (ny, nx, nd) int8; see the module doc. reasons: names of the codes (reasons[0] = "ok").
        meta: object, step, distance, seed.
    """

    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    code: np.ndarray
    reasons: tuple[str, ...]
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def computed(self) -> np.ndarray:
        """(ny, nx) bool: points where the pushes were planned."""
        return np.all(self.code >= 0, axis=2)

    @property
    def fraction(self) -> np.ndarray:
        """(ny, nx) share of directions that can be executed (NaN where not computed)."""
        f = np.mean(self.code == 0, axis=2)
        return np.where(self.computed, f, np.nan)

    def reason_counts(self) -> dict[str, int]:
        """How many (point, direction) pairs ended with each reason (computed points only)."""
        c = self.code[self.computed]
        return {r: int(np.sum(c == k)) for k, r in enumerate(self.reasons)}

    def feasible(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike, distance: npt.ArrayLike | None = None
                 ) -> np.ndarray:
        """(N,) bool: the nearest grid point's nearest direction can be pushed (False off the grid or
        where not computed). The planners' feasibility test (``distance`` is ignored: the map is per
        push length, ``meta['distance']``)."""
        s = np.atleast_2d(np.asarray(start_xy, dtype=float))[:, :2]
        th = np.broadcast_to(np.asarray(theta, dtype=float), (len(s),))
        step_x = self.x[1] - self.x[0] if len(self.x) > 1 else 1.0
        step_y = self.y[1] - self.y[0] if len(self.y) > 1 else 1.0
        ix = np.rint((s[:, 0] - self.x[0]) / step_x).astype(int)
        iy = np.rint((s[:, 1] - self.y[0]) / step_y).astype(int)
        inside = (ix >= 0) & (ix < len(self.x)) & (iy >= 0) & (iy < len(self.y))
        n = len(self.theta)
        k = np.rint((th % (2 * np.pi)) / (2 * np.pi / n)).astype(int) % n
        out = np.zeros(len(s), dtype=bool)
        out[inside] = self.code[iy[inside], ix[inside], k[inside]] == 0
        return out


def save_reachability(path: str | Path, rmap: ReachabilityMap) -> Path:
    """Write ``rmap`` (atomically: a temporary file renamed)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with h5py.File(tmp, "w") as f:
        f.attrs["format"] = FORMAT
        f.attrs["lfd_version"] = lfd.__version__
        f.attrs["reasons"] = json.dumps(list(rmap.reasons))
        for k, v in rmap.meta.items():
            f.attrs[k] = json.dumps(v) if isinstance(v, dict | list | tuple) else v
        f.create_dataset("x", data=rmap.x)
        f.create_dataset("y", data=rmap.y)
        f.create_dataset("theta", data=rmap.theta)
        f.create_dataset("code", data=rmap.code.astype(np.int8), compression="gzip")
        f.create_dataset("fraction", data=rmap.fraction)
    tmp.replace(path)
    return path


def load_reachability(path: str | Path) -> ReachabilityMap:
    """Read a map written by :func:`save_reachability`; :class:`DataFileError` if missing or not one."""
    path = Path(path)
    if not path.exists():
        raise DataFileError(f"reachability map not found: {path} (make it with `lfd reachability --object ...`)")
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("format") != FORMAT:
                raise DataFileError(f"{path} is not a reachability map (format {f.attrs.get('format')!r}, "
                                    f"expected {FORMAT!r})")
            meta = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in f.attrs.items()
                    if k not in ("format", "reasons", "lfd_version")}
            return ReachabilityMap(f["x"][()], f["y"][()], f["theta"][()], f["code"][()].astype(np.int8),
                                   tuple(json.loads(f.attrs["reasons"])), meta)
    except (OSError, KeyError) as exc:
        raise DataFileError(f"{path}: unreadable reachability map ({exc})") from None


__all__ = ["FORMAT", "ReachabilityMap", "load_reachability", "save_reachability"]
