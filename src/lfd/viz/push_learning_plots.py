"""The learning curve of ``lfd learn-pushing``: success and pushes per direct-line count against experience."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def plot_learning_curve(doc: dict[str, Any], path: str | Path, window: int = 5) -> Path:
    """PNG of a campaign's ``learning_curve.json`` document: per goal (x: pushes of experience before it) whether
    it was reached by ground truth, the running share over ``window`` goals, and pushes / direct-line count."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = doc["goals"]
    x = np.array([r["experience_before"] for r in rows], dtype=float)
    hit = np.array([bool(r["reached_true"]) for r in rows], dtype=float)
    ratio = np.array([r["pushes"] / r["direct_line"] if r.get("direct_line") else np.nan for r in rows])
    run = np.array([hit[max(0, i - window + 1):i + 1].mean() for i in range(len(hit))])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    a1.plot(x, hit, "o", color="tab:green", alpha=0.5, label="goal reached (ground truth)")
    a1.plot(x, run, "-", color="tab:green", label=f"share over the last {window} goals")
    a1.set_ylim(-0.05, 1.05)
    a1.set_ylabel("reached within tolerance")
    a1.legend(loc="lower right", fontsize=8)
    a2.plot(x, ratio, "o-", color="tab:blue")
    a2.axhline(1.0, color="0.5", lw=0.8, ls="--")
    a2.set_ylabel("pushes / direct-line count")
    a2.set_xlabel("pushes of experience before the goal")
    c = doc["config"]
    fig.suptitle(f"learning by doing: the {c['object']} on {c['surface']}, {len(rows)} goals")
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def plot_campaigns(docs: dict[str, dict[str, Any]], path: str | Path, window: int = 5) -> Path:
    """PNG comparing campaigns (label -> ``learning_curve.json`` document) over the same goals: the running share
    reached over ``window`` goals and the pushes / direct-line count, per goal, against the pushes of the object's
    own experience before it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    title = ""
    for label, doc in docs.items():
        rows = doc["goals"]
        x = np.array([r["experience_before"] for r in rows], dtype=float)
        hit = np.array([bool(r["reached_true"]) for r in rows], dtype=float)
        run = np.array([hit[max(0, i - window + 1):i + 1].mean() for i in range(len(hit))])
        ratio = np.array([r["pushes"] / r["direct_line"] if r.get("direct_line") else np.nan for r in rows])
        (line,) = a1.plot(x, run, "o-", ms=3, label=f"{label}: {int(hit.sum())}/{len(rows)}")
        a2.plot(x, ratio, "o-", ms=3, color=line.get_color())
        c = doc["config"]
        title = f"the {c['object']} on {c['surface']}, seed {c['seed']}: {len(rows)} goals"
    a1.set_ylim(-0.05, 1.05)
    a1.set_ylabel(f"share reached, last {window} goals")
    a1.legend(loc="upper left", fontsize=8)
    a2.axhline(1.0, color="0.5", lw=0.8, ls="--")
    a2.set_ylabel("pushes / direct-line count")
    a2.set_xlabel("pushes of the object's own experience before the goal")
    fig.suptitle(title)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


__all__ = ["plot_campaigns", "plot_learning_curve"]
