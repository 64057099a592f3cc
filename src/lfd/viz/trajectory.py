"""The figure layout shared by trajectory plots: a 3-D view on the left, x/y/z against time on the right."""

from __future__ import annotations

from typing import Any


def trajectory_figure(figsize: tuple[float, float] = (13, 5.5)) -> tuple[Any, Any, list[Any]]:
    """A headless matplotlib figure with a 3-D axes (left) and three stacked per-axis axes (right).

    Returns ``(fig, ax3d, [ax_x, ax_y, ax_z])``; the caller plots, labels and saves (then closes) it.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=figsize)
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    axes = [fig.add_subplot(3, 2, 2 * i + 2) for i in range(3)]
    return fig, ax3, axes


__all__ = ["trajectory_figure"]
