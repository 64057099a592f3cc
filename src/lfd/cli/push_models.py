"""``lfd train-push``: learn where an object ends up after a push (the study's chapter 4).

Writes, under ``--out`` (default ``data/models/push/<features>_<model>[_universal]``): per dataset (or
``universal/``) ``model.h5`` (``lfd.io.push_models``), ``arrows.png``, ``learning_curve.png``,
``residuals.png``, and one ``metrics.json`` with every figure.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from lfd.cli.app import app


@app.command("train-push")
def train_push_cmd(
    datasets: Annotated[list[Path], typer.Argument(help="push dataset files (pushes.h5 of lfd collect pushes)")],
    features: Annotated[str, typer.Option(help="phi0|phi1|phi2|phi3|push-frame|push-frame-yaw (push-frame + "
                                          "the push direction relative to the object's vision yaw)")] = "phi1",
    model: Annotated[str, typer.Option(help="linear|knn|gbr|gp")] = "linear",
    universal: Annotated[bool, typer.Option("--universal", help="one model over all datasets with one-hot "
                                            "object/surface features")] = False,
    distance: Annotated[str, typer.Option(help="push length as an input: auto (if the lengths vary)|yes|no")] = "auto",
    pool: Annotated[bool, typer.Option("--pool", help="one model per object and surface over all its files (e.g. "
                                       "long pushes, short pushes and nudges); the length range is recorded")] = False,
    fit_on: Annotated[str, typer.Option("--fit-on", help="the saved model's training pushes: train (the scored "
                                        "80 % split) or all (every push, after scoring on the split)")] = "train",
    seed: Annotated[int, typer.Option(help="split, cross-validation and estimator seed")] = 0,
    folds: Annotated[int, typer.Option(help="cross-validation folds")] = 5,
    out: Annotated[Path | None, typer.Option(help="output folder [default: data/models/push/<features>_<model>"
                                             "[_universal]]")] = None,
) -> None:
    """Train a push-effect model per dataset (or one universal model), score it against the baselines
    (random, no motion, linear extrapolation, mean travel) on a seeded 80:20 split and k-fold CV, and
    write the model file, figures and metrics.json."""
    from rich.console import Console
    from rich.table import Table

    from lfd.paths import default_data_dir
    from lfd.tasks.ur10.training import STUDY_TEST_RMSE, TrainPushConfig, train_push, write_outputs

    config = TrainPushConfig(tuple(str(p) for p in datasets), features=features, model=model, universal=universal,
                             seed=seed, folds=folds, distance=distance, pool=pool, fit_on=fit_on).validate()
    if out is not None:
        from lfd.validation import check_out_folder

        check_out_folder(out)
    out_dir = out or default_data_dir() / "models" / "push" / (f"{features}_{model}" + ("_universal" if universal
                                                                                        else ""))
    console = Console(width=None if Console().is_terminal else 140)
    with console.status("training") as status:
        results = train_push(config, progress=lambda key: status.update(f"training {key}"))
        status.update("writing figures")
        write_outputs(results, config, out_dir)
    for r in results:
        m = r.metrics
        c = m["counts"]
        console.print(f"[bold]{r.key}[/]: {len(r.train)} train / {len(r.test)} test pushes (of {c['trials']} "
                      f"trials: {c['skipped']} skipped, {c['toppled']} toppled, {c['stuck']} stuck, "
                      f"{c['no_vision']} unseen left out); mean travel {m['mean_travel_m'] * 100:.1f} cm")
        t = Table("RMSE [m]", "X train", "Y train", "comb. train", "X test", "Y test", "comb. test",
                  f"CV ({config.folds}-fold)")
        rows = [(m["model"], m["train"], m["test"], m["cv"])]
        for key, bases in m["baselines"].items():
            for name, b in bases.items():
                rows.append((f"{name}" + (f" ({key})" if r.key == "universal" else ""), b["train"], b["test"], b["cv"]))
        for name, tr, te, cv in rows:
            t.add_row(name, f"{tr['rmse_x']:.4f}", f"{tr['rmse_y']:.4f}", f"{tr['rmse']:.4f}", f"{te['rmse_x']:.4f}",
                      f"{te['rmse_y']:.4f}", f"{te['rmse']:.4f}", f"{cv['rmse']:.4f} +- {cv['rmse_std']:.4f}")
        for key in m["baselines"]:
            if key in STUDY_TEST_RMSE:
                s = STUDY_TEST_RMSE[key]
                t.add_row(f"study ({key})", "", "", "", "", "", f"{s['model']:.4f} (extrap. {s['extrapolation']:.4f})",
                          "")
        console.print(t)
        te = m["test"]
        extra = f"; within 2 sigma {te['within_2sigma'] * 100:.0f}%" if "within_2sigma" in te else ""
        console.print(f"test: beats extrapolation on {te['beats_extrapolation'] * 100:.0f}% of pushes, error / push "
                      f"length {te['err_per_push_length']:.2f}, error / travel {te['err_per_travel']:.2f}{extra}")
    from lfd.cli.progress import print_wrote

    print_wrote([out_dir / r.key / "model.h5" for r in results] + [out_dir / "metrics.json"], console=console)
