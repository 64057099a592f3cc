"""``lfd demo``: the main job on built-in defaults — every stage once, small, end to end.

Runs the stages exactly as a user would type them (same commands, same options), into one folder:
snapshots of both cells; wrist-image collection and PCA recognition; calibration and overhead
localisation; kinesthetic pick demonstrations, SEDS training and a DS pick executed through IK (MP4); place
demonstrations and SEDS; a five-block tower built by ``lfd build-tower`` with those models; a short UR-10
push collection. Ends with a table of the headline figures and a ``metrics.json``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import typer

from lfd.cli.app import app
from lfd.errors import LfdError


def demo_steps(out: Path, seed: int) -> list[tuple[str, list[str]]]:
    """The stage commands of the demo, as ``(title, argv)``; outputs all under ``out``."""
    s = str(seed)
    return [
        ("snapshot of the Katana tabletop", ["scene", "katana", "--out", str(out / "katana.png"), "--seed", s]),
        ("snapshot of the UR-10 push cell", ["scene", "ur10", "--out", str(out / "ur10.png"), "--seed", s]),
        ("wrist-camera images on the capture cross",
         ["collect", "images", "--out", str(out / "images" / "image_set.h5"), "--seed", s]),
        ("PCA recogniser", ["train-pca", "--images", str(out / "images" / "image_set.h5"), "--out", str(out / "pca")]),
        ("calibration points (robot tool vs overhead pixels)",
         ["collect", "calibration", "--out", str(out / "calibration" / "points.json"), "--seed", s]),
        ("camera-to-robot calibration", ["calibrate", "--points", str(out / "calibration" / "points.json"),
                                         "--out", str(out / "calibration" / "calibration.json")]),
        ("overhead localisation of the blocks",
         ["localize", "--calibration", str(out / "calibration" / "calibration.json"), "--out", str(out / "localize"),
          "--seed", s]),
        ("kinesthetic pick demonstrations",
         ["collect", "demos", "--task", "pick", "--out", str(out / "demos" / "pick.h5"), "--seed", s]),
        ("SEDS pick model", ["train-seds", "--demos", str(out / "demos" / "pick.h5"), "--K", "4", "--step", "2",
                             "--min-rate", "0.5",
                             "--out", str(out / "models" / "seds_pick.h5"), "--seed", s]),
        ("DS pick through IK (video)",
         ["run-ds", "--task", "pick", "--target", "0.22", "0.05", "-0.095",
          "--model", str(out / "models" / "seds_pick.h5"), "--demos", str(out / "demos" / "pick.h5"),
          "--out", str(out / "run_pick"), "--seed", s]),
        ("kinesthetic place demonstrations",
         ["collect", "demos", "--task", "place", "--out", str(out / "demos" / "place.h5"), "--seed", s]),
        ("SEDS place model", ["train-seds", "--demos", str(out / "demos" / "place.h5"), "--K", "4", "--step", "2",
                              "--min-rate", "0.5",
                              "--out", str(out / "models" / "seds_place.h5"), "--seed", s]),
        ("the tower: localise, recognise, plan, stack with the SEDS models",
         ["build-tower", "--seed", s, "--calibration", str(out / "calibration" / "calibration.json"),
          "--pca", str(out / "pca"), "--pick-model", str(out / "models" / "seds_pick.h5"),
          "--place-model", str(out / "models" / "seds_place.h5"), "--out", str(out / "tower")]),
        ("UR-10 random pushes (point-cloud vision, HDF5 trials)",
         ["collect", "pushes", "--object", "brick", "--surface", "wood", "--n", "10",
          "--out", str(out / "pushes" / "brick_wood.h5"), "--seed", s]),
    ]


def _read(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return {}


def headline(out: Path) -> dict[str, object]:
    """The figures worth a glance, read from the stages' ``metrics.json`` files (missing ones skipped)."""
    pca = _read(out / "pca" / "metrics.json")
    cal = _read(out / "calibration" / "metrics.json")
    loc = _read(out / "localize" / "metrics.json")
    seds = _read(out / "models" / "metrics.json")
    run = _read(out / "run_pick" / "metrics.json")
    push = _read(out / "pushes" / "metrics.json")
    tower = _read(out / "tower" / "metrics.json")
    figures = {
        "pca_accuracy": pca.get("accuracy"), "pca_reject_rate": pca.get("reject_rate"),
        "calibration_validation_rms_mm": cal.get("validation_rms_mm"),
        "localization_max_error_mm": loc.get("max_error_mm"), "localization_missed_blocks": loc.get("n_missed"),
        "seds_final_error": seds.get("final_error"),
        "ds_pick_final_error_mm": run.get("final_error_mm"), "ds_pick_duration_s": run.get("duration_s"),
        "tower_blocks_stacked": tower.get("stacked"), "tower_height_cm": None if tower.get("height_m") is None
        else 100 * tower["height_m"], "tower_stood_5s": tower.get("stood"),
        "tower_sim_s": tower.get("sim_time_s"), "tower_wall_s": tower.get("wall_time_s"),
        "push_trials": push.get("trials"), "push_vision_median_err_mm": push.get("vision_median_err_mm"),
    }
    return {k: v for k, v in figures.items() if v is not None}


@app.command("demo")
def demo(
    out: Path = typer.Option(Path("data/demo"), "--out", help="Output folder of every stage."),
    seed: int = typer.Option(0, "--seed", help="Seed passed to every stage."),
) -> None:
    """The main job on built-in defaults: every stage once, small, end to end (about a minute)."""
    import typer.main

    from lfd.io.metrics import write_metrics
    from lfd.validation import check_out_folder

    check_out_folder(out)
    command = typer.main.get_command(app)
    steps = demo_steps(out, seed)
    timings = {}
    t_all = time.perf_counter()
    for i, (title, argv) in enumerate(steps, 1):
        typer.secho(f"[{i}/{len(steps)}] {title}: lfd {' '.join(argv)}", fg=typer.colors.CYAN, bold=True)
        t0 = time.perf_counter()
        code = command.main(argv, prog_name="lfd", standalone_mode=False)
        if code not in (None, 0):
            raise LfdError(f"demo step {i} ({title}) failed with exit code {code}; see its message above")
        timings[title] = round(time.perf_counter() - t0, 2)
    figures = headline(out)
    write_metrics(out, {"seed": seed, "wall_s": round(time.perf_counter() - t_all, 1), "step_wall_s": timings,
                        **figures})
    typer.secho("\nlfd demo — headline figures", bold=True)
    for key, value in figures.items():
        typer.echo(f"  {key:32s} {value:.4g}" if isinstance(value, float) else f"  {key:32s} {value}")
    typer.echo(f"outputs (PNG, MP4, HDF5, metrics.json) in {out}/")
