"""The DS-run set-up shared by ``lfd run-ds`` and ``lfd build-tower``: one learned motion to one target,
run as the practical's DSTest runs it. Models are any
:class:`~lfd.learn.dynamical_system.DynamicalSystem` (SEDS or LPV-DS files, opened by
:func:`~lfd.learn.dynamical_system.load_ds`).

:func:`run_ds_to` takes a world-frame target and a tool yaw, converts the target to the Katana base
frame (the frame of the demonstrations and the model), builds the reference's constraints — a floor
(default: 2 cm above the table top; a target below it lowers it) and the keep-out region of
:func:`~lfd.tasks.katana.ds.constraints.katana_keep_out` at that yaw — and calls
:func:`~lfd.tasks.katana.ds.loop.run_ds` (DS reference through IK to the servos; the reach is checked
before anything moves). :func:`run_ds_session` is the whole ``lfd run-ds`` job: cell set-up, random
initial posture, the run, the model's own simulation, files and metrics.

Frames: ``_world`` names are in the world frame, the rest in the Katana base frame [m]; yaws [rad, world].
"""

from __future__ import annotations

from contextlib import nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from lfd.control.motion import Observer, move_to_joints
from lfd.errors import DataFileError, InvalidInputError, MotionError
from lfd.io.demos import Demo, write_demos
from lfd.io.metrics import write_metrics
from lfd.learn.dynamical_system import DynamicalSystem, load_ds
from lfd.robots.arm import Arm
from lfd.robots.ik import IKSolver
from lfd.robots.katana import KATANA, world_to_base
from lfd.sim.cell import Cell
from lfd.sim.viewer import LiveViewer, chain, check_viewer
from lfd.tasks.katana.demo_recording import TASKS, katana_teaching_setup, read_demo_file, sample_initial_posture
from lfd.tasks.katana.ds.constraints import katana_keep_out, table_floor
from lfd.tasks.katana.ds.loop import DSRun, current_yaw, reach_check, run_ds, simulate_ds, tracking_deviation
from lfd.tasks.katana.setup import park_blocks
from lfd.validation import check_array, check_choice, check_number, check_out_folder
from lfd.viz.katana_plots import plot_ds_run
from lfd.viz.video import StreamingVideo


def run_ds_to(cell: Cell, ik: IKSolver, model: DynamicalSystem, target_world: npt.ArrayLike, yaw: float, *,
              floor_world: float | None = None, keep_out: bool = True, max_time: float = 20.0,
              observer: Observer | None = None, check_reach: bool = True, **kwargs: Any) -> DSRun:
    """Drive the Katana's tool to ``target_world`` (3,) [m, world] with the DS ``model`` at tool ``yaw``.

    Args:
        floor_world: lowest reference height [m, world] (None: 2 cm above the table top).
        keep_out: keep the reference out of the reach hole and the pedestal's surroundings.
        kwargs: passed to :func:`~lfd.tasks.katana.ds.loop.run_ds` (``stop_tol``, ``max_speed``...).

    Raises:
        UnreachableError: the target has no top-down IK solution (nothing moved).
    """
    tgt = world_to_base(cell, check_array(target_world, "target_world", (3,)))
    if floor_world is None:
        floor = table_floor(cell, KATANA)
    else:
        floor = float(world_to_base(cell, np.array([0.0, 0.0, floor_world]))[2])
    ko = katana_keep_out(cell, KATANA, yaw) if keep_out else None
    return run_ds(cell, KATANA, model, tgt, ik=ik, yaw=yaw, floor_z=floor, keep_out=ko, max_time=max_time,
                  check_reach=check_reach, observer=observer, **kwargs)


# ------------------------------------------------------------------ the run-ds job
@dataclass(frozen=True)
class DSRunConfig:
    """``lfd run-ds`` settings (validated by :meth:`validate` before any work).

    Targets are in ``frame`` (``base`` = katana_base, or ``world``) [m]; ``yaw`` [rad, world] None keeps
    the initial posture's.
    """

    task: str
    target: tuple[float, float, float]
    frame: str = "base"
    seed: int = 0
    yaw: float | None = None
    move_target_at: float | None = None
    new_target: tuple[float, float, float] | None = None
    model_path: Path | None = None
    demos_path: Path | None = None
    out: Path | None = None
    video: bool = True
    max_time: float = 20.0
    viewer: bool = False

    def validate(self) -> DSRunConfig:
        check_choice(self.task, TASKS, "task")
        if self.viewer:
            check_viewer()
        check_choice(self.frame, ("base", "world"), "--frame", plural="frames")
        if (self.move_target_at is None) != (self.new_target is None):
            given, missing = (("--move-target-at", "--new-target") if self.new_target is None
                              else ("--new-target", "--move-target-at"))
            raise InvalidInputError(f"{given} was given without {missing}: give both (move the target at T [s] "
                                    "to X Y Z [m]) or neither")
        check_number(self.max_time, "--max-time", minimum=0, min_open=True, unit="s")
        if self.move_target_at is not None:
            check_number(self.move_target_at, "--move-target-at", minimum=0, maximum=self.max_time, max_open=True,
                         unit="s")
        if self.yaw is not None:
            check_number(self.yaw, "--yaw", unit="rad")
        for name, value in (("--target", self.target), ("--new-target", self.new_target)):
            if value is not None and not np.all(np.isfinite(np.asarray(value, dtype=float))):
                raise InvalidInputError(f"{name}: expected three finite numbers X Y Z [m], got {tuple(value)}")
        return self

    def model_file(self, data: Path) -> Path:
        return self.model_path or data / "models" / f"seds_{self.task}.h5"

    def out_dir(self, data: Path) -> Path:
        return self.out or data / "runs" / f"ds_{self.task}_seed{self.seed}"


@dataclass(frozen=True)
class DSSession:
    """Outcome of :func:`run_ds_session`: the run, its metrics and the files written."""

    run: DSRun
    metrics: dict[str, Any]
    files: dict[str, Path | None] = field(default_factory=dict)
    warning: str = ""


def rate_warning(model: DynamicalSystem, start_base: np.ndarray, target_base: np.ndarray, max_time: float,
                 tol: float = 0.001) -> str:
    """A warning when the model's guaranteed contraction cannot bring the tool within ``tol`` [m] of the
    target in ``max_time`` [s]: ``|x(t)| <= |x0| exp(-r t)`` with ``r = -check_stability() / 2`` (SEDS:
    ``max eig(A_k + A_k^T)``; LPV-DS: the same in its Lyapunov metric ``P``)."""
    rate = -model.check_stability() / 2.0
    dist = float(np.linalg.norm(start_base - target_base))
    bound = np.log(max(dist, tol) / tol) / rate
    if bound <= max_time:
        return ""
    return (f"warning: this model only guarantees arriving within {bound:.0f} s from {dist * 1000:.0f} mm "
            f"(contraction rate {rate:.3f} /s) but --max-time is {max_time:.0f} s; it may stop short. "
            "Train with `lfd train-seds --min-rate 0.5` for a bounded arrival time.")


def write_run_file(run: DSRun, path: str | Path, task: str = "") -> Path:
    """The executed trajectory as an ``lfd.demos/1`` file (:func:`lfd.io.demos.write_demos`: one group
    ``demo_000``; extra datasets ``ref`` (the DS reference) and ``target_t`` (target in force))."""
    demo = Demo(run.t, run.pos, np.gradient(run.pos, run.t, axis=0), run.target, joints=run.joints, quat=run.quat)
    return write_demos(path, [demo], task=task, frame=run.frame,
                       attrs={"generator": "lfd run-ds (executed trajectory)"},
                       extra=[{"ref": run.ref, "target_t": run.target_t}])


def run_ds_session(config: DSRunConfig, *, data: Path, status: Any = None,
                   on_warning: Any = None) -> DSSession:
    """The whole ``lfd run-ds`` job: load the model, park the blocks, refuse unreachable targets, go to
    a seeded random initial posture, run the DS (floor and keep-out), simulate the DS alone, write
    ``trajectory.h5``, ``ds_run.png``, ``video.mp4`` and ``metrics.json`` into the output folder.

    ``status(text)`` (optional) is a context manager factory shown while the DS runs; ``on_warning(text)``
    is called before the run when the model cannot guarantee arriving within ``max_time``.
    """
    cfg = config.validate()
    model_file = cfg.model_file(data)
    if not model_file.is_file():
        raise DataFileError(f"{model_file}: DS model file not found; train one with `lfd train-seds --demos "
                            f"{data / 'demos' / (cfg.task + '.h5')} --out {model_file}` or pass --model "
                            "(a SEDS or LPV-DS file)")
    model = load_ds(model_file)
    if model.d != 3:
        raise InvalidInputError(f"{model_file}: the model is {model.d}-D; run-ds needs a 3-D model of tool "
                                "positions in the arm's base frame (trained on `lfd collect demos` files)")
    out_dir = check_out_folder(cfg.out_dir(data))
    demos_file = cfg.demos_path or data / "demos" / f"{cfg.task}.h5"
    if cfg.demos_path is not None and not demos_file.is_file():
        raise DataFileError(f"{demos_file}: demonstration file not found")
    demos_rel = [d.pos - d.target for d in read_demo_file(demos_file)[0]] if demos_file.is_file() else []
    if demos_rel and demos_rel[0].shape[1] != model.d:
        raise InvalidInputError(f"{demos_file}: the demonstrations are {demos_rel[0].shape[1]}-D but the model is "
                                f"{model.d}-D")
    cell = Cell.load("katana")
    setup = katana_teaching_setup(cfg.task)
    park_blocks(cell, at_xy=setup.park_xy)
    tgt = np.asarray(cfg.target, dtype=float)
    new_tgt = None if cfg.new_target is None else np.asarray(cfg.new_target, dtype=float)
    if cfg.frame == "world":
        tgt = world_to_base(cell, tgt)
        new_tgt = None if new_tgt is None else world_to_base(cell, new_tgt)
    ik = IKSolver(cell, KATANA)
    arm = Arm(cell, KATANA)
    # refuse unreachable targets before anything moves (checked again with the run's yaw below)
    reach_check(cell, KATANA, ik, tgt, 0.0 if cfg.yaw is None else cfg.yaw)
    if new_tgt is not None:
        reach_check(cell, KATANA, ik, new_tgt, 0.0 if cfg.yaw is None else cfg.yaw)
    rng = np.random.default_rng(cfg.seed)
    q0 = sample_initial_posture(cell, KATANA, ik, setup, rng, target_base=tgt)[1]
    yaw_run = cfg.yaw
    if yaw_run is None:
        arm.teleport(q0)  # probe only: read the initial posture's yaw, then back home
        yaw_run = current_yaw(arm)
        cell.reset()
        park_blocks(cell, at_xy=setup.park_xy)
        reach_check(cell, KATANA, ik, tgt, yaw_run)
        if new_tgt is not None:
            reach_check(cell, KATANA, ik, new_tgt, yaw_run)
    res = move_to_joints(arm, q0, speed_scale=0.5)
    if not res.success:
        raise MotionError(f"could not reach the initial posture: {res.reason}")
    warning = rate_warning(model, world_to_base(cell, arm.tool_pose()[0][None])[0], tgt, cfg.max_time)
    if warning and on_warning is not None:
        on_warning(warning)
    out_dir.mkdir(parents=True, exist_ok=True)
    rec = StreamingVideo(cell, out_dir / "video.mp4", "front", width=640, height=480, fps=25.0) if cfg.video else None
    live = LiveViewer(cell) if cfg.viewer else None
    if rec is not None:
        rec.snapshot()
    floor = table_floor(cell, KATANA)  # the DS reference stays 2 cm above the table top
    keep_out = katana_keep_out(cell, KATANA, yaw_run)
    with (status(f"running the {cfg.task} DS") if status is not None else nullcontext()):
        run = run_ds(cell, KATANA, model, tgt, ik=ik, yaw=yaw_run, move_target_at=cfg.move_target_at,
                     new_target=new_tgt, max_time=cfg.max_time, check_reach=False, observer=chain(rec, live),
                     floor_z=floor,
                     keep_out=keep_out)
    sim = simulate_ds(model, run.pos[0], run.target_t[0], max_time=cfg.max_time, move_target_at=cfg.move_target_at,
                      new_target=new_tgt, floor_z=floor, keep_out=keep_out)
    out_dir.mkdir(parents=True, exist_ok=True)
    traj = write_run_file(run, out_dir / "trajectory.h5", cfg.task)
    png = plot_ds_run(run, demos_rel, sim, out_dir / "ds_run.png", title=f"{cfg.task}: executed vs DS simulation")
    mp4 = rec.close() if rec is not None else None
    if live is not None:
        live.close()
    cell.close()
    metrics = {"task": cfg.task, "seed": cfg.seed, "model": model_file, **run.metrics(),
               "sim_vs_executed": tracking_deviation(run.pos, sim),
               "moved_target": None if new_tgt is None else {"at_s": cfg.move_target_at, "new_target": new_tgt},
               "files": {"trajectory": traj, "plot": png, "video": mp4}}
    mpath = write_metrics(out_dir / "metrics.json", metrics)
    return DSSession(run, metrics, {"trajectory": traj, "plot": png, "video": mp4, "metrics": mpath}, warning)


__all__ = ["DSRunConfig", "DSSession", "rate_warning", "run_ds_session", "run_ds_to", "write_run_file"]
