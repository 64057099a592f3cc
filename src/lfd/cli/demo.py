"""``lfd demo``: the main job on built-in defaults — every stage once, small, end to end.

Runs the stages exactly as a user would type them (same commands, same options), into one folder:
snapshots of both cells; wrist-image collection and PCA recognition; calibration and overhead
localisation; kinesthetic pick demonstrations, SEDS training and a DS pick executed through IK (MP4); place
demonstrations and SEDS; a five-block tower built by ``lfd build-tower`` with those models (MP4); a short
UR-10 push collection, a push-effect model and a closed-loop ``lfd push-to`` to one goal (MP4). Ends with a
table of the headline figures, a ``metrics.json`` and ``report.html`` (every picture and video, every command).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import typer

from lfd.cli.app import app

#: The demo's push collection (small: the model is for one push-to, not for the measured figures) and its goal.
DEMO_PUSHES = 40
DEMO_START, DEMO_GOAL = ("0.30", "-0.25"), ("-0.05", "-0.40")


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
        ("the tower: localise, recognise, plan, stack with the SEDS models (video)",
         ["build-tower", "--seed", s, "--calibration", str(out / "calibration" / "calibration.json"),
          "--pca", str(out / "pca"), "--pick-model", str(out / "models" / "seds_pick.h5"),
          "--place-model", str(out / "models" / "seds_place.h5"), "--video", "--out", str(out / "tower")]),
        ("UR-10 random pushes of varied length (point-cloud vision, HDF5 trials)",
         ["collect", "pushes", "--object", "brick", "--surface", "wood", "--n", str(DEMO_PUSHES),
          "--distance-range", "-0.05", "0.12", "--keep-reachable", "--image-hz", "0",
          "--out", str(out / "pushes" / "brick_wood.h5"), "--seed", s]),
        ("push-effect model (push-frame linear) against the baselines",
         ["train-push", str(out / "pushes" / "brick_wood.h5"), "--features", "push-frame", "--model", "linear",
          "--distance", "yes", "--fit-on", "all", "--out", str(out / "push_model"), "--seed", s]),
        ("push the brick to a goal in a closed loop (video)",
         ["push-to", "--goal", *DEMO_GOAL, "--start", *DEMO_START, "--object", "brick", "--surface", "wood",
          "--model", str(out / "push_model" / "brick_wood" / "model.h5"), "--video",
          "--out", str(out / "push_to"), "--seed", s]),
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
    seds = _read(out / "models" / "seds_pick_metrics.json") or _read(out / "models" / "metrics.json")
    run = _read(out / "run_pick" / "metrics.json")
    push = _read(out / "pushes" / "metrics.json")
    tower = _read(out / "tower" / "metrics.json")
    model = _read(out / "push_model" / "metrics.json").get("runs", {}).get("brick_wood", {})
    push_to = _read(out / "push_to" / "metrics.json")
    ext = model.get("baselines", {}).get("brick_wood", {}).get("extrapolation", {}).get("test", {}).get("rmse")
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
        "push_model_test_rmse_cm": None if "test" not in model else 100 * model["test"]["rmse"],
        "push_extrapolation_test_rmse_cm": None if ext is None else 100 * ext,
        "push_to_reached": push_to.get("reached_true"), "push_to_pushes": push_to.get("pushes"),
        "push_to_final_error_cm": None if push_to.get("final_err_true_m") is None
        else 100 * push_to["final_err_true_m"],
    }
    return {k: v for k, v in figures.items() if v is not None}


@app.command("demo")
def demo(
    out: Path | None = typer.Option(None, "--out", help="Output folder of every stage [default: <data>/demo]."),
    seed: int = typer.Option(0, "--seed", help="Seed passed to every stage."),
) -> None:
    """The main job on built-in defaults: every stage of both studies once, small, end to end (about three
    minutes on 2 cores), ending with report.html."""
    from lfd.cli.progress import print_wrote
    from lfd.cli.stages import command_line, run_steps
    from lfd.io.metrics import write_metrics
    from lfd.paths import default_data_dir
    from lfd.validation import check_out_folder
    from lfd.viz.report import write_report

    out = check_out_folder(out or default_data_dir() / "demo")
    steps = demo_steps(out, seed)
    t_all = time.perf_counter()
    timings = run_steps(steps, label="demo step")
    figures = headline(out)
    wall = round(time.perf_counter() - t_all, 1)
    mpath = write_metrics(out, {"seed": seed, "wall_s": wall, "step_wall_s": timings, **figures})
    page = write_report(out, "lfd demo: both studies, every stage", {**figures, "wall_s": wall},
                        command=command_line(["demo", "--out", str(out), "--seed", str(seed)]),
                        commands=[command_line(argv) for _, argv in steps])
    typer.secho("\nlfd demo — headline figures", bold=True)
    for key, value in figures.items():
        typer.echo(f"  {key:32s} {value:.4g}" if isinstance(value, float) else f"  {key:32s} {value}")
    typer.echo(f"outputs (PNG, MP4, HDF5, metrics.json) in {out}/; open {page} in a browser")
    print_wrote([mpath, page])
