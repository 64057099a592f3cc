"""Figures of the learning core: PCA eigen-images, SEDS fields with demonstrations and reproductions."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np


def save_eigen_images(recognizer: Any, path: str | Path, max_images: int = 12) -> Path:
    """Save the recogniser's mean image and first eigen-images side by side as one PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    eig = recognizer.eigen_images()[:max_images]
    imgs = [recognizer.reconstruct(None)] + list(eig)
    titles = ["mean"] + [f"e{i + 1}" for i in range(len(eig))]
    fig, axes = plt.subplots(1, len(imgs), figsize=(1.8 * len(imgs), 2.0), squeeze=False)
    for ax, img, title in zip(axes[0], imgs, titles, strict=True):
        ax.imshow(img, cmap="gray")
        ax.set_title(title, fontsize=8)
        ax.axis("off")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return path


def plot_seds(
    model: Any,
    demos: Sequence[Any],
    path: str | Path,
    dt: float = 0.01,
    max_steps: int = 3000,
    tol: float | None = None,
    *,
    units: str = "",
    frame: str = "",
    label: str = "SEDS",
) -> Path:
    """Demonstrations (dots), streamlines of the learned field and reproductions from the demo starts,
    all **relative to each demonstration's own target** (the DS's frame: the target is the origin).

    The model was trained on positions relative to the targets, so a reproduction starts at
    ``start - target`` of its demonstration; demonstrations with different targets (the Katana's) are
    then drawn where the DS sees them instead of scattered around their absolute targets.

    Args:
        model: a DS with ``n_components`` (SEDS, LPV-DS; its ``attractor`` is the data frame's target).
        demos: demonstrations with ``pos`` (T, d) and ``target`` (d,).
        dt: reproduction time step [s]; max_steps: its length limit.
        tol: a reproduction stops this close to the target (data units); default 0.1 % of the largest
            start distance, so it does not depend on the units.
        units: position units for the axis labels (e.g. ``m``, ``mm``); frame: the data's frame name.
        label: the learner's name in the title (``SEDS``, ``LPV-DS``).

    2-D: one panel with streamlines; d > 2: the three axis-pair projections (no streamlines).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    att = np.asarray(model.attractor, dtype=float)
    rels = [np.asarray(d.pos, dtype=float) - np.asarray(d.target, dtype=float) for d in demos]
    starts = np.array([r[0] for r in rels])
    if tol is None:
        tol = 1e-3 * float(np.max(np.linalg.norm(starts, axis=1))) or 1e-9
    ro = model.rollout(starts + att, dt=dt, max_steps=max_steps, tol=tol)
    paths = [np.asarray(p) - att for p in ro.paths]
    allpos = np.vstack(rels + paths + [np.zeros((1, model.d))])
    lo, hi = allpos.min(axis=0), allpos.max(axis=0)
    pad = 0.1 * (hi - lo) + 1e-9
    lo, hi = lo - pad, hi + pad
    if model.d == 2:
        fig, ax = plt.subplots(figsize=(6, 5))
        gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], 60), np.linspace(lo[1], hi[1], 60))
        V = model.velocity(np.column_stack([gx.ravel(), gy.ravel()]) + att)
        ax.streamplot(gx, gy, V[:, 0].reshape(gx.shape), V[:, 1].reshape(gx.shape), color="0.7",
                      density=1.2, linewidth=0.6)
        panels = [(ax, 0, 1)]
    else:
        fig, axes = plt.subplots(1, 3, figsize=(14, 4.5), gridspec_kw={"wspace": 0.3})
        panels = [(axes[0], 0, 1), (axes[1], 0, 2), (axes[2], 1, 2)]
    names = "xyz" if model.d <= 3 else [f"x{i + 1}" for i in range(model.d)]
    unit = f" [{units}]" if units else ""
    for ax, i, j in panels:
        for n, r in enumerate(rels):
            ax.plot(r[:, i], r[:, j], "r.", ms=1.5, label="demonstrations" if n == 0 else None)
        for n, p in enumerate(paths):
            ax.plot(p[:, i], p[:, j], "b-", lw=1.2, label="reproductions" if n == 0 else None)
        ax.plot(starts[:, i], starts[:, j], "ko", ms=4, mfc="none")
        ax.plot(0.0, 0.0, "k*", ms=12, label="target (origin)")
        ax.set_xlim(lo[i], hi[i])
        ax.set_ylim(lo[j], hi[j])
        ax.set_xlabel(f"{names[i]} - target {names[i]}{unit}")
        ax.set_ylabel(f"{names[j]} - target {names[j]}{unit}")
        ax.grid(alpha=0.3)
    panels[0][0].legend(loc="best", fontsize=8)
    frame_txt = f", {frame} frame axes" if frame else ""
    fig.suptitle(f"{label} (K = {model.n_components}): positions relative to each demonstration's target{frame_txt}",
                 fontsize=10)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


__all__ = ["plot_seds", "save_eigen_images"]
