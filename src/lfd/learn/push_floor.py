"""The repeatability floor of a push: how far the ends of one repeated push scatter (pure numpy).

The same commanded push, repeated from (almost) the same start, does not end in the same place: the
start differs by the vision error, the contact and friction amplify it. A model that sees only the
push's inputs predicts one end per input, so its error on those pushes cannot fall below the spread of
their ends about their mean. Given groups of repeats (one group = one start state and one command),
:func:`pooled_spread` is that spread pooled over groups: the 2-D RMS distance of an end from its
group's mean, with the degrees of freedom of the means removed,

    floor = sqrt( sum_g sum_i |e_gi - mean_g|^2 / sum_g (n_g - 1) ),

an unbiased estimate of E|e - E[e]|^2 under the root (the plain RMS about each sample mean is smaller
by sqrt((n - 1) / n)). :func:`floor_summary` adds the spread along and across the push line and a
bootstrap confidence interval over groups. Positions [m] on the table (any fixed frame), angles [rad].
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError


def _groups(groups: npt.ArrayLike, points: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    g = np.asarray(groups).ravel()
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[0] != g.shape[0]:
        raise InvalidInputError(f"points: expected shape ({g.shape[0]}, D) for {g.shape[0]} group labels, "
                                f"got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise InvalidInputError("points: contains NaN or infinite values (drop the pushes not seen first)")
    _, inverse = np.unique(g, return_inverse=True)
    return inverse.ravel(), p


def group_sums(groups: npt.ArrayLike, points: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Per group (in sorted label order) the count (G,) and the sum of squared distances (G,) of its
    points (N, D) from the group's mean."""
    inv, p = _groups(groups, points)
    n_groups = int(inv.max()) + 1 if inv.size else 0
    counts = np.bincount(inv, minlength=n_groups).astype(float)
    sums = np.stack([np.bincount(inv, p[:, j], n_groups) for j in range(p.shape[1])], axis=1)
    means = sums / np.maximum(counts, 1.0)[:, None]
    sq = np.sum((p - means[inv]) ** 2, axis=1)
    return counts, np.bincount(inv, sq, n_groups)


def pooled_spread(groups: npt.ArrayLike, points: npt.ArrayLike) -> float:
    """The pooled RMS distance [units of ``points``] of points (N, D) from their group's mean (see the
    module doc); groups of one point carry no information and are left out. NaN if no group has two."""
    counts, ss = group_sums(groups, points)
    dof = np.sum(np.maximum(counts - 1.0, 0.0))
    return float(np.sqrt(ss.sum() / dof)) if dof > 0 else float("nan")


def push_frame_residuals(groups: npt.ArrayLike, points: npt.ArrayLike, theta: npt.ArrayLike) -> np.ndarray:
    """Each end's offset from its group's mean (N, 2) expressed along and across the push ``theta`` (N,)."""
    inv, p = _groups(groups, points)
    if p.shape[1] != 2:
        raise InvalidInputError(f"points: expected (N, 2) table positions, got {p.shape}")
    t = np.asarray(theta, dtype=float).ravel()
    if t.shape[0] != p.shape[0]:
        raise InvalidInputError(f"theta: expected {p.shape[0]} directions, got {t.shape[0]}")
    n_groups = int(inv.max()) + 1 if inv.size else 0
    counts = np.bincount(inv, minlength=n_groups).astype(float)
    means = np.stack([np.bincount(inv, p[:, j], n_groups) for j in range(2)], axis=1) / counts[:, None]
    d = p - means[inv]
    c, s = np.cos(t), np.sin(t)
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)


def bootstrap_over_groups(groups: npt.ArrayLike, points: npt.ArrayLike, *, n_boot: int = 2000,
                          level: float = 0.95, rng: np.random.Generator | None = None) -> tuple[float, float]:
    """Percentile bootstrap interval of :func:`pooled_spread`, resampling whole groups with replacement
    (repeats of one start are not independent of each other)."""
    counts, ss = group_sums(groups, points)
    keep = counts >= 2
    counts, ss = counts[keep], ss[keep]
    if counts.size < 2 or n_boot < 1:
        return float("nan"), float("nan")
    gen = rng if rng is not None else np.random.default_rng(0)
    pick = gen.integers(0, counts.size, size=(int(n_boot), counts.size))
    stats = np.sqrt(ss[pick].sum(axis=1) / (counts[pick] - 1.0).sum(axis=1))
    a = (1.0 - level) / 2.0
    lo, hi = np.quantile(stats, [a, 1.0 - a])
    return float(lo), float(hi)


def floor_summary(groups: npt.ArrayLike, ends: npt.ArrayLike, theta: npt.ArrayLike, *, n_boot: int = 2000,
                  rng: np.random.Generator | None = None) -> dict[str, Any]:
    """The floor of end positions ``ends`` (N, 2) [m] in ``groups`` (N,), pushed along ``theta`` (N,):
    pooled spread with its bootstrap 95 % interval, the spread along and across the push line, and the
    number of groups and pushes used (groups with at least two ends)."""
    counts, _ = group_sums(groups, ends)
    res = push_frame_residuals(groups, ends, theta)
    inv, _ = _groups(groups, ends)
    used = counts[inv] >= 2
    dof = float(np.sum(np.maximum(counts - 1.0, 0.0)))
    lo, hi = bootstrap_over_groups(groups, ends, n_boot=n_boot, rng=rng)
    comp = np.sqrt(np.sum(res[used] ** 2, axis=0) / dof) if dof > 0 else np.full(2, np.nan)
    return {"floor_m": pooled_spread(groups, ends), "floor_ci95_m": [lo, hi],
            "along_m": float(comp[0]), "across_m": float(comp[1]),
            "groups": int(np.sum(counts >= 2)), "pushes": int(np.sum(used))}


__all__ = ["bootstrap_over_groups", "floor_summary", "group_sums", "pooled_spread", "push_frame_residuals"]
