"""Scores of push-effect models on a held-out test set, with bootstrap confidence intervals (pure numpy).

For test pushes with start positions ``start`` (N, 2), true ends ``end`` (N, 2) and each model's
predicted ends (N, 2) [m]:

- **RMSE** ``sqrt(mean |pred - end|^2)`` [m] (the combined Euclidean error of the tables);
- **NMSE** ``sum |pred - end|^2 / sum |disp - mean(disp)|^2`` with ``disp`` the displacement ``end - start``
  in the push frame (along, across the push ``theta``; in the world frame without ``theta``): the mean
  squared error over the variance of the displacement (the planar-pushing literature's figure, whose
  displacements are in the pusher's frame: 1 for predicting the test set's mean push-frame displacement,
  0 for a perfect model). In the world frame the displacements of pushes in all directions vary by about
  the whole travel, and the figure says little;
- **ratios** of two models' RMSEs (e.g. a model over linear extrapolation).

Every figure gets a percentile bootstrap interval from the same ``n_boot`` resamples of the test pushes
(paired: a ratio's numerator and denominator come from the same resample), so intervals of different
models and their ratios are consistent. Pushes of one start state are not independent: pass ``groups``
to resample whole groups instead.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError


def _xy(value: npt.ArrayLike, name: str, n: int | None = None) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim != 2 or a.shape[1] != 2 or (n is not None and a.shape[0] != n):
        want = f"({n}, 2)" if n is not None else "(N, 2)"
        raise InvalidInputError(f"{name}: expected shape {want}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InvalidInputError(f"{name}: contains NaN or infinite values")
    return a


def rmse(pred: npt.ArrayLike, end: npt.ArrayLike) -> float:
    """Combined Euclidean RMSE [m] of predicted ends (N, 2) against true ends (N, 2)."""
    e = _xy(end, "end")
    p = _xy(pred, "pred", len(e))
    return float(np.sqrt(np.mean(np.sum((p - e) ** 2, axis=1))))


def displacement(end: np.ndarray, start: np.ndarray, theta: npt.ArrayLike | None = None) -> np.ndarray:
    """``end - start`` (N, 2) [m], in the push frame (along, across ``theta`` (N,) [rad]) if given."""
    d = end - start
    if theta is None:
        return d
    t = np.asarray(theta, dtype=float).ravel()
    if t.shape[0] != d.shape[0]:
        raise InvalidInputError(f"theta: expected {d.shape[0]} directions, got {t.shape[0]}")
    c, s = np.cos(t), np.sin(t)
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)


def nmse(pred: npt.ArrayLike, end: npt.ArrayLike, start: npt.ArrayLike, theta: npt.ArrayLike | None = None
         ) -> float:
    """Squared error over the displacement's variance (see the module doc); NaN if every push moved alike."""
    e = _xy(end, "end")
    p, s = _xy(pred, "pred", len(e)), _xy(start, "start", len(e))
    disp = displacement(e, s, theta)
    var = float(np.sum((disp - disp.mean(axis=0)) ** 2))
    return float(np.sum((p - e) ** 2) / var) if var > 0 else float("nan")


def resample_indices(n: int, n_boot: int, rng: np.random.Generator, groups: npt.ArrayLike | None = None
                     ) -> list[np.ndarray]:
    """``n_boot`` bootstrap resamples of ``n`` items (index arrays), whole ``groups`` (N,) at a time if given."""
    if groups is None:
        return list(rng.integers(0, n, size=(int(n_boot), n)))
    g = np.asarray(groups).ravel()
    if g.shape[0] != n:
        raise InvalidInputError(f"groups: expected {n} labels, got {g.shape[0]}")
    labels, inv = np.unique(g, return_inverse=True)
    members = [np.flatnonzero(inv.ravel() == k) for k in range(len(labels))]
    return [np.concatenate([members[k] for k in rng.integers(0, len(labels), len(labels))]) for _ in range(n_boot)]


def _interval(values: np.ndarray, level: float) -> list[float]:
    a = (1.0 - level) / 2.0
    v = values[np.isfinite(values)]
    if v.size == 0:
        return [float("nan"), float("nan")]
    lo, hi = np.quantile(v, [a, 1.0 - a])
    return [float(lo), float(hi)]


def score_table(start: npt.ArrayLike, end: npt.ArrayLike, predictions: dict[str, npt.ArrayLike], *,
                theta: npt.ArrayLike | None = None, reference: str | None = None, n_boot: int = 2000,
                level: float = 0.95, groups: npt.ArrayLike | None = None,
                rng: np.random.Generator | None = None) -> dict[str, Any]:
    """Per model: RMSE and NMSE (push frame with ``theta``) with their bootstrap intervals and, with a
    ``reference`` model, the RMSE ratio model / reference with its interval.
    Returns ``{"n": N, "n_boot": B, "models": {name: {...}}}``."""
    e = _xy(end, "end")
    s = _xy(start, "start", len(e))
    preds = {k: _xy(v, f"predictions[{k!r}]", len(e)) for k, v in predictions.items()}
    if reference is not None and reference not in preds:
        raise InvalidInputError(f"reference {reference!r}: expected one of the models {sorted(preds)}")
    gen = rng if rng is not None else np.random.default_rng(0)
    idx = resample_indices(len(e), n_boot, gen, groups)
    disp = displacement(e, s, theta)
    sq = {k: np.sum((p - e) ** 2, axis=1) for k, p in preds.items()}
    if groups is None:  # equal sizes: one (B, N) index array, vectorised
        big = np.stack(idx)
        boot_mse = {k: v[big].mean(axis=1) for k, v in sq.items()}
        d = disp[big]
        boot_var = np.sum((d - d.mean(axis=1, keepdims=True)) ** 2, axis=(1, 2)) / big.shape[1]
    else:
        boot_mse = {k: np.array([v[i].mean() for i in idx]) for k, v in sq.items()}
        boot_var = np.array([np.sum((disp[i] - disp[i].mean(axis=0)) ** 2) / len(i) for i in idx])
    out: dict[str, Any] = {"n": len(e), "n_boot": int(n_boot), "level": level, "reference": reference,
                           "models": {}}
    for k in preds:
        b_rmse = np.sqrt(boot_mse[k])
        with np.errstate(divide="ignore", invalid="ignore"):
            b_nmse = boot_mse[k] / boot_var
        row: dict[str, Any] = {"rmse_m": float(np.sqrt(sq[k].mean())), "rmse_ci_m": _interval(b_rmse, level),
               "nmse": nmse(preds[k], e, s, theta), "nmse_ci": _interval(b_nmse, level)}
        if reference is not None:
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = b_rmse / np.sqrt(boot_mse[reference])
            row["ratio_to_reference"] = row["rmse_m"] / float(np.sqrt(sq[reference].mean()))
            row["ratio_ci"] = _interval(ratio, level)
        out["models"][k] = row
    return out


def intervals_disjoint(a: list[float], b: list[float]) -> bool:
    """True if the intervals ``a`` and ``b`` ([lo, hi] each) do not overlap."""
    return bool(a[1] < b[0] or b[1] < a[0])


__all__ = ["displacement", "intervals_disjoint", "nmse", "resample_indices", "rmse", "score_table"]
