"""Figures of the push-effect models: predicted vs actual end points (arrows on the table), learning
curves, residual histograms. Positions in the world frame [m], shown in cm."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive")


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    _plt().close(fig)
    return path


def plot_arrows(path: str | Path, start_xy: np.ndarray, end_true: np.ndarray, predictions: dict[str, np.ndarray],
                *, title: str = "", region_radius: float | None = 0.6) -> Path:
    """Arrows start -> actual end (black) and start -> each model's predicted end (coloured, dashed),
    on the table (world x/y, cm), with the pushable region's circle."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    s, e = np.asarray(start_xy) * 100, np.asarray(end_true) * 100
    kw = {"angles": "xy", "scale_units": "xy", "scale": 1, "width": 0.004}
    ax.quiver(s[:, 0], s[:, 1], e[:, 0] - s[:, 0], e[:, 1] - s[:, 1], color="k", label="actual (ground truth)", **kw)
    for (name, p), c in zip(predictions.items(), _COLOURS, strict=False):
        p = np.asarray(p) * 100
        ax.quiver(s[:, 0], s[:, 1], p[:, 0] - s[:, 0], p[:, 1] - s[:, 1], color=c, alpha=0.7, label=name, **kw)
        ax.plot(p[:, 0], p[:, 1], "o", ms=3, color=c)
    ax.plot(e[:, 0], e[:, 1], "ko", ms=3)
    if region_radius:
        t = np.linspace(0, 2 * np.pi, 200)
        ax.plot(region_radius * 100 * np.cos(t), region_radius * 100 * np.sin(t), color="grey", lw=0.8, ls=":")
    ax.set_aspect("equal")
    ax.set_xlabel("x [cm, world]")
    ax.set_ylabel("y [cm, world]")
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=8)
    return _save(fig, path)


def plot_learning_curves(path: str | Path, curves: dict[str, dict[str, Any]], baselines: dict[str, float] | None = None,
                         *, title: str = "") -> Path:
    """Test RMSE [cm] against training pushes for each model (``{"sizes", "rmse", "rmse_std"}``), with
    baselines as horizontal lines."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for (name, c), col in zip(curves.items(), _COLOURS, strict=False):
        x, y = np.asarray(c["sizes"]), np.asarray(c["rmse"], dtype=float) * 100
        sd = np.asarray(c.get("rmse_std", np.zeros_like(y)), dtype=float) * 100
        ax.plot(x, y, "o-", color=col, label=name)
        ax.fill_between(x, y - sd, y + sd, color=col, alpha=0.15)
    for (name, v), ls in zip((baselines or {}).items(), ("--", ":", "-.", "--"), strict=False):
        ax.axhline(v * 100, color="grey", ls=ls, lw=1.2, label=name)
    ax.set_xscale("log", base=2)
    sizes = sorted({int(v) for c in curves.values() for v in c["sizes"]})
    ax.set_xticks(sizes, [str(v) for v in sizes])
    ax.minorticks_off()
    ax.set_xlabel("training pushes")
    ax.set_ylabel("test RMSE, combined [cm]")
    ax.set_title(title)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def plot_residuals(path: str | Path, residuals: dict[str, np.ndarray], *, title: str = "") -> Path:
    """Histograms of residual X, Y and Euclidean error [cm] (prediction - actual) per model."""
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    res = {k: np.asarray(v, dtype=float) * 100 for k, v in residuals.items()}
    allv = np.concatenate([np.abs(v).ravel() for v in res.values()]) if res else np.ones(1)
    lim = max(1.0, float(np.max(allv)))
    for ax, (label, fn) in zip(axes, (("X residual [cm]", lambda r: r[:, 0]), ("Y residual [cm]", lambda r: r[:, 1]),
                                      ("Euclidean error [cm]", lambda r: np.linalg.norm(r, axis=1))), strict=True):
        lo = 0.0 if "Euclid" in label else -lim
        bins = np.linspace(lo, lim, 21)
        for (name, r), c in zip(res.items(), _COLOURS, strict=False):
            ax.hist(fn(r), bins=bins, alpha=0.5, color=c, label=name)
        ax.set_xlabel(label)
    axes[0].set_ylabel("pushes")
    axes[0].legend(fontsize=8)
    fig.suptitle(title)
    return _save(fig, path)


def plot_test_rmse_bars(path: str | Path, rmse_m: dict[str, dict[str, float]], keys: list[str],
                        models: list[str]) -> Path:
    """Grouped bars of the test RMSE (combined, shown in cm) of ``models`` on each dataset of ``keys``;
    ``rmse_m[key][model]`` [m]."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(10, 4))
    w = 0.8 / len(models)
    for i, m in enumerate(models):
        ax.bar(np.arange(len(keys)) + i * w, [rmse_m[k][m] * 100 for k in keys], w, label=m)
    ax.set_xticks(np.arange(len(keys)) + 0.4 - w / 2, keys)
    ax.set_ylabel("test RMSE, combined [cm]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_push_travel(path: str | Path, travel_m: dict[str, np.ndarray], yaw_change_deg: dict[str, np.ndarray]
                     ) -> Path:
    """Box plots per dataset (the keys, in order) of the object's travel per 10 cm push (shown in cm) and of
    the absolute yaw change [deg] during it."""
    plt = _plt()
    keys = list(travel_m)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    axes[0].boxplot([np.asarray(travel_m[k]) * 100 for k in keys], tick_labels=keys)
    axes[0].axhline(10, color="grey", ls="--", lw=1)
    axes[0].set_ylabel("travelled distance [cm]")
    axes[0].set_title("object travel per 10 cm push (tool passes 10 cm beyond the centre)")
    axes[1].boxplot([np.abs(yaw_change_deg[k]) for k in keys], tick_labels=keys)
    axes[1].set_ylabel("|yaw change| [deg]")
    axes[1].set_title("rotation during the push")
    for ax in axes:
        ax.tick_params(axis="x", rotation=30)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


__all__ = ["plot_arrows", "plot_learning_curves", "plot_push_travel", "plot_residuals", "plot_test_rmse_bars"]
