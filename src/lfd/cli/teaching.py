"""``lfd collect demos`` (kinesthetic teaching in simulation) and ``lfd run-ds`` (the practical's DSTest).

Default files (under ``$LFD_DATA`` or ``./data``): demonstrations ``demos/<task>.h5``, SEDS models
``models/seds_<task>.h5`` (train them with ``lfd train-seds --demos data/demos/<task>.h5 --out
data/models/seds_<task>.h5``), runs ``runs/ds_<task>_seed<S>/``.
"""

from __future__ import annotations

from pathlib import Path

import typer

from lfd.cli.app import app, collect_app

_TASKS = ("pick", "place")


def _check_task(task: str) -> str:

    from lfd.validation import check_choice

    return check_choice(task, _TASKS, "task")


@collect_app.command("demos")
def collect_demos_cmd(
    task: str = typer.Option(..., "--task", help="pick or place."),
    n: int = typer.Option(6, "--n", help="Number of demonstrations (each from another initial posture); >= 1."),
    seed: int = typer.Option(0, "--seed", help="Seed of initial postures, targets, via points and tremor."),
    out: Path | None = typer.Option(None, "--out", help="HDF5 file [default: data/demos/<task>.h5]."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Start afresh instead of resuming the file."),
    plot: bool = typer.Option(True, "--plot/--no-plot", help="Write a PNG of the demonstrations next to the file."),
) -> None:
    """Record demonstrations by back-driving the Katana (motors off) with a simulated teacher's hand.

    Every finished demonstration is saved at once; rerunning the same command resumes.
    """
    _check_task(task)
    from lfd.validation import check_number

    check_number(n, "--n", minimum=1, integer=True)
    import numpy as np
    from rich.console import Console

    from lfd.cli.progress import print_wrote, progress
    from lfd.io.metrics import write_metrics
    from lfd.paths import default_data_dir
    from lfd.robots.katana import KATANA
    from lfd.sim.cell import Cell
    from lfd.tasks.katana.demo_recording import collect_demos, katana_teaching_setup
    from lfd.validation import check_out_file
    from lfd.viz.katana_plots import plot_demos

    console = Console()
    path = out or default_data_dir() / "demos" / f"{task}.h5"
    cell = Cell.load("katana")
    check_out_file(path, (".h5", ".hdf5"))
    with progress(f"{task} demonstrations", n, console=console) as report:

        def on_demo(i: int, demo: object) -> None:
            report(i + 1)

        result = collect_demos(cell, KATANA, katana_teaching_setup(task), n, path, seed=seed, overwrite=overwrite,
                               on_demo=on_demo)
    cell.close()
    errors_mm = [d.final_error_m * 1000 for d in result.demos]
    durations = [float(d.t[-1]) for d in result.demos]
    for i, d in enumerate(result.demos):
        console.print(f"  demo_{i:03d}: {len(d.t)} samples, {d.t[-1]:.2f} s, start "
                      f"{np.round(d.pos[0], 3).tolist()}, end {d.final_error_m * 1000:.2f} mm from the target")
    png = plot_demos(result.demos, path.with_suffix(".png")) if plot else None
    metrics = {"task": task, "n_demos": len(result.demos), "new": result.new, "resumed": result.resumed,
               "seed": seed, "frame": result.demos[0].frame, "file": str(path),
               "final_error_mm": errors_mm, "final_error_mm_max": max(errors_mm),
               "duration_s": durations, "samples": [len(d.t) for d in result.demos]}
    mpath = write_metrics(path.with_name(path.stem + "_metrics.json"), metrics)
    console.print(f"[green]{len(result.demos)} {task} demonstrations[/] ({result.new} new, {result.resumed} "
                  f"resumed); end error max {max(errors_mm):.2f} mm")
    print_wrote([path, png, mpath], console=console)


@app.command("run-ds")
def run_ds_cmd(
    task: str = typer.Option(..., "--task", help="pick or place."),
    target: tuple[float, float, float] = typer.Option(..., "--target", help="Target tool position X Y Z [m]."),
    frame: str = typer.Option("base", "--frame", help="Frame of the targets: base (katana_base) or world."),
    seed: int = typer.Option(0, "--seed", help="Seed of the random initial posture."),
    yaw: float | None = typer.Option(None, "--yaw", help="Tool yaw about the vertical [rad, world] "
                                     "[default: keep the initial posture's]."),
    move_target_at: float | None = typer.Option(None, "--move-target-at", help="Move the target at T [s]."),
    new_target: tuple[float, float, float] | None = typer.Option(None, "--new-target",
                                                                 help="The moved target X Y Z [m]."),
    model_path: Path | None = typer.Option(None, "--model", help="DS model, SEDS or LPV-DS "
                                           "[default: data/models/seds_<task>.h5]."),
    demos_path: Path | None = typer.Option(None, "--demos", help="Demonstrations for the plot "
                                           "[default: data/demos/<task>.h5 if present]."),
    out: Path | None = typer.Option(None, "--out", help="Output folder [default: data/runs/ds_<task>_seed<S>]."),
    video: bool = typer.Option(True, "--video/--no-video", help="Record an MP4 from the front camera."),
    max_time: float = typer.Option(20.0, "--max-time", help="Give up after this long [s]."),
    viewer: bool = typer.Option(False, "--viewer", help="Watch it live in MuJoCo's viewer, paced to real time "
                                "(needs a display; refused with the reason when there is none)."),
) -> None:
    """Execute the learned pick/place DS on the Katana through IK (the practical's DSTest).

    The arm first goes to a random initial posture (seeded); the DS is integrated toward the target
    (positions relative to the target) and every step is turned into joint set-points by mink IK with
    the gripper pointing down. Unreachable targets are refused before anything moves (exit 2).
    """
    from rich.console import Console

    from lfd.cli.progress import print_wrote
    from lfd.cli.seds import _other_kind_of_hdf5, not_a_ds_model
    from lfd.errors import DataFileError
    from lfd.paths import default_data_dir
    from lfd.tasks.katana.ds.session import DSRunConfig, run_ds_session

    cfg = DSRunConfig(task=task, target=target, frame=frame, seed=seed, yaw=yaw, move_target_at=move_target_at,
                      new_target=new_target, model_path=model_path, demos_path=demos_path, out=out, video=video,
                      max_time=max_time, viewer=viewer).validate()
    if model_path is not None and _other_kind_of_hdf5(model_path):
        raise DataFileError(not_a_ds_model(model_path, "--model"))
    console = Console()
    session = run_ds_session(cfg, data=default_data_dir(), status=console.status,
                             on_warning=lambda text: typer.secho(text, fg=typer.colors.YELLOW, err=True))
    run, files = session.run, session.files
    colour = "green" if run.converged and run.final_error_m < 0.005 else "red"
    console.print(f"[{colour}]{task}: {'converged' if run.converged else 'NOT converged'}[/] in "
                  f"{run.duration_s:.2f} s, final error {run.final_error_m * 1000:.2f} mm, "
                  f"joint-limit violations {run.joint_limit_violations}, arm/table contact steps "
                  f"{run.contact_steps}, IK fallbacks {run.ik_fallbacks}")
    written = [files[k] for k in ("trajectory", "plot", "video", "metrics") if files.get(k)]
    print_wrote(written, console=console)


def _warn_if_rate_too_slow(model, cell, tool_world, target_base, max_time: float,  # noqa: ANN001
                           tol: float = 0.001) -> None:
    """Warn (stderr) when the model's guaranteed contraction cannot bring the tool within ``tol`` [m] of
    the target in ``max_time`` [s] (see :func:`lfd.tasks.katana.ds.session.rate_warning`)."""
    import numpy as np

    from lfd.robots.katana import world_to_base
    from lfd.tasks.katana.ds.session import rate_warning

    start = world_to_base(cell, np.asarray(tool_world)[None])[0]
    text = rate_warning(model, start, np.asarray(target_base, dtype=float), max_time, tol)
    if text:
        typer.secho(text, fg=typer.colors.YELLOW, err=True)
