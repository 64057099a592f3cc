"""``lfd collect pushes``: autonomous random-push data collection in the UR-10 cell.

Default file (under ``$LFD_DATA`` or ``./data``): ``pushes/<object>_<surface>/pushes.h5`` with
``metrics.json`` beside it. Rerunning the same command resumes the file up to ``--n`` trials.
"""

from __future__ import annotations

from pathlib import Path

import typer

from lfd.cli.app import app, collect_app


@collect_app.command("pushes")
def collect_pushes_cmd(
    object_name: str = typer.Option(..., "--object", help="ball, duck or brick."),
    surface: str = typer.Option(..., "--surface", help="wood or rubber (the whole table)."),
    n: int = typer.Option(50, "--n", help="Number of trials in the file (resumes up to it); >= 1."),
    workers: int = typer.Option(1, "--workers", help="Parallel workers (each loads its own cell); >= 1."),
    backend: str = typer.Option("local", "--backend", help="local (processes on this machine) or ray (Ray actors; "
                                "needs pip install -e \".[cluster]\")."),
    ray_address: str | None = typer.Option(None, "--ray-address", help="Ray cluster to join with --backend ray "
                                           "[default: $RAY_ADDRESS, else a local Ray with --workers CPUs]."),
    directions: str = typer.Option("uniform", "--directions", help="uniform, 32 (the study's discrete set), or "
                                   "obstacles (with --obstacles: aimed at the sensed boxes, their length set by the "
                                   "gripper's band)."),
    keep_reachable: bool = typer.Option(False, "--keep-reachable",
                                        help="Only directions that keep the object in the pushable region."),
    seed: int = typer.Option(0, "--seed", help="Dataset seed; trial i uses a seed derived from (seed, i)."),
    out: Path | None = typer.Option(None, "--out", help="HDF5 file [default: data/pushes/<object>_<surface>/"
                                    "pushes.h5]."),
    metrics_path: Path | None = typer.Option(None, "--metrics", help="[default: metrics.json next to the file]"),
    image_hz: float = typer.Option(2.0, "--image-hz", help="Wrist/side JPEG rate [Hz] (0 = none); >= 0."),
    vision_hz: float = typer.Option(5.0, "--vision-hz", help="Vision tracking rate during a push [Hz]; >= 0.5."),
    depth_noise_mm: float = typer.Option(2.0, "--depth-noise-mm", help="Depth noise std [mm]; >= 0."),
    drift_mm: float = typer.Option(0.0, "--drift-mm", help="Camera extrinsics drift [mm]; >= 0."),
    drift_deg: float = typer.Option(0.0, "--drift-deg", help="Camera extrinsics drift [deg]; >= 0."),
    push_speed: float = typer.Option(0.25, "--push-speed", help="Peak tool speed of the push [m/s]; >= 0.01."),
    episode_len: int = typer.Option(10, "--episode-len",
                                    help="Trials per episode (each episode starts from a fresh placement); >= 1."),
    distance_range: tuple[float, float] | None = typer.Option(
        None, "--distance-range", help="MIN MAX push length [m], drawn uniformly per trial (default: the "
        "study's fixed 0.10); stored in each trial's 'distance'. A file must be resumed with the same setting."),
    record: str = typer.Option("full", "--record", help="full (tracking, joints, images, scene clouds) or end "
                               "(start/end poses, labels and the object's points only: about half the CPU per "
                               "trial, the same labels)."),
    obstacles: int = typer.Option(0, "--obstacles", help="Place this many fixed boxes (0 to 6) on the table from "
                                  "--seed (the same boxes as push-to's); placements and the arm keep clear of the "
                                  "boxes the cameras sense, and each trial records whether the object ended against "
                                  "one. Such a file is for obstacle-aware use: train-push refuses it."),
) -> None:
    """Push one object in random directions and record every trial (resumable, crash-safe).

    Each trial: find the object with the four depth cameras (reset it automatically if it left the
    pushable region), push it 10 cm through its centre from 10 cm behind, track it at 5 Hz, record
    joints, wrist and side images and the point clouds. Unplannable directions are redrawn and
    counted by reason.
    """
    import time

    from rich.console import Console

    from lfd.cli.progress import print_wrote, progress
    from lfd.io.metrics import read_metrics, write_metrics
    from lfd.parallel import BackendOptions
    from lfd.paths import default_data_dir
    from lfd.tasks.ur10.collection import CollectionConfig, collect_pushes
    from lfd.validation import check_number

    for option, value, minimum, integer, unit in (
            ("--n", n, 1, True, ""), ("--workers", workers, 1, True, ""), ("--episode-len", episode_len, 1, True, ""),
            ("--image-hz", image_hz, 0.0, False, "Hz"), ("--vision-hz", vision_hz, 0.5, False, "Hz"),
            ("--depth-noise-mm", depth_noise_mm, 0.0, False, "mm"), ("--drift-mm", drift_mm, 0.0, False, "mm"),
            ("--drift-deg", drift_deg, 0.0, False, "deg"), ("--push-speed", push_speed, 0.01, False, "m/s")):
        check_number(value, option, minimum=minimum, integer=integer, unit=unit)
    check_number(obstacles, "--obstacles", minimum=0, maximum=6, integer=True)
    path = out or default_data_dir() / "pushes" / f"{object_name}_{surface}" / "pushes.h5"
    config = CollectionConfig(
        object=object_name, surface=surface, n=n, out=str(path), seed=seed, directions=directions,
        keep_reachable=keep_reachable, workers=workers, episode_len=episode_len, push_speed=push_speed,
        distance_range=tuple(distance_range) if distance_range else None,  # type: ignore[arg-type]
        vision_hz=vision_hz,
        image_hz=image_hz, depth_noise_m=depth_noise_mm / 1000.0, drift_mm=drift_mm, drift_deg=drift_deg,
        record=record, obstacles=obstacles,
    ).validate()
    backend_options = BackendOptions(backend, workers, ray_address).validate()
    mfile = metrics_path or path.parent / "metrics.json"
    old = read_metrics(mfile) if mfile.exists() else {}  # a corrupt one is refused before any work
    console = Console()
    t0 = time.perf_counter()
    with progress(f"{object_name} on {surface}", n, console=console) as report:
        summary = collect_pushes(config, progress=report, backend=backend, ray_address=ray_address)
    wall = time.perf_counter() - t0
    metrics = summary.metrics()
    metrics.update({"object": object_name, "surface": surface, "seed": seed, **backend_options.describe(),
                    "directions": directions, "keep_reachable": keep_reachable, "wall_s": wall,
                    "distance_range": list(distance_range) if distance_range else None, "obstacles": obstacles,
                    "trials_per_min": summary.new_trials / (wall / 60.0) if summary.new_trials else 0.0})
    if summary.new_trials == 0:  # nothing to do: keep the throughput of the run that worked
        for key in ("trials_per_min", "wall_s", "workers", "backend", "ray_address"):
            if key in old:
                metrics[key] = old[key]
    mpath = write_metrics(mfile, metrics)
    skipped = ", ".join(f"{k} {v}" for k, v in sorted(summary.skipped.items())) or "none"
    console.print(f"[green]{summary.trials} trials[/] in {path} ({summary.new_trials} new, "
                  f"{summary.executed} pushed); skipped directions by reason: {skipped}; "
                  f"automatic resets {summary.resets}")
    console.print(f"wall {wall:.1f} s, {metrics['trials_per_min']:.1f} trials/min; vision error median "
                  f"{summary.vision_median_err_mm:.1f} mm during pushes, "
                  f"{summary.vision_start_median_err_mm:.1f} mm at rest; outcomes {summary.outcomes}")
    if summary.obstacle_outcomes:
        o = summary.obstacle_outcomes
        console.print(f"obstacles: of {o['executed']} executed pushes {o['against_vision']} ended against a box by "
                      f"vision, {o['against_true']} by ground truth ({o['agree']} agree), {o['touched_true']} "
                      f"touched one; trials with the arm touching a box: {o['arm_touched_true']}; aimed at a box: "
                      f"{o['aimed']} ({o['aimed_touched_true']} touched one)")
    print_wrote([path, mpath], console=console)


@app.command("pack")
def pack_cmd(
    dataset: Path = typer.Argument(..., help="Push dataset index file (pushes.h5 of lfd collect pushes, with its "
                                   "pushes.h5.parts/ folder beside it)."),
    out: Path = typer.Option(..., "--out", help="The single self-contained HDF5 file to write."),
) -> None:
    """Write a push dataset as one self-contained HDF5 file (every trial inside it, no parts folder), to copy or
    send as one file; every lfd reader and plain h5py open it."""
    from lfd.cli.progress import print_wrote
    from lfd.io.push_dataset import PushDataset, pack_dataset
    from lfd.validation import check_out_file

    check_out_file(out, (".h5", ".hdf5"))
    if out.exists():
        from lfd.errors import InvalidInputError

        raise InvalidInputError(f"--out '{out}' exists; choose a new file (pack never overwrites)")
    path = pack_dataset(dataset, out)
    typer.echo(f"{len(PushDataset.open(path))} trials packed into one file ({path.stat().st_size / 1e6:.1f} MB)")
    print_wrote([path])
