"""``lfd push-to`` (closed-loop pushing to a goal) and ``lfd reachability`` (the push heat map).

Defaults (under ``$LFD_DATA`` or ``./data``): the model ``models/push/push-frame_linear/<object>_<surface>/model.h5``
(``lfd train-push``), outputs ``push_to/<object>_<surface>/`` and ``reachability/<object>/``. ``push-to`` plans with
the kinematic screen (``--no-screen``: off) and a reachability map only when given one (``--reachability``).
"""

from __future__ import annotations

from pathlib import Path

import typer

from lfd.cli.app import app


def default_model_path(object_name: str, surface: str) -> Path:
    """Where ``push-to`` looks for a model when ``--model`` is not given."""
    from lfd.paths import default_data_dir

    return default_data_dir() / "models" / "push" / "push-frame_linear" / f"{object_name}_{surface}" / "model.h5"


@app.command("push-to")
def push_to_cmd(
    x: float = typer.Argument(..., help="Goal x [m, world]."),
    y: float = typer.Argument(..., help="Goal y [m, world]."),
    object_name: str = typer.Option(..., "--object", help="ball, duck or brick."),
    surface: str = typer.Option(..., "--surface", help="wood or rubber."),
    tolerance: float = typer.Option(0.03, "--tolerance", help="Goal tolerance [m] (by vision)."),
    max_pushes: int = typer.Option(10, "--max-pushes", help="Give up after this many pushes."),
    model_path: Path | None = typer.Option(
        None, "--model", help="Push-effect model file (lfd train-push) "
        "[default: data/models/push/push-frame_linear/<object>_<surface>/model.h5]."),
    planner: str = typer.Option("inverse", "--planner", help="inverse (the study's A* over the inverted model) "
                                "or forward (A* with the forward model)."),
    reachability: Path | None = typer.Option(None, "--reachability", help="Also bound the plans by this "
                                             "reachability map (lfd reachability) [default: none; the kinematic "
                                             "screen judges every push exactly]."),
    screen: bool = typer.Option(True, "--screen/--no-screen", help="Plan only with pushes the UR-10's closed-form "
                                "IK can execute (the kinematic screen)."),
    start: tuple[float, float] | None = typer.Option(None, "--start", help="Place the object at X Y first "
                                                     "[default: a random placement from --seed]."),
    video: bool = typer.Option(False, "--video", help="Also write push_to.mp4 (side camera)."),
    seed: int = typer.Option(0, "--seed", help="Placement, depth noise."),
    out: Path | None = typer.Option(None, "--out", help="Output folder [default: data/push_to/<object>_<surface>]."),
) -> None:
    """Push the object to (X, Y) in a closed loop: observe with the cameras, plan, push once, replan.

    Writes metrics.json (pushes taken, direct-line count, first plan's count, final error by vision
    and by ground truth), paths.png (planned vs executed) and with --video push_to.mp4.
    """
    from rich.console import Console

    from lfd.errors import DataFileError
    from lfd.paths import default_data_dir
    from lfd.tasks.ur10.push_to import push_to
    from lfd.tasks.ur10.push_to_config import PushToConfig

    config = PushToConfig(object_name, surface, (x, y), tolerance=tolerance, max_pushes=max_pushes,
                          planner=planner, seed=seed, start=tuple(start) if start else None,  # type: ignore[arg-type]
                          video=video, kinematic_screen=screen).validate()
    if out is not None:
        from lfd.validation import check_out_folder

        check_out_folder(out)
    mpath = model_path or default_model_path(object_name, surface)
    if not mpath.exists():
        raise DataFileError(f"push model not found: {mpath}; train one with `lfd train-push "
                            f"data/pushes/{object_name}_{surface}/pushes.h5 --features push-frame` or pass --model")
    from lfd.io.push_models import load_push_model

    model = load_push_model(mpath, object_name=object_name, surface=surface)
    rmap = None
    if reachability is not None:
        from lfd.io.reachability_map import load_reachability

        rmap = load_reachability(reachability)
    out_dir = out or default_data_dir() / "push_to" / f"{object_name}_{surface}"
    console = Console()
    with console.status(f"pushing the {object_name} to ({x:.3f}, {y:.3f})") as status:
        result, files = push_to(config, model, out_dir, reachability=rmap,
                                on_push=lambda done, most: status.update(f"push {done} of at most {most}"))
    colour = "green" if result.reached_true else "red"
    console.print(f"[{colour}]{result.stop_reason}[/]: {result.pushes} pushes (direct line {result.direct_line}, "
                  f"first plan {result.first_plan_pushes}) with {result.model} / {result.planner}; final error "
                  f"{result.final_err_vision_m * 100:.1f} cm by vision, {result.final_err_true_m * 100:.1f} cm true; "
                  f"map {'used' if rmap is not None else 'none'}")
    console.print(" ".join(str(p) for p in files.values()))


@app.command("reachability")
def reachability_cmd(
    object_name: str = typer.Option(..., "--object", help="ball, duck or brick."),
    step: float = typer.Option(0.05, "--step", help="Grid step [m]."),
    workers: int = typer.Option(1, "--workers", min=1, help="Parallel workers (each loads its own cell)."),
    backend: str = typer.Option("local", "--backend", help="local (processes on this machine) or ray (Ray actors; "
                                "needs pip install -e \".[cluster]\")."),
    ray_address: str | None = typer.Option(None, "--ray-address", help="Ray cluster to join with --backend ray "
                                           "[default: $RAY_ADDRESS, else a local Ray with --workers CPUs]."),
    distance: float = typer.Option(0.10, "--distance", help="Push length [m] planned at every point."),
    seed: int = typer.Option(0, "--seed", help="Recorded; the planning itself is deterministic."),
    out: Path | None = typer.Option(None, "--out", help="Output folder [default: data/reachability/<object>]."),
) -> None:
    """The push heat map: on a grid over the table, plan the study's push in 32 directions with the real
    motion planner and store which can be executed and why the others cannot (HDF5 + PNG + metrics.json)."""
    import time

    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from lfd.parallel import BackendOptions
    from lfd.paths import default_data_dir
    from lfd.tasks.ur10.reachability import ReachabilityConfig, compute_reachability, write_reachability
    from lfd.validation import check_out_folder

    config = ReachabilityConfig(object_name, step=step, workers=workers, distance=distance, seed=seed).validate()
    BackendOptions(backend, workers, ray_address).validate()
    out_dir = check_out_folder(out or default_data_dir() / "reachability" / object_name)
    console = Console()
    t0 = time.perf_counter()
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                  console=console, transient=True) as progress:
        bar = progress.add_task(f"{object_name}: grid points", total=None)
        rmap = compute_reachability(config, progress=lambda d, t: progress.update(bar, completed=d, total=t),
                                    backend=backend, ray_address=ray_address)
    files, metrics = write_reachability(rmap, config, out_dir, wall_s=time.perf_counter() - t0)
    console.print(f"[green]{metrics['points_computed']} points x {metrics['directions']} directions[/] in "
                  f"{metrics['wall_s']:.0f} s: {metrics['pushable_share'] * 100:.1f} % of the pushes can be executed; "
                  f"{metrics['points_with_any'] } points with at least one; reasons {metrics['reasons']}")
    console.print(" ".join(str(p) for p in files.values()))
