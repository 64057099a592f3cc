"""``lfd learn-pushing``: push-to over a sequence of seeded goals, learning from every push it makes.

Defaults (under ``$LFD_DATA`` or ``./data``): outputs in ``learn_pushing/<object>_<surface>/``, the experience
(every executed push, a push dataset) in ``experience.h5`` there.
"""

from __future__ import annotations

from pathlib import Path

import typer

from lfd.cli.app import app
from lfd.cli.prior_options import own_pushes_option, prior_data_option, prior_option


@app.command("learn-pushing")
def learn_pushing_cmd(
    ctx: typer.Context,
    object_name: str = typer.Option(..., "--object", help="ball, duck, brick, can or slab."),
    surface: str = typer.Option(..., "--surface", help="wood or rubber."),
    goals: int = typer.Option(10, "--goals", help="Goals in the sequence."),
    model_path: Path | None = typer.Option(None, "--model", help="Linear push model to start from (lfd train-push "
                                           "--model linear) [default: none: the experience's pushes alone, an "
                                           "empty one assuming the object travels the commanded length]."),
    prior_kind: str = prior_option(),
    prior_data: list[Path] = prior_data_option(),
    own_pushes: int = own_pushes_option(),
    learn: Path | None = typer.Option(None, "--learn", help="Experience file (push dataset; created if missing) "
                                      "[default: <out>/experience.h5]."),
    prior_strength: float = typer.Option(10.0, "--prior-strength", help="How many pushes the starting model "
                                         "counts as against the learned ones."),
    update: bool = typer.Option(True, "--update/--no-update", help="--no-update: record every push but keep "
                                "planning with the starting model (the not-learning baseline)."),
    tolerance: float = typer.Option(0.03, "--tolerance", help="Goal tolerance [m] (by vision)."),
    max_pushes: int = typer.Option(10, "--max-pushes", help="Pushes per goal before giving it up."),
    planner: str = typer.Option("inverse", "--planner", help="inverse or forward."),
    seed: int = typer.Option(0, "--seed", help="Goals, placements, depth noise."),
    out: Path | None = typer.Option(None, "--out", help="Output folder "
                                    "[default: data/learn_pushing/<object>_<surface>]."),
) -> None:
    """Push the object to one seeded goal after another, learning from every push: each executed push is added
    to the experience file and the next plan uses the model updated with it. An object the cameras see outside
    the region is put back. Writes learning_curve.json / .png (per goal: experience before it, reached by ground
    truth, pushes, direct-line count), learned_model.h5, metrics.json and report.html."""
    from rich.console import Console

    from lfd.cli.progress import print_wrote, progress
    from lfd.cli.stages import command_line_of
    from lfd.io.metrics import write_metrics
    from lfd.paths import default_data_dir
    from lfd.tasks.ur10.learning_campaign import CURVE_JSON, CURVE_PNG, LearnPushingConfig, learn_pushing
    from lfd.tasks.ur10.prior_sources import starting_point
    from lfd.validation import check_number, check_out_file, check_out_folder
    from lfd.viz.report import write_report

    check_number(prior_strength, "--prior-strength", minimum=0, min_open=True)
    config = LearnPushingConfig(object_name, surface, goals=goals, seed=seed, tolerance=tolerance,
                                max_pushes=max_pushes, planner=planner).validate()
    out_dir = check_out_folder(out or default_data_dir() / "learn_pushing" / f"{object_name}_{surface}")
    learn_path = check_out_file(learn or out_dir / "experience.h5", (".h5", ".hdf5"), "--learn")
    start = starting_point(prior_kind, prior_data, object_name=object_name, surface=surface, own_pushes=own_pushes,
                           model_path=model_path)
    experience = start.experience(learn_path, object_name, surface, prior_strength, update=update)
    console = Console()
    prior_name = "the shape prior" if start.shape_prior else start.prior.name
    console.print(f"learning by doing: {goals} goals for the {object_name} on {surface}, starting from "
                  f"{prior_name} (counts as {prior_strength:g} pushes), "
                  f"{experience.own_pushes} own pushes and {experience.prior_pushes} pushes in {learn_path}")
    with progress(f"{object_name} on {surface}: goals", goals, console=console) as report:

        def on_goal(k: int, row: dict) -> None:
            report(k + 1, goals, f"goal {k + 1}: {row['stop_reason']} in {row['pushes']} pushes")

        doc = learn_pushing(config, experience, out_dir, on_goal=on_goal, start=start)
    model_file = experience.save_learned(out_dir / "learned_model.h5")
    s = doc["summary"]
    metrics = {"config": doc["config"], **s, "model_start": experience.learner.prior.name, "prior": doc["prior"],
               "prior_strength": prior_strength,
               "update": update,
               "experience": str(learn_path), "experience_pushes": experience.learner.n}
    metrics_file = write_metrics(out_dir / "metrics.json", metrics)
    console.print(f"[green]{s['goals']} goals[/]: reached {s['reached_true'] * 100:.0f} % by ground truth "
                  f"(first half {s['first_half_reached'] * 100:.0f} %, second half "
                  f"{s['second_half_reached'] * 100:.0f} %), pushes / direct line {s['ratio_to_direct']:.2f}; "
                  f"{experience.learner.n} pushes learned")
    page = write_report(out_dir, f"lfd learn-pushing: the {object_name} on {surface}", {
        "goals": s["goals"], "reached (ground truth)": round(s["reached_true"], 3),
        "first half reached": round(s["first_half_reached"], 3),
        "second half reached": round(s["second_half_reached"], 3),
        "pushes / direct line": round(s["ratio_to_direct"], 3), "pushes learned": experience.learner.n,
        "start model": experience.learner.prior.name, "prior": start.kind, "learning": update},
        command=command_line_of(ctx))
    print_wrote([out_dir / CURVE_JSON, out_dir / CURVE_PNG, model_file, metrics_file, page], console=console)
