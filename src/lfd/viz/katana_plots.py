"""The Katana stages' figures: demonstrations, a DS run against its simulation, recognition results."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from lfd.viz.trajectory import trajectory_figure


def plot_demos(demos: list[Any], path: str | Path, title: str = "") -> Path:
    """PNG: the demonstrations in 3-D (tool position, base frame) and per axis against time, with
    the hand's intended paths dashed and the targets marked.

    ``demos``: :class:`~lfd.tasks.katana.demo_recording.Demonstration` objects (``t``, ``pos``, ``hand``,
    ``target``, ``task``, ``frame``)."""
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax3, axes = trajectory_figure()
    colors = plt.cm.viridis(np.linspace(0, 0.9, max(len(demos), 1)))
    for i, (demo, c) in enumerate(zip(demos, colors, strict=False)):
        ax3.plot(*demo.pos.T, color=c, label=f"demo {i}")
        ax3.plot(*demo.hand.T, color=c, ls="--", lw=0.8)
        ax3.scatter(*demo.pos[0], color=c, marker="o", s=15)
        ax3.scatter(*demo.target, color="r", marker="x", s=30)
        for k, ax in enumerate(axes):
            ax.plot(demo.t, demo.pos[:, k], color=c)
            ax.plot(demo.t, demo.hand[:, k], color=c, ls="--", lw=0.8)
    frame = demos[0].frame if demos else ""
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.set_title(title or f"{demos[0].task if demos else ''} demonstrations ({frame} frame)")
    ax3.legend(fontsize=7, loc="upper left")
    for k, ax in enumerate(axes):
        ax.set_ylabel(f"{'xyz'[k]} [m]")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]  (solid: recorded tool, dashed: teacher's intended path)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_ds_run(run: Any, demos_rel: list[np.ndarray], simulated: np.ndarray, path: str | Path,
             title: str = "") -> Path:
    """PNG comparing the executed trajectory with the demonstrations (shifted to this run's target)
    and the model's own simulated reproduction: 3-D and per axis against time.

    ``run``: a :class:`~lfd.tasks.katana.ds.loop.DSRun` (``t``, ``pos``, ``target``, ``target_t``,
    ``frame``, ``final_error_m``); ``demos_rel``: (T, 3) [m] relative to their targets; ``simulated``: (T, 3)."""
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax3, axes = trajectory_figure()
    tgt0 = run.target_t[0]
    for i, rel in enumerate(demos_rel):
        p = rel + tgt0
        ax3.plot(*p.T, color="0.6", lw=0.8, label="demonstrations (at this target)" if i == 0 else None)
        tt = np.arange(len(p)) * 0.01
        for k, ax in enumerate(axes):
            ax.plot(tt, p[:, k], color="0.6", lw=0.8)
    ts = np.arange(len(simulated)) * 0.01
    ax3.plot(*simulated.T, color="tab:blue", ls="--", label="DS simulation")
    ax3.plot(*run.pos.T, color="tab:red", label="executed (measured tool)")
    ax3.scatter(*run.target, color="k", marker="x", s=40, label="target")
    if not np.allclose(run.target_t[0], run.target):
        ax3.scatter(*run.target_t[0], color="0.3", marker="+", s=40, label="first target")
    for k, ax in enumerate(axes):
        ax.plot(ts, simulated[:, k], color="tab:blue", ls="--")
        ax.plot(run.t, run.pos[:, k], color="tab:red")
        ax.plot(run.t, run.target_t[:, k], color="k", lw=0.6, ls=":")
        ax.set_ylabel(f"{'xyz'[k]} [m]")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.set_title(title or f"DS execution ({run.frame} frame): final error {run.final_error_m * 1000:.2f} mm")
    ax3.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_confusion(cm: np.ndarray, classes: list[str], path: Path) -> None:
    """PNG of a recognition confusion matrix (rows: true classes, columns: predicted, + ``unknown``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = [*classes, "unknown"]
    fig, ax = plt.subplots(figsize=(1.2 * len(cols) + 2, 0.9 * len(classes) + 2))
    ax.imshow(cm, cmap="Blues")
    for i in range(cm.shape[0]):
        for j in range(cm.shape[1]):
            ax.text(j, i, str(cm[i, j]), ha="center", va="center")
    ax.set_xticks(range(len(cols)), [c.replace("block_", "") for c in cols], rotation=30)
    ax.set_yticks(range(len(classes)), [c.replace("block_", "") for c in classes])
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_pca(rec: Any, folder: Path) -> None:
    """``eigen_images.png`` and ``cumulative_energy.png`` of a trained recognition (its ``recognizer``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    try:
        from lfd.viz.learn_plots import save_eigen_images

        save_eigen_images(rec.recognizer, folder / "eigen_images.png")
    except ImportError:
        ev = rec.recognizer.eigen_images()
        fig, axes = plt.subplots(1, len(ev), figsize=(2 * len(ev), 2), squeeze=False)
        for a, e in zip(axes[0], ev, strict=True):
            a.imshow(e, cmap="gray")
            a.axis("off")
        fig.savefig(folder / "eigen_images.png", dpi=100)
        plt.close(fig)
    lam = rec.recognizer.eigenvalues_
    cum = np.cumsum(lam) / lam.sum()
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot(np.arange(1, len(cum) + 1), cum, "o-", ms=3)
    ax.axhline(rec.recognizer.energy, color="r", ls="--", label=f"threshold {rec.recognizer.energy:.2f}")
    ax.axvline(rec.recognizer.n_components, color="g", ls=":", label=f"k = {rec.recognizer.n_components}")
    ax.set_xlabel("number of eigen-images")
    ax.set_ylabel("cumulative energy")
    ax.legend()
    fig.tight_layout()
    fig.savefig(folder / "cumulative_energy.png", dpi=100)
    plt.close(fig)


__all__ = ["plot_confusion", "plot_demos", "plot_ds_run", "plot_pca"]
