"""Benchmark metrics of the LASA protocol (``docs/reference/protocol.md``): RMSE, e_dot, DTW distance."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from lfd.validation import check_array


def velocity_rmse(v_pred: npt.ArrayLike, v_demo: npt.ArrayLike) -> float:
    """Mean over points of ``sqrt(mean over dimensions of (v_pred - v_demo)^2)``.

    Args:
        v_pred: model velocities at the demonstrated positions, shape (T, d).
        v_demo: demonstrated velocities, shape (T, d), same units.
    """
    a = check_array(v_pred, "v_pred", (None, None))
    b = check_array(v_demo, "v_demo", a.shape)
    return float(np.sqrt(((a - b) ** 2).mean(axis=1)).mean())


def edot(v_pred: npt.ArrayLike, v_demo: npt.ArrayLike) -> float:
    """Mean over points of ``|1 - cos(angle between v_pred and v_demo)|``.

    Points where either velocity is exactly zero (the angle is undefined, e.g. the demo's final
    sample at rest on the target) are left out of the mean.
    """
    a = check_array(v_pred, "v_pred", (None, None))
    b = check_array(v_demo, "v_demo", a.shape)
    na, nb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
    ok = (na > 0) & (nb > 0)
    if not np.any(ok):
        return float("nan")
    cos = (a[ok] * b[ok]).sum(axis=1) / (na[ok] * nb[ok])
    return float(np.abs(1.0 - cos).mean())


def dtw_distance(a: npt.ArrayLike, b: npt.ArrayLike) -> float:
    """Dynamic-time-warping distance (Euclidean local cost, unnormalised sum, no window).

    ``D[i, j] = c[i, j] + min(D[i-1, j-1], D[i-1, j], D[i, j-1])``; returns ``D[-1, -1]``.
    Each row is solved at once: the in-row recursion is a prefix minimum over cumulative costs.

    Args:
        a: shape (Ta, d); b: shape (Tb, d).
    """
    A = check_array(a, "a", (None, None))
    B = check_array(b, "b", (None, A.shape[1]))
    if len(A) > len(B):
        A, B = B, A
    prev = np.full(len(B) + 1, np.inf)  # prev[j + 1] = D[i-1, j]; prev[0] = D[i-1, -1]
    prev[0] = 0.0
    for i in range(len(A)):
        c = np.sqrt(((B - A[i]) ** 2).sum(axis=1))
        m = np.minimum(prev[:-1], prev[1:])  # min(D[i-1, j-1], D[i-1, j]) for each j
        cs = np.cumsum(c)
        # D[i, j] = min_{k <= j} (m[k] + sum_{l=k..j} c[l]) = cs[j] + min_{k<=j} (m[k] - cs[k-1])
        shifted = np.concatenate(([0.0], cs[:-1]))
        row = cs + np.minimum.accumulate(m - shifted)
        prev = np.concatenate(([np.inf], row))
    return float(prev[-1])


@dataclass(frozen=True)
class DSEvaluation:
    """Protocol metrics (``docs/reference/protocol.md``) of a DS on a set of demonstrations (means over the demos).

    Attributes:
        rmse: velocity RMSE (data units / s).
        edot: mean ``|1 - cos|`` between predicted and demonstrated velocities.
        dtwd: DTW distance between each demonstration and the rollout from its 20th sample.
        per_demo: ``(rmse, edot, dtwd)`` per demonstration.
    """

    rmse: float
    edot: float
    dtwd: float
    per_demo: tuple[tuple[float, float, float], ...]


def evaluate_ds(
    model: Any,
    trajectories: Sequence[tuple[np.ndarray, np.ndarray]],
    *,
    dt: float = 0.01,
    max_steps: int = 3000,
    tol: float = 0.1,
    start_index: int = 19,
) -> DSEvaluation:
    """RMSE, e_dot and DTWD of ``model`` (anything with ``velocity`` and ``rollout``) on demonstrations.

    Args:
        trajectories: ``(pos (T, d), vel (T, d))`` per demonstration, in the model's frame and units.
        dt, max_steps, tol: forward-Euler rollout for DTWD, stopped within ``tol`` of the target.
        start_index: rollouts start at this sample (the protocol's 20th sample).
    """
    starts = np.array([pos[min(start_index, len(pos) - 1)] for pos, _ in trajectories])
    ro = model.rollout(starts, dt=dt, max_steps=max_steps, tol=tol)
    per = []
    for (pos, vel), path in zip(trajectories, ro.paths, strict=True):
        v = model.velocity(pos)
        per.append((velocity_rmse(v, vel), edot(v, vel), dtw_distance(pos, path)))
    arr = np.array(per)
    return DSEvaluation(rmse=float(arr[:, 0].mean()), edot=float(np.nanmean(arr[:, 1])),
                        dtwd=float(arr[:, 2].mean()), per_demo=tuple((float(a), float(b), float(c)) for a, b, c in per))


def random_starts(points: np.ndarray, n: int, rng: np.random.Generator, enlarge: float = 0.2) -> np.ndarray:
    """``n`` uniform random points in the bounding box of ``points`` (N, d) enlarged by ``enlarge``
    (a fraction of each side, split equally on both ends)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    pad = 0.5 * enlarge * (hi - lo)
    return rng.uniform(lo - pad, hi + pad, size=(n, points.shape[1]))


def data_scale(trajectories: Sequence[npt.ArrayLike], targets: Sequence[npt.ArrayLike] | None = None) -> float:
    """The scale tolerances are relative to: the largest start distance ``|x(0) - target|`` over the
    demonstrations (data units). ``targets`` default to each trajectory's last sample.

    Raises:
        InvalidInputError: no trajectories, or all of them start on their target (scale 0).
    """
    from lfd.errors import InvalidInputError

    if len(trajectories) == 0:
        raise InvalidInputError("data_scale: no trajectories")
    dists = []
    for k, tr in enumerate(trajectories):
        pos = check_array(tr, f"trajectories[{k}]", (None, None))
        tgt = pos[-1] if targets is None else check_array(targets[k], f"targets[{k}]", (pos.shape[1],))
        dists.append(float(np.linalg.norm(pos[0] - tgt)))
    scale = max(dists)
    if not scale > 0:
        raise InvalidInputError("data_scale: every demonstration starts on its target")
    return scale


def converged_fraction(
    model: Any, starts: np.ndarray, *, dt: float = 0.01, max_steps: int = 20_000, tol: float = 1.0
) -> float:
    """Fraction of forward-Euler rollouts from ``starts`` (M, d) that end within ``tol`` of the target."""
    ro = model.rollout(starts, dt=dt, max_steps=max_steps, tol=tol, keep_paths=False)
    return float(np.mean(ro.converged))


__all__ = [
    "DSEvaluation",
    "converged_fraction",
    "data_scale",
    "dtw_distance",
    "edot",
    "evaluate_ds",
    "random_starts",
    "velocity_rmse",
]
