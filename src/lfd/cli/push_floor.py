"""``lfd push-floor``: how repeatable one push is (the floor no push-effect model can beat).

Writes, under ``--out`` (default ``data/floor/<object>_<surface>``): ``rows.jsonl`` (one row per push,
appended state by state: a rerun resumes), ``options.json``, ``metrics.json`` (the floor per push length
and over all, beside the vision error and linear extrapolation's error) and ``scatter.png``.
"""

from __future__ import annotations

from pathlib import Path

import typer

from lfd.cli.app import app


@app.command("push-floor")
def push_floor_cmd(
    object_name: str = typer.Option(..., "--object", help="ball, duck or brick."),
    surface: str = typer.Option(..., "--surface", help="wood or rubber."),
    states: int = typer.Option(30, "--states", min=1, help="Start states (each with its own push command)."),
    repeats: int = typer.Option(10, "--repeats", min=2, help="Repeats of each state's push."),
    distances: list[float] = typer.Option([0.10], "--distance", help="Push length [m]; repeat the option for "
                                          "several (the states cycle through them)."),
    pos_sigma_mm: float = typer.Option(1.0, "--pos-sigma-mm", min=0.0,
                                       help="Start position perturbation std per axis [mm]."),
    yaw_sigma_deg: float = typer.Option(1.5, "--yaw-sigma-deg", min=0.0, help="Start yaw perturbation std [deg]."),
    depth_noise_mm: float = typer.Option(2.0, "--depth-noise-mm", min=0.0, help="Depth noise std [mm]."),
    seed: int = typer.Option(0, "--seed", help="State s draws from (seed, s), its repeat r from (seed, s, r + 1)."),
    out: Path | None = typer.Option(None, "--out", help="Output folder [default: data/floor/<object>_<surface>]."),
) -> None:
    """Repeat one commanded push from the same start state, each time with its own depth noise and a start
    perturbation the size of the vision error; report the spread of the ends about their mean."""
    from rich.console import Console

    from lfd.cli.progress import print_wrote, progress
    from lfd.io.metrics import write_metrics
    from lfd.paths import default_data_dir
    from lfd.tasks.ur10.floor import FloorConfig, floor_report, run_floor, usable
    from lfd.viz.push_floor_plots import plot_floor_scatter

    folder = out or default_data_dir() / "floor" / f"{object_name}_{surface}"
    config = FloorConfig(object=object_name, surface=surface, out=str(folder), states=states, repeats=repeats,
                         distances=tuple(distances), seed=seed, pos_sigma_mm=pos_sigma_mm,
                         yaw_sigma_deg=yaw_sigma_deg, depth_noise_m=depth_noise_mm / 1000.0).validate()
    console = Console()
    with progress(f"floor: {object_name} on {surface}", states, console=console) as report:
        rows = run_floor(config, progress=report)
    metrics = {"object": object_name, "surface": surface, "seed": seed, "states": states, "repeats": repeats,
               "options": config.options(), **floor_report(rows, seed=seed)}
    mpath = write_metrics(folder / "metrics.json", metrics)
    png = plot_floor_scatter(folder / "scatter.png", usable(rows), metrics,
                             title=f"{object_name} on {surface}: {states} states x {repeats} repeats")
    for key, f in metrics["by_distance"].items():
        lo, hi = f["floor_ci95_m"]
        console.print(f"push {key} m: floor {f['floor_m'] * 1000:.1f} mm (95% CI {lo * 1000:.1f}..{hi * 1000:.1f}; "
                      f"along {f['along_m'] * 1000:.1f}, across {f['across_m'] * 1000:.1f}), vision start error "
                      f"median {f['vision_err_start_median_m'] * 1000:.1f} mm, extrapolation RMSE "
                      f"{f['extrapolation_rmse_m'] * 1000:.1f} mm, {f['pushes']} pushes in {f['groups']} states")
    print_wrote([folder / "rows.jsonl", mpath, png], console=console)
