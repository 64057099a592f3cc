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
    model_path: Path | None = typer.Option(None, "--model", help="SEDS model [default: data/models/seds_<task>.h5]."),
    demos_path: Path | None = typer.Option(None, "--demos", help="Demonstrations for the plot "
                                           "[default: data/demos/<task>.h5 if present]."),
    out: Path | None = typer.Option(None, "--out", help="Output folder [default: data/runs/ds_<task>_seed<S>]."),
    video: bool = typer.Option(True, "--video/--no-video", help="Record an MP4 from the front camera."),
    max_time: float = typer.Option(20.0, "--max-time", help="Give up after this long [s]."),
) -> None:
    """Execute the learned pick/place DS on the Katana through IK (the practical's DSTest).

    The arm first goes to a random initial posture (seeded); the DS is integrated toward the target
    (positions relative to the target) and every step is turned into joint set-points by mink IK with
    the gripper pointing down. Unreachable targets are refused before anything moves (exit 2).
    """
    _check_task(task)
    import numpy as np
    from rich.console import Console

    from lfd.control.motion import move_to_joints
    from lfd.errors import DataFileError, InvalidInputError
    from lfd.io.metrics import write_metrics
    from lfd.learn.seds import SEDSModel
    from lfd.paths import default_data_dir
    from lfd.robots.arm import Arm
    from lfd.robots.ik import IKSolver
    from lfd.robots.katana import KATANA
    from lfd.sim.cell import Cell
    from lfd.tasks.ds_execution import (
        current_yaw,
        initial_posture,
        katana_keep_out,
        plot_run,
        reach_check,
        run_ds,
        save_run_h5,
        simulate_ds,
        table_floor,
        tracking_deviation,
    )
    from lfd.tasks.teaching import katana_setup, park_objects, read_demo_file, to_base
    from lfd.viz.video import VideoRecorder

    if frame not in ("base", "world"):
        raise InvalidInputError(f"--frame must be one of ['base', 'world'], got '{frame}'")
    if (move_target_at is None) != (new_target is None):
        raise InvalidInputError("--move-target-at and --new-target go together")
    console = Console()
    data = default_data_dir()
    model_file = model_path or data / "models" / f"seds_{task}.h5"
    if not model_file.is_file():
        raise DataFileError(f"{model_file}: no SEDS model; train one with `lfd train-seds --demos "
                            f"{data / 'demos' / (task + '.h5')} --out {model_file}` or pass --model")
    model = SEDSModel.load(model_file)
    cell = Cell.load("katana")
    setup = katana_setup(task)
    park_objects(cell, setup.park_xy)
    tgt = np.asarray(target, dtype=float)
    new_tgt = None if new_target is None else np.asarray(new_target, dtype=float)
    if frame == "world":
        tgt = to_base(cell, KATANA, tgt)
        new_tgt = None if new_tgt is None else to_base(cell, KATANA, new_tgt)
    ik = IKSolver(cell, KATANA)
    arm = Arm(cell, KATANA)
    # refuse unreachable targets before anything moves (top-down reach hardly depends on the yaw
    # for a two-finger grasp: it is checked again with the run's yaw once the posture is known)
    reach_check(cell, KATANA, ik, tgt, 0.0 if yaw is None else yaw)
    if new_tgt is not None:
        reach_check(cell, KATANA, ik, new_tgt, 0.0 if yaw is None else yaw)
    rng = np.random.default_rng(seed)
    q0 = initial_posture(cell, KATANA, ik, setup, tgt, rng)
    yaw_run = yaw
    if yaw_run is None:
        arm.teleport(q0)  # probe only: read the initial posture's yaw, then back home
        yaw_run = current_yaw(arm)
        cell.reset()
        park_objects(cell, setup.park_xy)
        reach_check(cell, KATANA, ik, tgt, yaw_run)
        if new_tgt is not None:
            reach_check(cell, KATANA, ik, new_tgt, yaw_run)
    res = move_to_joints(arm, q0, speed_scale=0.5)
    if not res.success:
        from lfd.errors import MotionError

        raise MotionError(f"could not reach the initial posture: {res.reason}")
    _warn_if_rate_too_slow(model, cell, arm.tool_pose()[0], tgt, max_time)
    out_dir = out or data / "runs" / f"ds_{task}_seed{seed}"
    rec = VideoRecorder(cell, "front") if video else None
    if rec is not None:
        rec.snapshot()
    floor = table_floor(cell, KATANA)  # the DS reference stays 2 cm above the table top
    # ... and out of the reach hole and the pedestal's surroundings (convex projection: still converges)
    keep_out = katana_keep_out(cell, KATANA, yaw_run)
    with console.status(f"running the {task} DS"):
        run = run_ds(cell, KATANA, model, tgt, ik=ik, yaw=yaw_run, move_target_at=move_target_at,
                     new_target=new_tgt, max_time=max_time, check_reach=False, observer=rec, floor_z=floor,
                     keep_out=keep_out)
    sim = simulate_ds(model, run.pos[0], run.target_t[0], max_time=max_time, move_target_at=move_target_at,
                      new_target=new_tgt, floor_z=floor, keep_out=keep_out)
    demos_file = demos_path or data / "demos" / f"{task}.h5"
    demos_rel = []
    if demos_file.is_file():
        demos_rel = [d.pos - d.target for d in read_demo_file(demos_file)[0]]
    out_dir.mkdir(parents=True, exist_ok=True)
    traj = save_run_h5(run, out_dir / "trajectory.h5", task)
    png = plot_run(run, demos_rel, sim, out_dir / "ds_run.png", title=f"{task}: executed vs DS simulation")
    mp4 = rec.save(out_dir / "video.mp4") if rec is not None else None
    cell.close()
    metrics = {"task": task, "seed": seed, "model": model_file, **run.metrics(),
               "sim_vs_executed": tracking_deviation(run.pos, sim),
               "moved_target": None if new_tgt is None else {"at_s": move_target_at, "new_target": new_tgt},
               "files": {"trajectory": traj, "plot": png, "video": mp4}}
    mpath = write_metrics(out_dir / "metrics.json", metrics)
    colour = "green" if run.converged and run.final_error_m < 0.005 else "red"
    console.print(f"[{colour}]{task}: {'converged' if run.converged else 'NOT converged'}[/] in "
                  f"{run.duration_s:.2f} s, final error {run.final_error_m * 1000:.2f} mm, "
                  f"joint-limit violations {run.joint_limit_violations}, arm/table contact steps "
                  f"{run.contact_steps}, IK fallbacks {run.ik_fallbacks}")
    console.print(f"wrote {traj}, {png}" + (f", {mp4}" if mp4 else "") + f", {mpath}")


def _warn_if_rate_too_slow(model, cell, tool_world, target_base, max_time: float,  # noqa: ANN001
                           tol: float = 0.001) -> None:
    """Warn when the model's guaranteed contraction cannot bring the tool within ``tol`` [m] of the target
    in ``max_time`` [s]: ``|x(t)| <= |x0| exp(-r t)`` with ``r = -max eig(A_k + A_k^T) / 2``."""
    import numpy as np

    from lfd.robots.katana import world_to_base

    rate = -model.check_stability() / 2.0
    dist = float(np.linalg.norm(world_to_base(cell, np.asarray(tool_world)[None])[0] - target_base))
    bound = np.log(max(dist, tol) / tol) / rate
    if bound > max_time:
        typer.secho(f"warning: this model only guarantees arriving within {bound:.0f} s from "
                    f"{dist * 1000:.0f} mm (contraction rate {rate:.3f} /s) but --max-time is {max_time:.0f} s; "
                    "it may stop short. Train with `lfd train-seds --min-rate 0.5` for a bounded arrival time.",
                    fg=typer.colors.YELLOW, err=True)
