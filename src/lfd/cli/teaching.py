"""``lfd collect demos`` (kinesthetic teaching in simulation) and ``lfd run-ds`` (the practical's DSTest)."""

from __future__ import annotations

from pathlib import Path

import typer

from lfd.cli.app import app, collect_app  # noqa: F401  (run-ds comes next)

_TASKS = ("pick", "place")


def _check_task(task: str) -> str:
    from lfd.errors import InvalidInputError

    if task not in _TASKS:
        raise InvalidInputError(f"unknown task '{task}'. Available tasks: {list(_TASKS)}")
    return task


@collect_app.command("demos")
def collect_demos_cmd(
    task: str = typer.Option(..., "--task", help="pick or place."),
    n: int = typer.Option(6, "--n", min=1, help="Number of demonstrations (each from another initial posture)."),
    seed: int = typer.Option(0, "--seed", help="Seed of initial postures, targets, via points and tremor."),
    out: Path | None = typer.Option(None, "--out", help="HDF5 file [default: data/demos/<task>.h5]."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Start afresh instead of resuming the file."),
    plot: bool = typer.Option(True, "--plot/--no-plot", help="Write a PNG of the demonstrations next to the file."),
) -> None:
    """Record demonstrations by back-driving the Katana (motors off) with a simulated teacher's hand.

    Every finished demonstration is saved at once; rerunning the same command resumes.
    """
    _check_task(task)
    import numpy as np
    from rich.console import Console
    from rich.progress import Progress

    from lfd.io.metrics import write_metrics
    from lfd.paths import default_data_dir
    from lfd.robots.katana import KATANA
    from lfd.sim.cell import Cell
    from lfd.tasks.teaching import collect_demos, katana_setup, plot_demos

    console = Console()
    path = out or default_data_dir() / "demos" / f"{task}.h5"
    cell = Cell.load("katana")
    with Progress(console=console, transient=True) as progress:
        bar = progress.add_task(f"{task} demonstrations", total=n)

        def on_demo(i: int, demo: object) -> None:
            progress.update(bar, completed=i + 1)

        result = collect_demos(cell, KATANA, katana_setup(task), n, path, seed=seed, overwrite=overwrite,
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
                  f"resumed) in {path}; end error max {max(errors_mm):.2f} mm"
                  + (f"; plot {png}" if png else "") + f"; {mpath}")
