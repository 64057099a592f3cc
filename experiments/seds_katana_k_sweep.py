"""The practical's exercise 2 on the simulated Katana demonstrations: effect of K and of the objective.

For the pick and the place demonstrations (``data/demos/<task>.h5``, recorded with
``lfd collect demos``; recorded here with the default seed if missing), for K = 1..6 and both
objectives (``mse``, ``likelihood``), SEDS is trained 3 times from random initialisations on all
demonstrations but the held-out ones (default: the last 2), with the training settings of the docs'
``lfd train-seds`` commands (every 2nd sample, minimum contraction rate ``--min-rate`` 0.5 /s, library
default margin). Reported per (task, objective, K):

- the final estimation error of the best of the 3 trials (the practical's "final error"; the value of
  the objective in normalised units, so mse and likelihood values are not comparable with each other)
  and the mean over the trials;
- reproduction accuracy: the model's rollout from each held-out demonstration's start compared with
  that demonstration (DTW distance per sample [mm], positions relative to the target) and the same on
  the training demonstrations;
- the training time per trial [s];
- GMM-BIC on the normalised ``[x; xdot]`` (every 10th sample, as ``lfd train-seds --select-k bic``) for
  K = 1..6 and the K it picks.

Writes ``data/experiments/seds_katana_k_sweep/{table.md, metrics.json, k_sweep.png}`` and prints the
table. Run: ``python experiments/seds_katana_k_sweep.py [--trials 3] [--k-max 6] [--holdout 2]
[--min-rate 0.5] [--margin 0.05]`` (``--min-rate 0`` trains with the relative margin alone).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np


def reproduction_dtw_mm(model, demos) -> list[float]:
    """DTW distance per sample [mm] between each demonstration and the model's rollout from its start."""
    from lfd.learn.metrics import dtw_distance

    out = []
    for d in demos:
        rel = d.pos - d.target
        ro = model.rollout(rel[0] + model.attractor, dt=0.01, max_steps=3000, tol=1e-3)
        path = ro.paths[0] - model.attractor
        out.append(1000.0 * dtw_distance(path[::2], rel[::2]) / max(len(path[::2]), len(rel[::2])))
    return out


def bic_scores(demos, k_max: int, seed: int) -> dict[int, float]:
    from lfd.io.demos import stack_demos
    from lfd.learn.gmm import select_k

    X, Xd, _ = stack_demos(demos)
    sx = float(np.sqrt((X * X).sum(axis=1).mean()))
    sv = float(np.sqrt((Xd * Xd).sum(axis=1).mean()))
    Z = np.hstack([X / sx, Xd / sv])[::10]
    return select_k(Z, range(1, k_max + 1), "bic", seed=seed, reg_covar=1e-4).scores


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=3)
    parser.add_argument("--k-max", type=int, default=6)
    parser.add_argument("--holdout", type=int, default=2, help="last N demonstrations are held out")
    parser.add_argument("--max-iter", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--min-rate", type=float, default=0.5,
                        help="minimum contraction rate [1/s] (as lfd train-seds --min-rate); 0: none")
    parser.add_argument("--margin", type=float, default=0.05, help="relative contraction margin")
    parser.add_argument("--tasks", nargs="+", default=["pick", "place"])
    parser.add_argument("--out", type=Path, default=Path("data/experiments/seds_katana_k_sweep"))
    args = parser.parse_args()

    from lfd.io.demos import load_h5, stack_demos
    from lfd.io.metrics import write_metrics
    from lfd.learn.seds import fit_seds
    from lfd.paths import default_data_dir

    rows = []
    bic: dict[str, dict[int, float]] = {}
    for task in args.tasks:
        path = default_data_dir() / "demos" / f"{task}.h5"
        if not path.is_file():
            from lfd.robots.katana import KATANA
            from lfd.sim.cell import Cell
            from lfd.tasks.katana.demo_recording import collect_demos, katana_teaching_setup

            print(f"recording {path} (6 demonstrations, seed 0)")
            collect_demos(Cell.load("katana"), KATANA, katana_teaching_setup(task), 6, path, seed=0)
        demos, _ = load_h5(path)
        train, held = demos[: len(demos) - args.holdout], demos[len(demos) - args.holdout:]
        X, Xd, att = stack_demos(train, step=2)
        bic[task] = bic_scores(train, args.k_max, args.seed)
        for objective in ("mse", "likelihood"):
            for K in range(1, args.k_max + 1):
                runs = []
                for trial in range(args.trials):
                    t0 = time.perf_counter()
                    r = fit_seds(X, Xd, K, objective=objective, max_iter=args.max_iter, seed=args.seed + trial,
                                 attractor=att, margin=args.margin, min_rate=args.min_rate or None)
                    runs.append((r, time.perf_counter() - t0))
                best, _ = min(runs, key=lambda rt: rt[0].final_error)
                row = {
                    "task": task, "objective": objective, "K": K,
                    "final_error_best": best.final_error,
                    "final_error_mean": float(np.mean([r.final_error for r, _ in runs])),
                    "rmse_train_best": best.rmse,
                    "heldout_dtw_mm": float(np.mean(reproduction_dtw_mm(best.model, held))) if held else None,
                    "train_dtw_mm": float(np.mean(reproduction_dtw_mm(best.model, train))),
                    "time_s": float(np.mean([t for _, t in runs])),
                    "bic": bic[task][K],
                }
                rows.append(row)
                print(f"{task:5s} {objective:10s} K={K}: final error best {row['final_error_best']:.4g} "
                      f"(mean {row['final_error_mean']:.4g}), held-out DTW {row['heldout_dtw_mm']:.2f} mm, "
                      f"train DTW {row['train_dtw_mm']:.2f} mm, {row['time_s']:.2f} s/trial", flush=True)

    picked = {task: min(s, key=s.get) for task, s in bic.items()}
    best_heldout = {}
    for task in args.tasks:
        for objective in ("mse", "likelihood"):
            sub = [r for r in rows if r["task"] == task and r["objective"] == objective]
            best_heldout[f"{task}/{objective}"] = min(sub, key=lambda r: r["heldout_dtw_mm"])["K"]
    args.out.mkdir(parents=True, exist_ok=True)
    lines = ["| task | objective | K | final error (best of 3) | mean of 3 | held-out DTW [mm/sample] | "
             "train DTW [mm/sample] | time/trial [s] | GMM-BIC |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['task']} | {r['objective']} | {r['K']} | {r['final_error_best']:.4g} | "
                     f"{r['final_error_mean']:.4g} | {r['heldout_dtw_mm']:.2f} | {r['train_dtw_mm']:.2f} | "
                     f"{r['time_s']:.2f} | {r['bic']:.1f} |")
    lines.append("")
    lines.append("K picked by GMM-BIC: " + ", ".join(f"{t}: {k}" for t, k in picked.items()))
    lines.append("K with the best held-out reproduction: " + ", ".join(f"{t}: {k}" for t, k in best_heldout.items()))
    (args.out / "table.md").write_text("\n".join(lines) + "\n")
    write_metrics(args.out / "metrics.json", {"rows": rows, "bic_k": picked, "best_heldout_k": best_heldout,
                                              "trials": args.trials, "holdout": args.holdout,
                                              "max_iter": args.max_iter, "seed": args.seed,
                                              "min_rate": args.min_rate, "margin": args.margin})
    _plot(rows, args.tasks, args.out / "k_sweep.png")
    print("\n".join(lines))
    print(f"wrote {args.out}/table.md, metrics.json, k_sweep.png")


def _plot(rows, tasks, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(tasks), 3, figsize=(13, 3.6 * len(tasks)), squeeze=False)
    for i, task in enumerate(tasks):
        for objective, c in (("mse", "tab:blue"), ("likelihood", "tab:orange")):
            sub = [r for r in rows if r["task"] == task and r["objective"] == objective]
            ks = [r["K"] for r in sub]
            axes[i, 0].plot(ks, [r["final_error_best"] for r in sub], "o-", color=c, label=objective)
            axes[i, 1].plot(ks, [r["heldout_dtw_mm"] for r in sub], "o-", color=c, label=f"{objective} held-out")
            axes[i, 1].plot(ks, [r["train_dtw_mm"] for r in sub], "x--", color=c, label=f"{objective} train")
            axes[i, 2].plot(ks, [r["time_s"] for r in sub], "o-", color=c, label=objective)
        ax_b = axes[i, 0].twinx()
        sub = [r for r in rows if r["task"] == task and r["objective"] == "mse"]
        ax_b.plot([r["K"] for r in sub], [r["bic"] for r in sub], "s:", color="0.4", label="GMM-BIC")
        ax_b.set_ylabel("GMM-BIC")
        axes[i, 0].set_title(f"{task}: final error (best of 3)")
        axes[i, 0].set_yscale("symlog")
        axes[i, 1].set_title(f"{task}: reproduction DTW [mm/sample]")
        axes[i, 2].set_title(f"{task}: training time per trial [s]")
        for ax in axes[i]:
            ax.set_xlabel("K")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
