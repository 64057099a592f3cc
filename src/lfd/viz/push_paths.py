"""Figures of push planning: planned vs executed paths on the table, and the reachability heat map."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def _table(ax: Any) -> None:
    from matplotlib.patches import Circle

    from lfd.sim import ur10_scene as sc

    ax.add_patch(Circle(tuple(sc.TABLE_CENTRE), sc.PUSHABLE_RADIUS, fill=False, ls="--", lw=0.8, color="0.5"))
    ax.add_patch(Circle(tuple(sc.ARM_AXIS_XY), sc.MIN_ARM_DISTANCE, fill=True, alpha=0.12, color="0.3"))
    ax.set_aspect("equal")
    ax.set_xlabel("x [m, world]")
    ax.set_ylabel("y [m, world]")


def _obstacles(ax: Any, result: Any) -> list[np.ndarray]:
    """The true boxes (filled grey) and the footprints the cameras sensed (dashed outlines); their corners."""
    from matplotlib.patches import Polygon

    from lfd.plan.obstacle_clearance import Footprint

    corners = []
    for i, b in enumerate(getattr(result, "obstacles_true", [])):
        c = Footprint(tuple(b["centre"]), tuple(b["half"]), b["yaw"]).corners()
        ax.add_patch(Polygon(c, closed=True, color="0.45", alpha=0.6, label="obstacle (true)" if i == 0 else None))
        corners.append(c)
    for i, f in enumerate(getattr(result, "obstacles_sensed", [])):
        c = Footprint(tuple(f["centre"]), tuple(f["half"]), f["yaw"]).corners()
        ax.add_patch(Polygon(c, closed=True, fill=False, ls="--", lw=1.0, color="tab:purple",
                             label=("obstacle (sensed)" if getattr(result, "avoid_obstacles", True)
                                    else "obstacle (sensed, ignored)") if i == 0 else None))
    return corners


def plot_push_paths(result: Any, path: str | Path) -> Path:
    """PNG of one ``push-to`` run (a :class:`~lfd.tasks.ur10.push_to.PushToResult`): every plan made (thin,
    the first bold), the executed pushes (vision rest positions), the vision track and the true path, and the
    obstacles (true boxes filled, the sensed footprints dashed) when there are any."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    _table(ax)
    boxes = _obstacles(ax, result)
    for i, p in enumerate(result.planned_paths):
        a = np.asarray(p)
        ax.plot(a[:, 0], a[:, 1], "o--", ms=3, lw=2.0 if i == 0 else 0.8, color="tab:blue",
                alpha=1.0 if i == 0 else 0.45, label="first plan" if i == 0 else ("replans" if i == 1 else None))
    if result.track:
        tr = np.asarray(result.track)
        ax.plot(tr[:, 1], tr[:, 2], ".", ms=2, color="tab:orange", alpha=0.6, label="vision track")
    ex = np.asarray([result.start_vision[:2]] + [s.end for s in result.steps])
    ax.plot(ex[:, 0], ex[:, 1], "s-", ms=5, color="tab:red", label=f"executed ({result.pushes} pushes)")
    if result.true_path:
        tp = np.asarray(result.true_path)
        ax.plot(tp[:, 0], tp[:, 1], "x:", color="k", lw=0.8, label="true")
    g = result.goal
    ax.add_patch(Circle((g[0], g[1]), result.tolerance, fill=False, color="tab:green", lw=1.5))
    ax.plot([g[0]], [g[1]], "*", ms=12, color="tab:green", label="goal")
    pts = np.vstack([ex, np.asarray([g], dtype=float), *[np.asarray(p, dtype=float) for p in result.planned_paths],
                     *boxes])
    lo, hi = pts.min(axis=0) - 0.1, pts.max(axis=0) + 0.1
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_title(f"{result.object} on {result.surface}, {result.planner} planner ({result.model}): "
                 f"{result.pushes} pushes (direct {result.direct_line}, first plan {result.first_plan_pushes}),\n"
                 f"final error {result.final_err_true_m * 100:.1f} cm (true), "
                 f"{result.final_err_vision_m * 100:.1f} cm (vision)"
                 + (f"; obstacle contacts: object {result.object_obstacle_contact_steps}, arm "
                    f"{result.arm_obstacle_contact_steps} steps" if boxes else ""), fontsize=9)
    ax.legend(fontsize=7, loc="best")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out


def plot_reachability(rmap: Any, path: str | Path, *, title: str = "") -> Path:
    """PNG heat map of a :class:`~lfd.io.reachability_map.ReachabilityMap`: the share of the push
    directions that can be executed at each grid point (grey: not computed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 6))
    f = rmap.fraction
    step = float(rmap.x[1] - rmap.x[0]) if len(rmap.x) > 1 else 0.05
    ext = (rmap.x[0] - step / 2, rmap.x[-1] + step / 2, rmap.y[0] - step / 2, rmap.y[-1] + step / 2)
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.85")
    im = ax.imshow(np.ma.masked_invalid(f), origin="lower", extent=ext, vmin=0, vmax=1, cmap=cmap)
    fig.colorbar(im, ax=ax, label=f"share of the {len(rmap.theta)} directions that can be pushed")
    _table(ax)
    ax.set_title(title, fontsize=9)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out


__all__ = ["plot_push_paths", "plot_reachability"]
