"""``lfd train-seds`` and ``lfd eval-seds``: learn a stable DS (SEDS or LPV-DS) from demonstrations and
evaluate it."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from lfd.cli.app import app
from lfd.errors import InvalidInputError
from lfd.validation import check_choice

if TYPE_CHECKING:

    pass

#: ``lfd.learn.seds.DEFAULT_MARGIN`` (not imported here: ``lfd --help`` must not load scipy; a test checks).
DEFAULT_MARGIN = 0.05
#: ``lfd.learn.lpvds`` defaults (same reason): stiffness bound, speed cap, heading weight.
DEFAULT_MAX_RATE, DEFAULT_SPEED_FACTOR, DEFAULT_DIRECTION_WEIGHT = 10.0, 1.5, 0.5


@app.command("train-seds")
def train_seds(
    demos: Annotated[list[Path], typer.Option("--demos", help="demonstration files or folders (.mat/.h5/.csv)")],
    method: Annotated[str, typer.Option(help="seds (GMM over [x; xdot], A_k + A_k^T < 0) | lpvds (LPV-DS with a "
                                        "learned Lyapunov matrix P, A_k^T P + P A_k < 0) | clfds (a mixture field "
                                        "corrected to decrease a learned WSAQF Lyapunov function)")] = "seds",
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
    gating: Annotated[str | None, typer.Option(
        help="lpvds/clfds: gating mixture on positions + heading (pc), positions (em), or a Dirichlet-process "
        "mixture over position and heading with K inferred (damm) [default: pc for lpvds, damm for clfds]")] = None,
    max_rate: Annotated[float, typer.Option("--max-rate", help="lpvds: stiffness bound relative to the data's rate "
                                            "rms|xdot| / rms|x|")] = DEFAULT_MAX_RATE,
    speed_factor: Annotated[float | None, typer.Option(
        "--speed-factor", help="speed cap as a multiple of the fastest demonstrated speed (0: no cap; default "
        f"{DEFAULT_SPEED_FACTOR} for lpvds, no cap for seds)")] = None,
    direction_weight: Annotated[float, typer.Option("--direction-weight", help="lpvds: heading weight of the pc "
                                                    "gating")] = DEFAULT_DIRECTION_WEIGHT,
    out: Annotated[Path, typer.Option(help="model file (HDF5); <stem>.png and the metrics (metrics.json, or "
                                      "<stem>_metrics.json if the folder holds other models) go next to it")] = Path(
        "seds_model.h5"),
) -> None:
    """Train SEDS or LPV-DS (stability by construction) and write the model, its metrics and a plot.

    ``--method lpvds`` picks K by BIC inside the learner when ``--K`` is not given (``--select-k bic`` only);
    ``--objective``, ``--max-iter`` and ``--trials`` are SEDS options (LPV-DS's fit is a convex solve: one trial).

    The metrics go to ``metrics.json`` next to the model when it is the only SEDS model of its folder,
    else to ``<stem>_metrics.json`` (e.g. ``seds_pick_metrics.json`` and ``seds_place_metrics.json``
    in ``data/models/``); a ``metrics.json`` left there by another model is renamed to that model's
    ``<stem>_metrics.json``, so training one model never overwrites another's figures.
    """
    from lfd.cli.progress import print_wrote, progress
    from lfd.io.demos import load_demos, stack_demos
    from lfd.io.metrics import write_metrics
    from lfd.learn.learners import DSTrainOptions, get_learner
    from lfd.viz.learn_plots import plot_seds

    learner = get_learner(method)
    options = DSTrainOptions(K=K, seed=seed, margin=margin, min_rate=min_rate, speed_factor=speed_factor,
                             select_k=select_k, objective=objective, max_iter=max_iter, trials=trials, gating=gating,
                             max_rate=max_rate, direction_weight=direction_weight)
    learner.check(options)
    _check_common(step=step, max_iter=max_iter, margin=margin, min_rate=min_rate, trim_rest=trim_rest,
                  K=K, gating=gating, direction_weight=direction_weight)
    _check_out(out)
    loaded = load_demos(demos)
    X, Xd, att = stack_demos(loaded, step=step, trim_rest=trim_rest)
    units, frame = _units_and_frame(demos)
    with progress(f"{learner.label} K={'auto' if K is None else K}") as report:
        fit = learner.fit(X, Xd, att, options, report=report.print)
    model = fit.model
    if trim_rest is not None:
        model.metadata["trim_rest"] = float(trim_rest)
    out.parent.mkdir(parents=True, exist_ok=True)
    model.save(out)
    png = plot_seds(model, loaded, out.with_suffix(".png"), units=units, frame=frame, label=learner.label)
    metrics = {**fit.metrics, "trim_rest": trim_rest, "n_demos": len(loaded), "n_samples": len(X), "model": out,
               "plot": png}
    mpath = write_metrics(metrics_path(out), metrics)
    typer.echo(fit.summary)
    print_wrote([out, png, mpath])


#: ``lfd.learn.lpvds.GATINGS`` (not imported here, as above; a test checks they agree).
GATINGS = ("pc", "em", "damm")


def _check_common(*, step: int, max_iter: int = 1, margin: float = DEFAULT_MARGIN, min_rate: float | None = None,
                  trim_rest: float | None = None, K: int | None = None, gating: str | None = None,
                  direction_weight: float = DEFAULT_DIRECTION_WEIGHT) -> None:
    """Refuse out-of-range training/evaluation options before any work (one clear message each)."""
    from lfd.validation import check_number

    check_number(step, "--step", minimum=1, integer=True, unit="every step-th sample")
    check_number(max_iter, "--max-iter", minimum=1, integer=True)
    check_number(margin, "--margin", minimum=0, min_open=True, unit="relative to the data's rate")
    if min_rate is not None:
        check_number(min_rate, "--min-rate", minimum=0, min_open=True, unit="1/s")
    if trim_rest is not None:
        check_number(trim_rest, "--trim-rest", minimum=0, maximum=1, min_open=True, max_open=True,
                     unit="fraction of the peak speed")
    if K is not None:
        check_number(K, "--K", minimum=1, integer=True, unit="Gaussians")
    if gating is not None:
        check_choice(gating, GATINGS, "--gating", plural="gatings")
    check_number(direction_weight, "--direction-weight", minimum=0)


def _check_out(out: Path) -> None:
    """The model file must be an ``.h5`` path that is not a folder and not another kind of file."""
    from lfd.learn.dynamical_system import is_ds_file
    from lfd.validation import check_out_file

    check_out_file(out, (".h5", ".hdf5"))
    if out.exists() and not is_ds_file(out):
        raise InvalidInputError(f"--out '{out}' exists and is not a DS model file; refusing to overwrite it")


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


def _other_kind_of_hdf5(path: Path) -> bool:
    """A readable HDF5 file that is not a DS model (an unreadable one is reported by the loader)."""
    import h5py

    from lfd.learn.dynamical_system import is_ds_file

    return path.is_file() and h5py.is_hdf5(path) and not is_ds_file(path)


def not_a_ds_model(path: Path, option: str = "") -> str:
    """The message refusing ``path`` as a DS model: what it is (unreadable HDF5, another model tag, other data)
    and what was expected."""
    import h5py

    from lfd.learn.dynamical_system import model_kind

    try:
        with h5py.File(path, "r"):
            pass
        tag = model_kind(path)
        found = f"model tag {tag!r}" if tag else "an HDF5 file without a DS model tag"
    except OSError as exc:
        found = f"not a readable HDF5 file: {exc}"
    return (f"{option + ' ' if option else ''}{path} is not a DS model file ({found}); expected a SEDS, LPV-DS or "
            "CLF-DS model, as `lfd train-seds` writes")


def metrics_path(model_file: Path) -> Path:
    """Where ``lfd train-seds`` writes the metrics of ``model_file``: ``metrics.json`` in its folder if no
    other DS model (SEDS or LPV-DS) is there, else ``<stem>_metrics.json``. In the second case a ``metrics.json`` of
    another model of the folder (its ``model`` entry) is renamed to that model's ``<stem>_metrics.json``,
    and one of this model's is removed (superseded)."""
    folder = model_file.parent
    from lfd.learn.dynamical_system import is_ds_file

    others = [p for p in folder.glob("*.h5") if p.name != model_file.name and is_ds_file(p)]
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
    model_path: Annotated[Path, typer.Argument(help="SEDS or LPV-DS model file (HDF5)")],
    demos: Annotated[list[Path], typer.Option("--demos", help="demonstration files or folders")],
    as_json: Annotated[bool, typer.Option("--json", help="print JSON only")] = False,
    step: Annotated[int, typer.Option(help="use every step-th sample")] = 1,
    n_random: Annotated[int, typer.Option("--n-random", help="random starts for converged_fraction")] = 100,
    seed: Annotated[int, typer.Option(help="random seed of the random starts")] = 0,
    arrive_tol: Annotated[float, typer.Option(
        "--arrive-tol", help="converged = the rollout ends within this fraction of the data's scale (the largest "
        "demonstrated start distance to the target)")] = 0.02,
    dtw_tol: Annotated[float, typer.Option(
        "--dtw-tol", help="DTWD rollouts stop within this fraction of the data's scale")] = 0.002,
) -> None:
    """RMSE, e_dot, DTWD (docs/reference/protocol.md), max eigenvalue, converged fraction and speed multiple
    (largest speed over the 20%-enlarged box / fastest demonstrated speed) of a SEDS or LPV-DS model on demos.

    Tolerances are relative to the data's scale (the largest start distance to the target over the demos),
    so the same options judge data in metres and in millimetres alike."""
    import numpy as np

    from lfd.io.demos import load_demos
    from lfd.learn.dynamical_system import is_ds_file, load_ds, model_kind, speed_ratio
    from lfd.learn.metrics import converged_fraction, data_scale, evaluate_ds, random_starts

    _check_common(step=step)
    from lfd.validation import check_number

    check_number(n_random, "--n-random", minimum=0, integer=True, unit="random starts")
    for name, tol in (("--arrive-tol", arrive_tol), ("--dtw-tol", dtw_tol)):
        check_number(tol, name, minimum=0, maximum=1, min_open=True, max_open=True, unit="fraction of the data's scale")
    if _other_kind_of_hdf5(model_path):
        raise InvalidInputError(not_a_ds_model(model_path))
    if model_path.is_file() and not is_ds_file(model_path):
        raise InvalidInputError(not_a_ds_model(model_path))
    model = load_ds(model_path)
    loaded = [d.subsample(step) for d in load_demos(demos)]
    if loaded[0].dim != model.d:
        raise InvalidInputError(f"--demos {', '.join(map(str, demos))}: the demonstrations are {loaded[0].dim}-D but "
                                f"the model {model_path} is {model.d}-D; expected demonstrations of the model's "
                                "dimension")
    scale = data_scale([d.pos for d in loaded], [d.target for d in loaded])
    ev = evaluate_ds(model, [(d.pos - d.target + model.attractor, d.vel) for d in loaded], tol=dtw_tol * scale)
    rng = np.random.default_rng(seed)
    rel = [d.pos - d.target + model.attractor for d in loaded]  # in the model's frame, as evaluate_ds
    pts = np.vstack(rel)
    starts = np.vstack([np.array([r[0] for r in rel]), random_starts(pts, n_random, rng)])
    frac = converged_fraction(model, starts, tol=arrive_tol * scale)
    pts_rel = np.vstack([d.pos - d.target for d in loaded]) + model.attractor
    speeds = np.concatenate([np.linalg.norm(d.vel, axis=1) for d in loaded])
    result = {"rmse": ev.rmse, "edot": ev.edot, "dtwd": ev.dtwd, "max_eig": model.check_stability(False),
              "converged_fraction": frac, "speed_multiple": speed_ratio(model, pts_rel, speeds),
              "scale": scale, "arrive_tol": arrive_tol * scale, "dtw_tol": dtw_tol * scale}
    if as_json:
        typer.echo(json.dumps({"model": model_kind(model_path), **result}))
    else:
        typer.echo(f"{'model':>20s}: {model_kind(model_path)}")
        for k, v in result.items():
            typer.echo(f"{k:>20s}: {v:.6g}")
