"""``lfd build-tower``: the Katana practical's section 4, end to end (see :mod:`lfd.tasks.katana.tower.build`).

Model files default to the stages' outputs under ``$LFD_DATA`` or ``./data``: ``calibration/calibration.json``,
``pca/``, ``models/seds_pick.h5``, ``models/seds_place.h5``. Missing ones are first produced by running
the stages with their defaults (``lfd collect calibration`` + ``lfd calibrate``, ``lfd collect images`` +
``lfd train-pca``, ``lfd collect demos`` + ``lfd train-seds`` for pick and place), which takes about
a minute and a half.
"""

from __future__ import annotations

from pathlib import Path

import typer

from lfd.cli.app import app

_DEFAULT_OBJECTS = "block_cube,block_cylinder,block_prism,block_brick,block_small_cube"  # catalogue order


def model_paths(data: Path) -> dict[str, Path]:
    """Default model files under the data folder."""
    return {"calibration": data / "calibration" / "calibration.json", "pca": data / "pca",
            "pick": data / "models" / "seds_pick.h5", "place": data / "models" / "seds_place.h5"}


def bootstrap_steps(data: Path, missing: list[str], seed: int = 0) -> list[tuple[str, list[str]]]:
    """The stage commands (title, argv) that produce the ``missing`` models with the stages' defaults."""
    s = str(seed)
    steps: list[tuple[str, list[str]]] = []
    if "calibration" in missing:
        steps += [("calibration points", ["collect", "calibration", "--out", str(data / "calibration" / "points.json"),
                                          "--seed", s]),
                  ("calibration", ["calibrate", "--points", str(data / "calibration" / "points.json"),
                                   "--out", str(data / "calibration" / "calibration.json")])]
    if "pca" in missing:
        steps += [("wrist images", ["collect", "images", "--out", str(data / "images" / "image_set.h5"), "--seed", s]),
                  ("PCA recogniser", ["train-pca", "--images", str(data / "images" / "image_set.h5"),
                                      "--out", str(data / "pca")])]
    for task in ("pick", "place"):
        if task in missing:
            demos = data / "demos" / f"{task}.h5"
            steps += [(f"{task} demonstrations",
                       ["collect", "demos", "--task", task, "--out", str(demos), "--seed", s]),
                      (f"SEDS {task} model", ["train-seds", "--demos", str(demos), "--K", "4", "--trials", "3",
                                              "--step", "2", "--min-rate", "0.5",
                                              "--out", str(data / "models" / f"seds_{task}.h5")])]
    return steps


def _is_present(key: str, path: Path) -> bool:
    return (path / "preprocessing.h5").is_file() if key == "pca" else path.is_file()


@app.command("build-tower")
def build_tower_cmd(
    ctx: typer.Context,
    seed: int = typer.Option(0, "--seed", help="Seed of the scatter (and of --strategy random)."),
    objects: str = typer.Option(_DEFAULT_OBJECTS, "--objects", help="Comma-separated blocks to scatter "
                                "(block_unknown adds an untrained object)."),
    strategy: str = typer.Option("height", "--strategy", help="Stacking order: height, given or random."),
    video: bool = typer.Option(False, "--video/--no-video", help="Record an MP4 of the whole build (front camera)."),
    out: Path | None = typer.Option(None, "--out", help="Output folder [default: data/tower/seed<S>]."),
    calibration: Path | None = typer.Option(None, "--calibration", help="Calibration file."),
    pca: Path | None = typer.Option(None, "--pca", help="PCA model folder."),
    pick_model: Path | None = typer.Option(None, "--pick-model", help="DS pick model (SEDS or LPV-DS)."),
    place_model: Path | None = typer.Option(None, "--place-model", help="DS place model (SEDS or LPV-DS)."),
    wait_s: float = typer.Option(5.0, "--wait", help="Simulated wait before the stability check [s]."),
    pace: str = typer.Option("servo", "--pace", help="servo: moves timed from the servos' limits; fixed: the "
                             "earlier fixed speeds and durations (for comparisons)."),
    disturb: str = typer.Option("none", "--disturb", help="Scripted disturbance, seeded by --seed: none, move (the "
                                "approached block moved 3-6 cm and turned), knock (a block on the table knocked "
                                "away) or nudge (the tower's top shifted after each placement)."),
    watch: bool | None = typer.Option(None, "--watch/--no-watch", help="The looks that notice disturbances "
                                      "[default: on with --disturb]."),
    viewer: bool = typer.Option(False, "--viewer", help="Watch it live in MuJoCo's viewer, paced to real time "
                                "(needs a display; refused with the reason when there is none)."),
) -> None:
    """Scatter the blocks, find them (overhead camera), recognise them (wrist camera, PCA), plan the order,
    stack them with the DS (SEDS or LPV-DS) pick/place models, wait, and report the tower's height, stability
    and time."""
    from rich.console import Console

    from lfd.cli.progress import print_wrote, progress
    from lfd.cli.stages import command_line_of, run_steps
    from lfd.errors import DataFileError
    from lfd.io.calibration_file import load_calibration
    from lfd.learn.dynamical_system import is_ds_file
    from lfd.paths import default_data_dir
    from lfd.tasks.katana.tower import TowerConfig, build_tower
    from lfd.validation import check_out_folder
    from lfd.viz.report import write_report

    console = Console()
    data = default_data_dir()
    defaults = model_paths(data)
    given = {"calibration": calibration, "pca": pca, "pick": pick_model, "place": place_model}
    paths = {k: given[k] or defaults[k] for k in defaults}
    cfg = TowerConfig(seed=seed, objects=tuple(o.strip() for o in objects.split(",") if o.strip()),
                      strategy=strategy, video=video, out=out or data / "tower" / f"seed{seed}",
                      calibration=paths["calibration"], pca=paths["pca"], pick_model=paths["pick"],
                      place_model=paths["place"], wait_s=wait_s, viewer=viewer, pace=pace, disturb=disturb,
                      watch=watch).validate()
    check_out_folder(cfg.out)
    for k, p in given.items():
        if p is not None and not _is_present(k, p):
            raise DataFileError(f"{p}: no {k} model there (expected " + ("a folder holding preprocessing.h5, as "
                                "`lfd train-pca` writes)" if k == "pca" else "an existing file)"))
        if p is not None and k == "calibration":
            load_calibration(p)  # a file of another kind or a corrupt one is refused here, before any work
        if p is not None and k in ("pick", "place") and not is_ds_file(p):
            raise DataFileError(f"--{k}-model {p} is not a DS model file (SEDS or LPV-DS)")
    missing = [k for k in defaults if given[k] is None and not _is_present(k, defaults[k])]
    if missing:
        steps = bootstrap_steps(data, missing)
        console.print(f"[yellow]no {', '.join(missing)} model(s) under {data}/: producing them first with the "
                      f"stages' defaults ({len(steps)} steps, about a minute and a half)[/]")
        run_steps(steps, console=console, label="model step")
    with progress("finding and recognising the blocks", len(cfg.objects), console=console) as report:
        res = build_tower(cfg, progress=lambda text, done, total: report(done, total, text))
    for line in _plan_lines(res.plan):
        console.print(line)
    colour = "green" if res.full else ("yellow" if res.stood and res.stacked else "red")
    console.print(f"[{colour}]tower: {res.stacked} of {res.planned} planned blocks stacked, height "
                  f"{res.height_m * 100:.1f} cm, {'stood' if res.stood else 'did NOT stand'} {cfg.wait_s:.0f} s "
                  f"(largest move {res.max_moved_m * 1000:.1f} mm)[/]")
    console.print(f"recognised correctly {res.recognised_correctly} of {len(res.objects)}; simulated "
                  f"{res.sim_time_s:.1f} s, wall {res.wall_time_s:.1f} s "
                  f"({res.wall_time_s / max(res.sim_time_s, 1e-9):.2f} of simulated; CPU {res.cpu_time_s:.1f} s)"
                  + (f"; failure: {res.failure} ({res.failure_reason})" if res.failure else ""))
    if res.disturbances:
        m = res.metrics()
        console.print(f"disturbances ({disturb}): {m['disturbances_applied']} applied, {m['disturbances_noticed']} "
                      f"noticed; {res.responses.get('retargets', 0)} DS target moves while moving, "
                      f"{res.responses.get('reacquisitions', 0)} re-approaches, {res.responses.get('repairs', 0)} "
                      "re-placements")
    out_dir = Path(cfg.out)
    page = write_report(out_dir, f"lfd build-tower (seed {seed}, strategy {strategy})", {
        "blocks stacked": f"{res.stacked} of {res.planned}", "height [cm]": round(res.height_m * 100, 1),
        "stood": res.stood, "recognised correctly": f"{res.recognised_correctly} of {len(res.objects)}",
        "simulated time [s]": round(res.sim_time_s, 1), "wall time [s]": round(res.wall_time_s, 1),
        "failure": res.failure or "none", **({"disturbance": disturb} if disturb != "none" else {})},
        command=command_line_of(ctx))
    print_wrote([p for p in (out_dir / n for n in ("metrics.json", "plan.json", "log.json", "tower_front.png",
                                                   "overhead_before.png", "overhead_after.png", "video.mp4"))
                 if p.is_file()] + [page], console=console)


def _plan_lines(plan: dict) -> list[str]:
    lines = [f"plan ({plan.get('strategy', '?')}):"]
    for i, s in enumerate(plan.get("steps", [])):
        lines.append(f"  {i + 1}. {s['name']} on {s['support_z_m'] * 1000:.0f} mm: {s['reason']}")
    for n, r in (plan.get("left_out") or {}).items():
        lines.append(f"  left out {n}: {r}")
    return lines
