"""``lfd train-seds`` and ``lfd eval-seds``: learn a stable DS from demonstrations and evaluate it."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from lfd.cli.app import app
from lfd.errors import InvalidInputError

#: ``lfd.learn.seds.DEFAULT_MARGIN`` (not imported here: ``lfd --help`` must not load scipy; a test checks).
DEFAULT_MARGIN = 0.05


@app.command("train-seds")
def train_seds(
    demos: Annotated[list[Path], typer.Option("--demos", help="demonstration files or folders (.mat/.h5/.csv)")],
    K: Annotated[int | None, typer.Option("--K", help="number of Gaussians (default: --select-k bic)")] = None,
    select_k: Annotated[str, typer.Option("--select-k", help="criterion when --K is not given: bic|aic")] = "bic",
    objective: Annotated[str, typer.Option(help="mse|likelihood")] = "mse",
    max_iter: Annotated[int, typer.Option("--max-iter", help="L-BFGS iterations")] = 300,
    trials: Annotated[int, typer.Option(help="random initialisations; the best is kept")] = 1,
    seed: Annotated[int, typer.Option(help="random seed")] = 0,
    step: Annotated[int, typer.Option(help="use every step-th sample")] = 1,
    margin: Annotated[float, typer.Option(help="contraction margin relative to the data's rate "
                                          "rms|xdot| / rms|x| (the library default)")] = DEFAULT_MARGIN,
    min_rate: Annotated[float | None, typer.Option(
        "--min-rate", help="minimum contraction rate [1/s] in physical units: |x(t)| <= |x(0)| exp(-rate t), so "
        "the DS arrives within ln(|x0|/tol)/rate seconds (default: the relative margin alone)")] = None,
    trim_rest: Annotated[float | None, typer.Option(
        "--trim-rest", help="drop each demo's resting start/end: samples before its speed first exceeds, "
        "and after it last exceeds, this fraction of its peak speed (the final sample is kept)")] = None,
    out: Annotated[Path, typer.Option(help="model file (HDF5); <stem>.png and the metrics (metrics.json, or "
                                      "<stem>_metrics.json if the folder holds other models) go next to it")] = Path(
        "seds_model.h5"),
) -> None:
    """Train SEDS (hard stability constraint) and write the model, its metrics and a plot.

    The metrics go to ``metrics.json`` next to the model when it is the only SEDS model of its folder,
    else to ``<stem>_metrics.json`` (e.g. ``seds_pick_metrics.json`` and ``seds_place_metrics.json``
    in ``data/models/``); a ``metrics.json`` left there by another model is renamed to that model's
    ``<stem>_metrics.json``, so training one model never overwrites another's figures.
    """
    from rich.progress import Progress

    from lfd.io.demos import load_demos, stack_demos
    from lfd.io.metrics import write_metrics
    from lfd.learn.seds import OBJECTIVES, choose_k, fit_seds
    from lfd.viz.learn_plots import plot_seds

    if objective not in OBJECTIVES:
        raise InvalidInputError(f"--objective: expected one of {list(OBJECTIVES)}, got {objective!r}")
    if select_k not in ("bic", "aic"):
        raise InvalidInputError(f"--select-k: expected one of ['aic', 'bic'], got {select_k!r}")
    if trials < 1:
        raise InvalidInputError(f"--trials: expected >= 1, got {trials}")
    loaded = load_demos(demos)
    X, Xd, att = stack_demos(loaded, step=step, trim_rest=trim_rest)
    if K is None:
        K = choose_k(X, Xd, k_max=15, criterion=select_k, seed=seed)
        typer.echo(f"K = {K} (GMM-{select_k.upper()})")
    runs = []
    with Progress(transient=True) as progress:
        task = progress.add_task(f"SEDS K={K} {objective}", total=trials)
        for i in range(trials):
            r = fit_seds(X, Xd, K, objective=objective, max_iter=max_iter, seed=seed + i, margin=margin,
                         attractor=att, min_rate=min_rate)
            runs.append(r)
            progress.console.print(f"trial {i + 1}/{trials} (seed {seed + i}): final error {r.final_error:.6g} "
                                   f"rmse {r.rmse:.4g} iterations {r.iterations} time {r.time_s:.2f}s")
            progress.advance(task)
    best = min(runs, key=lambda r: r.final_error)
    model = best.model
    model.metadata["trials"] = trials
    if trim_rest is not None:
        model.metadata["trim_rest"] = float(trim_rest)
    out.parent.mkdir(parents=True, exist_ok=True)
    model.save(out)
    units, frame = _units_and_frame(demos)
    png = plot_seds(model, loaded, out.with_suffix(".png"), units=units, frame=frame)
    metrics = {"K": K, "objective": objective, "seed": best.seed, "final_error": best.final_error,
               "rmse_train": best.rmse, "iterations": best.iterations, "time_s": best.time_s,
               "max_eig": best.max_eig, "margin": margin, "min_rate": min_rate,
               "contraction_rate_per_s": best.contraction_rate, "trim_rest": trim_rest,
               "trial_errors": [r.final_error for r in runs],
               "n_demos": len(loaded), "n_samples": len(X), "model": out, "plot": png}
    mpath = write_metrics(metrics_path(out), metrics)
    typer.echo(f"best trial seed {best.seed}: final error {best.final_error:.6g}, max eig {best.max_eig:.4g}, "
               f"guaranteed contraction rate {best.contraction_rate:.4g} /s")
    typer.echo(f"wrote {out}, {png}, {mpath}")


def _units_and_frame(paths: list[Path]) -> tuple[str, str]:
    """``units`` and ``frame`` attrs of the first HDF5 demonstration file among ``paths`` ("" if none)."""
    import h5py

    files = [f for p in paths for f in ([p] if p.is_file() else sorted(p.glob("*.h5")) if p.is_dir() else [])]
    for f in files:
        if f.suffix != ".h5":
            continue
        try:
            with h5py.File(f, "r") as h:
                vals = [h.attrs.get(k, "") for k in ("units", "frame")]
        except OSError:
            continue
        units, frame = (v.decode() if isinstance(v, bytes) else str(v) for v in vals)
        return units, frame
    return "", ""


def _is_seds_model(path: Path) -> bool:
    import h5py

    from lfd.learn.seds import SCHEMA

    try:
        with h5py.File(path, "r") as f:
            schema = f.attrs.get("model", "")  # SEDSModel.save's schema tag
    except OSError:
        return False
    return (schema.decode() if isinstance(schema, bytes) else str(schema)) == SCHEMA


def metrics_path(model_file: Path) -> Path:
    """Where ``lfd train-seds`` writes the metrics of ``model_file``: ``metrics.json`` in its folder if no
    other SEDS model is there, else ``<stem>_metrics.json``. In the second case a ``metrics.json`` of
    another model of the folder (its ``model`` entry) is renamed to that model's ``<stem>_metrics.json``,
    and one of this model's is removed (superseded)."""
    folder = model_file.parent
    others = [p for p in folder.glob("*.h5") if p.name != model_file.name and _is_seds_model(p)]
    if not others:
        return folder / "metrics.json"
    shared = folder / "metrics.json"
    if shared.is_file():
        try:
            owner = Path(str(json.loads(shared.read_text()).get("model", ""))).name
        except (OSError, ValueError, AttributeError):
            owner = ""
        if owner == model_file.name:
            shared.unlink()
        elif owner and (folder / owner).is_file():
            shared.replace(folder / f"{Path(owner).stem}_metrics.json")
    return folder / f"{model_file.stem}_metrics.json"


@app.command("eval-seds")
def eval_seds(
    model_path: Annotated[Path, typer.Argument(help="SEDS model file (HDF5)")],
    demos: Annotated[list[Path], typer.Option("--demos", help="demonstration files or folders")],
    as_json: Annotated[bool, typer.Option("--json", help="print JSON only")] = False,
    step: Annotated[int, typer.Option(help="use every step-th sample")] = 1,
    n_random: Annotated[int, typer.Option("--n-random", help="random starts for converged_fraction")] = 100,
    seed: Annotated[int, typer.Option(help="random seed of the random starts")] = 0,
) -> None:
    """RMSE, e_dot, DTWD (PROTOCOL.md), max eigenvalue and converged fraction of a model on demos."""
    import numpy as np

    from lfd.io.demos import load_demos
    from lfd.learn.metrics import converged_fraction, evaluate_ds, random_starts
    from lfd.learn.seds import SEDSModel

    model = SEDSModel.load(model_path)
    loaded = [d.subsample(step) for d in load_demos(demos)]
    if loaded[0].dim != model.d:
        raise InvalidInputError(f"demos are {loaded[0].dim}-D but the model is {model.d}-D")
    ev = evaluate_ds(model, [(d.pos - d.target + model.attractor, d.vel) for d in loaded])
    rng = np.random.default_rng(seed)
    pts = np.vstack([d.pos for d in loaded])
    starts = np.vstack([np.array([d.pos[0] for d in loaded]), random_starts(pts, n_random, rng)])
    frac = converged_fraction(model, starts)
    result = {"rmse": ev.rmse, "edot": ev.edot, "dtwd": ev.dtwd, "max_eig": model.check_stability(False),
              "converged_fraction": frac}
    if as_json:
        typer.echo(json.dumps(result))
    else:
        for k, v in result.items():
            typer.echo(f"{k:>20s}: {v:.6g}")
