"""The learning-curve figure of the push models against physics: held-out RMSE against training pushes, one
panel per object/surface pair (RMSE in cm)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from lfd.viz.push_model_plots import _plt, _save


def plot_physics_curves(path: str | Path, pairs: dict[str, dict[str, Any]]) -> Path:
    """One panel per pair of ``pairs`` {key: {"sizes": [...], "curves": {name: {"rmse": [...], "rmse_std":
    [...]}}, "flat": {name: rmse}, "floor_m": float | None, "crossing": float | None}}: each curve with its
    spread over the repeats, each flat line (a model that does not learn) dashed, the floor dotted, and the
    size at which the learned model passes the analytical one marked."""
    plt = _plt()
    n = len(pairs)
    cols = min(3, max(n, 1))
    rows = int(np.ceil(n / cols)) if n else 1
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.6 * rows), squeeze=False)
    colours = {"learned": "tab:blue", "mean-travel": "tab:green", "limit-surface+offset": "tab:purple",
               "extrapolation": "tab:red", "limit-surface": "tab:orange"}
    for ax, (key, p) in zip(axes.ravel(), pairs.items(), strict=False):
        x = np.asarray(p["sizes"], dtype=float)
        for name, c in p["curves"].items():
            y, s = np.asarray(c["rmse"]) * 100, np.asarray(c["rmse_std"]) * 100
            col = colours.get(name.split(" ")[0], "tab:gray")
            ax.plot(x, y, "o-", color=col, label=name, ms=3)
            ax.fill_between(x, y - s, y + s, color=col, alpha=0.15)
        for name, v in p["flat"].items():
            ax.axhline(v * 100, ls="--", color=colours.get(name, "tab:gray"), label=name)
        if p.get("floor_m"):
            ax.axhline(p["floor_m"] * 100, ls=":", color="k", label="floor (10 cm)")
        if p.get("crossing"):
            ax.axvline(p["crossing"], color="tab:orange", lw=0.8, alpha=0.6)
        ax.set_title(key.replace("_", " / "))
        ax.set_xscale("log")
        ax.set_xlabel("training pushes")
        ax.set_ylabel("held-out RMSE [cm]")
        ax.set_ylim(bottom=0)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    handles, labels = axes.ravel()[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 6), fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return _save(fig, path)


__all__ = ["plot_physics_curves"]
