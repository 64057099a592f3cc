"""Rollouts from starts away from the demonstrations: how often a DS still arrives, how long it takes, and how
far outside the data's box it goes (the evaluation of neural stable-DS work such as SNDS, ICRA 2024)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class FarStartsResult:
    """Rollouts from :func:`far_starts`.

    Attributes:
        starts: shape (M, d), data frame.
        arrived: shape (M,), within ``tol`` of the target before ``max_steps``.
        time_s: shape (M,), time to arrive [s] (``inf`` where not arrived).
        excursion: shape (M,), largest distance outside the enlarged box reached, per axis relative to that
            box's side (0: stayed inside; 0.5: left it by half its size).
    """

    starts: np.ndarray
    arrived: np.ndarray
    time_s: np.ndarray
    excursion: np.ndarray

    def summary(self) -> dict[str, float]:
        """Share arrived, median and largest time to arrive [s] (over arrived), largest excursion."""
        t = self.time_s[self.arrived]
        return {"arrive_fraction": float(self.arrived.mean()),
                "arrive_time_median_s": float(np.median(t)) if t.size else float("inf"),
                "arrive_time_max_s": float(t.max()) if t.size else float("inf"),
                "max_excursion": float(self.excursion.max())}


def far_starts(points: np.ndarray, demo_starts: np.ndarray, rng: np.random.Generator, *, n_demo: int = 12,
               n_box: int = 36, enlarge: float = 0.2, noise: float = 0.05, clearance: float = 0.05) -> np.ndarray:
    """``n_demo`` starts on the demonstrations' starts (cycled) perturbed by Gaussian noise of ``noise`` times
    the box diagonal, then ``n_box`` uniform starts over the ``enlarge``-d bounding box of ``points`` (N, d) that
    lie farther than ``clearance`` times the diagonal from every point (rejection, seeded ``rng``)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    pad = 0.5 * enlarge * (hi - lo)
    lo, hi = lo - pad, hi + pad
    diag = float(np.linalg.norm(hi - lo))
    idx = np.arange(n_demo) % len(demo_starts)
    near = demo_starts[idx] + noise * diag * rng.standard_normal((n_demo, points.shape[1]))
    far: list[np.ndarray] = []
    while sum(len(f) for f in far) < n_box:
        cand = rng.uniform(lo, hi, size=(4 * n_box, points.shape[1]))
        dmin = np.sqrt(((cand[:, None, :] - points[None, ::5, :]) ** 2).sum(axis=2)).min(axis=1)
        far.append(cand[dmin > clearance * diag])
    return np.vstack([near, np.vstack(far)[:n_box]])


def evaluate_far_starts(model: Any, points: np.ndarray, starts: np.ndarray, *, enlarge: float = 0.2,
                        dt: float = 0.01, max_steps: int = 20_000, tol: float = 1.0) -> FarStartsResult:
    """Forward-Euler rollouts of ``model`` from ``starts`` (M, d); the box is that of ``points`` enlarged."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    pad = 0.5 * enlarge * (hi - lo)
    lo, hi = lo - pad, hi + pad
    ro = model.rollout(starts, dt=dt, max_steps=max_steps, tol=tol, keep_paths=True)
    exc = np.array([float((np.maximum(np.maximum(lo - p, p - hi), 0.0) / (hi - lo)).max()) for p in ro.paths])
    t = np.where(ro.converged, ro.steps * dt, np.inf)
    return FarStartsResult(starts, ro.converged.copy(), t, exc)


__all__ = ["FarStartsResult", "evaluate_far_starts", "far_starts"]
