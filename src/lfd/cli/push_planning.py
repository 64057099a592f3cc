"""``lfd push-to`` (closed-loop pushing to a goal) and ``lfd reachability`` (the push heat map).

Defaults (under ``$LFD_DATA`` or ``./data``): the model
``models/push/push-frame_<kind>/<object>_<surface>/model.h5`` (``lfd train-push``; the kind per pair chosen by
the held-out rule, :mod:`lfd.tasks.ur10.push_model_choice`), outputs ``push_to/<object>_<surface>/`` and
``reachability/<object>/``. ``push-to`` plans with the kinematic screen (``--no-screen``: off) and a reachability
map only when given one (``--reachability``).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import typer

from lfd.cli.app import app
from lfd.cli.prior_options import own_pushes_option, prior_data_option, prior_option

if TYPE_CHECKING:
    from lfd.tasks.ur10.cell import PushCell


def default_model_path(object_name: str, surface: str, data: Path | None = None) -> Path:
    """Where ``push-to`` looks for a model when ``--model`` is not given (under ``data``, default the data root)."""
    from lfd.paths import default_data_dir
    from lfd.tasks.ur10.push_model_choice import push_to_model_kind

    root = default_data_dir() if data is None else data
    kind = push_to_model_kind(object_name, surface)
    return root / "models" / "push" / f"push-frame_{kind}" / f"{object_name}_{surface}" / "model.h5"


#: The pushes of the default push-to model per object and surface (the measured configuration): 2-12 cm pushes,
#: short 0.5-4 cm ones and nudges that stop the tool up to 5 cm before the object's centre, each its own seed.
PUSH_SETS = (("pushes", 80, (0.02, 0.12), 11, None), ("short", 36, (0.005, 0.04), 12, 0.0),
             ("nudge", 60, (-0.05, 0.005), 13, 0.0))
#: About how long :func:`push_model_steps` take on 2 cores with 2 workers (the command prints it) [min].
SETUP_MINUTES_2_CORES = "1-2"
#: ``--help`` text of the goal: frame and region (values of :mod:`lfd.sim.ur10_scene`).
GOAL_HELP = ("Goal X Y [m] in the world frame (origin at the table centre, x and y along the table, z up); "
             "inside the pushable region: within 0.6 m of the table centre and at least 0.25 m from the arm's "
             "axis at (0, 0.06). Negative values need no '--' (nor as the arguments X Y).")


def default_setup_workers() -> int:
    """Workers for the collections that make a missing model: this machine's CPUs, at most 4 (any number gives
    the same trials, so the model does not depend on it)."""
    import os

    return max(1, min(4, os.cpu_count() or 1))


def push_model_steps(data: Path, object_name: str, surface: str, seed_offset: int = 0,
                     workers: int = 1) -> list[tuple[str, list[str]]]:
    """The commands (title, argv) that make the default push-to model of ``object_name`` on ``surface``: three
    collections (:data:`PUSH_SETS`, each with ``workers`` processes) and one pooled ``train-push`` (push-frame
    linear, the length as an input, fitted to every push), into ``<data>/pushes/`` and
    ``<data>/models/push/push-frame_linear/``; for a pair whose held-out rule chose another kind (the GP), one more
    pooled ``train-push`` of that kind on the same files, into :func:`default_model_path`."""
    key = f"{object_name}_{surface}"
    steps, files = [], []
    for name, n, (lo, hi), seed, image_hz in PUSH_SETS:
        path = data / "pushes" / (key if name == "pushes" else f"{key}_{name}") / "pushes.h5"
        files.append(str(path))
        argv = ["collect", "pushes", "--object", object_name, "--surface", surface, "--n", str(n),
                "--distance-range", str(lo), str(hi), "--keep-reachable", "--seed", str(seed + seed_offset),
                "--out", str(path)]
        if workers > 1:
            argv += ["--workers", str(workers)]
        if image_hz is not None:
            argv += ["--image-hz", f"{image_hz:g}"]
        steps.append((f"{n} {name} trials ({lo * 100:g} to {hi * 100:g} cm)", argv))
    default = default_model_path(object_name, surface, data)
    for kind in dict.fromkeys(("linear", default.parents[1].name.removeprefix("push-frame_"))):
        steps.append((f"the push model (pooled, push-frame {kind})",
                      ["train-push", *files, "--pool", "--features", "push-frame", "--model", kind, "--distance",
                       "yes", "--fit-on", "all", "--out", str(data / "models" / "push" / f"push-frame_{kind}")]))
    return steps


@app.command("push-to", context_settings={"ignore_unknown_options": True})  # "-0.3" is a goal, not an option
def push_to_cmd(
    ctx: typer.Context,
    x: float | None = typer.Argument(None, help="Goal x [m, world] (or --goal X Y)."),
    y: float | None = typer.Argument(None, help="Goal y [m, world]."),
    goal: tuple[float, float] | None = typer.Option(None, "--goal", help=GOAL_HELP),
    object_name: str = typer.Option(..., "--object", help="ball, duck or brick."),
    surface: str = typer.Option(..., "--surface", help="wood or rubber."),
    tolerance: float = typer.Option(0.03, "--tolerance", help="Goal tolerance [m] (by vision)."),
    max_pushes: int = typer.Option(10, "--max-pushes", help="Give up after this many pushes."),
    model_path: Path | None = typer.Option(
        None, "--model", help="Push-effect model file (lfd train-push) [default: "
        "<data>/models/push/push-frame_<kind>/<object>_<surface>/model.h5, the kind (gp or linear) the held-out "
        "scores chose for the pair; made first when missing]."),
    planner: str = typer.Option("inverse", "--planner", help="inverse (the study's A* over the inverted model) "
                                "or forward (A* with the forward model)."),
    reachability: Path | None = typer.Option(None, "--reachability", help="Also bound the plans by this "
                                             "reachability map (lfd reachability) [default: none; the kinematic "
                                             "screen judges every push exactly]."),
    screen: bool = typer.Option(True, "--screen/--no-screen", help="Plan only with pushes the UR-10's closed-form "
                                "IK can execute (the kinematic screen)."),
    spread: bool = typer.Option(True, "--spread/--no-spread", help="Plan with the model's predictive spread: the "
                                "last push costs 1 + its chance to miss the tolerance, the first push is aimed by "
                                "its expected squared miss (no effect for a model without one)."),
    start: tuple[float, float] | None = typer.Option(None, "--start", help="Place the object at X Y first "
                                                     "[default: a random placement from --seed]."),
    video: bool = typer.Option(False, "--video", help="Also write push_to.mp4 (side camera)."),
    learn: Path | None = typer.Option(None, "--learn", help="Learn by doing: append every executed push to this "
                                      "push dataset (created if missing; one of this object and surface) and plan "
                                      "each push with the model updated by all its pushes. Starts from --model "
                                      "when given, else from --prior and the dataset's pushes. Writes "
                                      "learned_model.h5."),
    prior_kind: str = prior_option(),
    prior_data: list[Path] = prior_data_option(),
    own_pushes: int = own_pushes_option(),
    prior_strength: float = typer.Option(10.0, "--prior-strength", help="With --learn: how many pushes the "
                                         "starting model counts as against the learned ones."),
    setup_workers: int | None = typer.Option(None, "--setup-workers", help="Processes for the collections "
                                             "that make a missing model [default: the CPUs, at most 4; the "
                                             "trials, and so the model, are the same for any number]."),
    obstacles: int = typer.Option(0, "--obstacles", help="Place this many fixed boxes (0 to 6, sides 6-14 cm, "
                                  "4-8 cm high) on the table from --seed; the cameras find them and the plans "
                                  "keep the object's path and the arm's push line clear of them."),
    ignore_obstacles: bool = typer.Option(False, "--ignore-obstacles", help="With --obstacles: plan as if the "
                                          "table were empty (the baseline; contacts are still counted)."),
    seed: int = typer.Option(0, "--seed", help="Placement, depth noise, the obstacles' layout."),
    out: Path | None = typer.Option(None, "--out", help="Output folder [default: data/push_to/<object>_<surface>]."),
    viewer: bool = typer.Option(False, "--viewer", help="Watch it live in MuJoCo's viewer, paced to real time "
                                "(needs a display; refused with the reason when there is none)."),
) -> None:
    """Push the object to the goal in a closed loop: observe with the cameras, plan, push once, replan.

    Without --model and with no model at the default path, the default model is made first with lfd commands
    (three seeded push collections and one pooled train-push; each command is printed, a few minutes on 2
    cores). Writes metrics.json (pushes taken, direct-line count, first plan's count, final error by vision
    and by ground truth), paths.png (planned vs executed) and with --video push_to.mp4.
    """
    import time

    from rich.console import Console

    from lfd.cli.progress import print_wrote
    from lfd.cli.stages import command_line_of, run_steps
    from lfd.errors import DataFileError, InvalidInputError
    from lfd.paths import default_data_dir
    from lfd.tasks.ur10.push_to import push_to
    from lfd.tasks.ur10.push_to_config import PushToConfig
    from lfd.validation import check_number, check_out_file, check_out_folder
    from lfd.viz.report import write_report

    if setup_workers is not None:
        check_number(setup_workers, "--setup-workers", minimum=1, integer=True)
    check_number(prior_strength, "--prior-strength", minimum=0, min_open=True)
    if goal is None and (x is None or y is None):
        raise InvalidInputError("give the goal as --goal X Y (or as the two arguments X Y)")
    if goal is not None and x is not None:
        raise InvalidInputError("give the goal once: --goal X Y or the arguments X Y, not both")
    gx, gy = goal if goal is not None else (x, y)
    config = PushToConfig(object_name, surface, (float(gx), float(gy)), tolerance=tolerance,  # type: ignore[arg-type]
                          max_pushes=max_pushes, planner=planner, seed=seed,
                          start=tuple(start) if start else None,  # type: ignore[arg-type]
                          video=video, kinematic_screen=screen, viewer=viewer, obstacles=obstacles,
                          avoid_obstacles=not ignore_obstacles, use_spread=spread).validate()
    out_dir = check_out_folder(out or default_data_dir() / "push_to" / f"{object_name}_{surface}")
    console = Console()
    t0 = time.perf_counter()
    mpath = model_path or default_model_path(object_name, surface)
    if model_path is not None and not mpath.exists():
        raise DataFileError(f"--model {mpath}: push model not found")
    rmap = None
    if reachability is not None:  # read before any model is made: a bad map is refused at once
        from lfd.io.reachability_map import load_reachability

        rmap = load_reachability(reachability)
    setup_s: dict[str, float] = {}
    experience, starting = None, None
    if learn is not None:  # the starting point shared with learn-pushing (lfd.tasks.ur10.prior_sources)
        from lfd.tasks.ur10.prior_sources import starting_point

        check_out_file(learn, (".h5", ".hdf5"), "--learn")
        starting = starting_point(prior_kind, prior_data, object_name=object_name, surface=surface,
                                  own_pushes=own_pushes, model_path=model_path)
        experience = starting.experience(learn, object_name, surface, prior_strength)
    elif prior_kind != "travel" or prior_data:
        raise InvalidInputError(f"--prior {prior_kind} / --prior-data: a prior is where learning starts; give "
                                "--learn DATASET too")
    elif not mpath.exists():
        workers = setup_workers or default_setup_workers()
        steps = push_model_steps(default_data_dir(), object_name, surface, workers=workers)
        console.print(f"[yellow]no push model for the {object_name} on {surface} at {mpath}: making it first with "
                      f"the stages' defaults ({len(steps)} steps, {workers} worker{'s' * (workers > 1)}; about "
                      f"{SETUP_MINUTES_2_CORES} minutes on 2 cores)[/]")
        setup_s = run_steps(steps, console=console, label="model step")
    from lfd.io.push_models import load_push_model

    model = experience.model() if experience is not None else load_push_model(
        mpath, object_name=object_name, surface=surface)
    prepare = None
    if experience is not None and starting is not None:
        prior_name = "the shape prior (mapped once the cameras measure the object)" if starting.shape_prior else \
            experience.learner.prior.name
        console.print(f"learning by doing: {experience.prior_pushes} pushes in {learn} and {experience.own_pushes} "
                      f"own pushes to start from, the prior {prior_name} counting as {prior_strength:g}")
        if starting.shape_prior is not None:
            from lfd.tasks.ur10.learning_campaign import STREAM_SHAPE, campaign_rng
            from lfd.tasks.ur10.prior_sources import adopt_shape_prior

            exp, st = experience, starting

            def prepare(cell_ctx: PushCell) -> None:
                adopt_shape_prior(cell_ctx, exp, st, campaign_rng(seed, STREAM_SHAPE, 0))
    first_push_s: list[float] = []

    def on_push(done: int, most: int) -> None:
        if done == 1 and not first_push_s:
            first_push_s.append(time.perf_counter() - t0)
        status.update(f"push {done} of at most {most}")

    from lfd.tasks.ur10.push_obstacles import push_to_layout

    layout = push_to_layout(config)  # drawn once: the redraws are shown here, the same layout is pushed among
    for line in (layout.redraws if layout is not None else ()):
        console.print(f"[yellow]obstacle layout redrawn: {line}[/]")
    with console.status(f"pushing the {object_name} to ({gx:.3f}, {gy:.3f})") as status:
        result, files = push_to(config, model, out_dir, reachability=rmap, on_push=on_push, experience=experience,
                                prepare=prepare, layout=layout)
    if setup_s or first_push_s or starting is not None:  # the set-up's cost beside the run's figures, and the prior
        from lfd.io.metrics import read_metrics, write_metrics

        extra: dict[str, object] = {} if starting is None or experience is None else {"learning": {
            "prior": starting.info, "experience": str(learn), "pushes_learned": experience.learner.n}}
        write_metrics(files["metrics"], {**read_metrics(files["metrics"]), "model_setup_s": setup_s,
                                         "first_push_after_s": round(first_push_s[0], 2) if first_push_s else None,
                                         **extra})
    colour = "green" if result.reached_true else "red"
    console.print(f"[{colour}]{result.stop_reason}[/]: {result.pushes} pushes (direct line {result.direct_line}, "
                  f"first plan {result.first_plan_pushes}) with {result.model} / {result.planner}; final error "
                  f"{result.final_err_vision_m * 100:.1f} cm by vision, {result.final_err_true_m * 100:.1f} cm true; "
                  f"map {'used' if rmap is not None else 'none'}"
                  + (f"; first push done {first_push_s[0]:.0f} s after the command started" if first_push_s else ""))
    headline = {
        "stop": result.stop_reason, "reached (by ground truth)": result.reached_true, "pushes": result.pushes,
        "direct-line count": result.direct_line,
        "final error by vision [cm]": round(result.final_err_vision_m * 100, 2),
        "final error, true [cm]": round(result.final_err_true_m * 100, 2), "model": result.model,
        "planner": result.planner}
    if obstacles:
        headline |= {"obstacles (placed / sensed near the region)": f"{obstacles} / {len(result.obstacles_sensed)}",
                     "planner avoids them": result.avoid_obstacles,
                     "shortest obstacle-free path count": result.free_path_count,
                     "object-obstacle contact steps (true)": result.object_obstacle_contact_steps,
                     "arm-obstacle contact steps (true)": result.arm_obstacle_contact_steps}
    page = write_report(out_dir, f"lfd push-to: the {object_name} on {surface} to ({gx:.3f}, {gy:.3f})", headline,
                        command=command_line_of(ctx))
    print_wrote([*files.values(), page], console=console)


@app.command("reachability")
def reachability_cmd(
    object_name: str = typer.Option(..., "--object", help="ball, duck or brick."),
    step: float = typer.Option(0.05, "--step", help="Grid step [m]."),
    workers: int = typer.Option(1, "--workers", help="Parallel workers (each loads its own cell)."),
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

    from lfd.cli.progress import print_wrote, progress
    from lfd.parallel import BackendOptions
    from lfd.paths import default_data_dir
    from lfd.tasks.ur10.reachability import ReachabilityConfig, compute_reachability, write_reachability
    from lfd.validation import check_number, check_out_folder

    check_number(workers, "--workers", minimum=1, integer=True)
    config = ReachabilityConfig(object_name, step=step, workers=workers, distance=distance, seed=seed).validate()
    BackendOptions(backend, workers, ray_address).validate()
    out_dir = check_out_folder(out or default_data_dir() / "reachability" / object_name)
    console = Console()
    t0 = time.perf_counter()
    with progress(f"{object_name}: grid points", console=console) as report:
        rmap = compute_reachability(config, progress=report, backend=backend, ray_address=ray_address)
    files, metrics = write_reachability(rmap, config, out_dir, wall_s=time.perf_counter() - t0)
    console.print(f"[green]{metrics['points_computed']} points x {metrics['directions']} directions[/] in "
                  f"{metrics['wall_s']:.0f} s: {metrics['pushable_share'] * 100:.1f} % of the pushes can be executed; "
                  f"{metrics['points_with_any'] } points with at least one; reasons {metrics['reasons']}")
    print_wrote(files.values(), console=console)
