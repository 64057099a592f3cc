"""The push model's predictive spread in planning: expected squared miss and the chance a push misses.

A push model with a predictive standard deviation (``model.predict_std``: the GP's, or an ordinary
least-squares linear model's) says where a push ends *and* how far from there it may land. The planners
use it in two ways (positions [m, world], standard deviations [m] along world x and y, treated as
independent, as ``predict_std`` gives them):

- :func:`expected_sq_miss`: ``E|end - target|^2 = |mean - target|^2 + sx^2 + sy^2`` (bias^2 + variance).
  Where one push is chosen to land on a point (the first push's re-aim, the push back into the region),
  the one with the smallest expected squared miss is taken; with zero spread this is the nearest predicted
  end, as before.
- :func:`miss_probability`: ``P(|end - target| > radius)`` for ``end ~ N(mean, diag(sx^2, sy^2))``. The
  push that ends a plan costs ``1 + P(it lands farther than the tolerance from the goal)``: a push that
  misses costs (at least) one more push, so a plan's cost is its expected number of pushes to the first
  landing inside the tolerance. The pushes before it cost 1 as before: the loop replans from where each
  lands, so only the last landing decides whether the goal is reached. With zero spread a final push
  whose mean lies within the tolerance misses with probability 0, so the plans are the spread-free ones,
  and the cost stays >= 1 per push, so the heuristic stays admissible.

The probability uses the isotropic equivalent ``s^2 = (sx^2 + sy^2) / 2`` (same total variance): then
``|end - target|^2 / s^2`` is non-central chi-square with 2 degrees of freedom and non-centrality
``|mean - target|^2 / s^2`` (the Rice distribution of the miss distance).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from lfd.learn.push_effect import PushEffectModel


def end_spread(model: PushEffectModel, start_xy: npt.ArrayLike, theta: npt.ArrayLike,
               distance: npt.ArrayLike) -> np.ndarray:
    """The model's predictive standard deviation (N, 2) [m, world x/y] of each push's end; zeros for a model
    without one (``predict_std`` missing or None)."""
    s = np.atleast_2d(np.asarray(start_xy, dtype=float))[:, :2]
    fn = getattr(model, "predict_std", None)
    std = None if fn is None else fn(s, np.asarray(theta, dtype=float).reshape(-1),
                                     np.asarray(distance, dtype=float).reshape(-1) if model.uses_distance else None)
    if std is None:
        return np.zeros((len(s), 2))
    return np.abs(np.asarray(std, dtype=float).reshape(len(s), 2))


def expected_sq_miss(mean_xy: npt.ArrayLike, target_xy: npt.ArrayLike, std_xy: npt.ArrayLike) -> np.ndarray:
    """``|mean - target|^2 + sx^2 + sy^2`` (N,) [m^2]: the expected squared distance of the end from
    ``target`` (2,) or (N, 2) for ends ``mean_xy`` (N, 2) with standard deviations ``std_xy`` (N, 2)."""
    m = np.atleast_2d(np.asarray(mean_xy, dtype=float))
    sd = np.atleast_2d(np.asarray(std_xy, dtype=float))
    return np.sum((m - np.asarray(target_xy, dtype=float)) ** 2, axis=1) + np.sum(sd ** 2, axis=1)


def miss_probability(mean_xy: npt.ArrayLike, target_xy: npt.ArrayLike, std_xy: npt.ArrayLike,
                     radius: float) -> np.ndarray:
    """``P(|end - target| > radius)`` (N,) for ``end ~ N(mean, diag(sx^2, sy^2))`` (isotropic equivalent, see
    the module doc); a zero spread gives 0 inside the radius and 1 outside it."""
    from scipy.stats import ncx2

    m = np.atleast_2d(np.asarray(mean_xy, dtype=float))
    sd = np.atleast_2d(np.asarray(std_xy, dtype=float))
    bias2 = np.sum((m - np.asarray(target_xy, dtype=float)) ** 2, axis=1)
    var = 0.5 * np.sum(sd ** 2, axis=1)
    out = (bias2 > radius ** 2).astype(float)
    spread = var > 1e-12
    if spread.any():
        v = var[spread]
        out[spread] = ncx2.sf(radius ** 2 / v, 2, bias2[spread] / v)
    return np.clip(out, 0.0, 1.0)


__all__ = ["end_spread", "expected_sq_miss", "miss_probability"]
