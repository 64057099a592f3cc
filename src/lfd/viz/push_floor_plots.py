"""Figure of the repeatability floor: where the repeats of one push end, about their mean, in the push
frame (along / across the push line, mm), one panel per push length, beside the vision's start error."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from lfd.viz.push_model_plots import _plt, _save


def plot_floor_scatter(path: str | Path, rows: list[dict[str, Any]], report: dict[str, Any], *, title: str = ""
                       ) -> Path:
    """Scatter of every usable repeat's true end offset from its start state's mean end (push frame, mm),
    a circle of the floor's radius, and (last panel) the vision's start error (world x/y, mm)."""
    from lfd.learn.push_floor import push_frame_residuals

    plt = _plt()
    lengths = sorted({float(r["distance"]) for r in rows})
    fig, axes = plt.subplots(1, len(lengths) + 1, figsize=(4.2 * (len(lengths) + 1), 4.4), squeeze=False)
    lim = 5.0
    for ax, d in zip(axes[0], lengths, strict=False):
        sel = [r for r in rows if float(r["distance"]) == d]
        g = np.array([r["state"] for r in sel])
        res = push_frame_residuals(g, np.array([r["end_true"] for r in sel])[:, :2],
                                   np.array([r["theta"] for r in sel])) * 1000
        ax.scatter(res[:, 0], res[:, 1], s=9, c=g, cmap="tab20", alpha=0.8)
        f = report["by_distance"][f"{d:.2f}"]["floor_m"] * 1000
        ax.add_patch(plt.Circle((0, 0), f, fill=False, color="k", ls="--", label=f"floor {f:.1f} mm"))
        ax.set_title(f"push {d * 100:.0f} cm: ends about their mean")
        ax.set_xlabel("along the push [mm]")
        ax.set_ylabel("across the push [mm]")
        lim = max(lim, float(np.percentile(np.abs(res), 99)) * 1.1)
        ax.legend(loc="upper right", fontsize=8)
    err = np.array([np.subtract(r["start_vision"][:2], r["start_true"][:2]) for r in rows]) * 1000
    ax = axes[0][-1]
    ax.scatter(err[:, 0], err[:, 1], s=9, color="tab:gray", alpha=0.8)
    ax.set_title("vision start error")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    for a in axes[0]:
        a.set_xlim(-lim, lim)
        a.set_ylim(-lim, lim)
        a.set_aspect("equal")
        a.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    return _save(fig, path)


__all__ = ["plot_floor_scatter"]
