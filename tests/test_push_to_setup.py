"""push-to sets itself up: pooled train-push, goals a person can type, and the commands that make its model."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import typer
import typer.main
from typer.testing import CliRunner

from lfd.cli import app
from lfd.cli.push_planning import default_model_path, push_model_steps
from lfd.io.push_models import load_push_model
from lfd.learn.push_effect import DISTANCE_RANGE_META
from lfd.tasks.ur10.push_geometry import in_region, nearest_in_region
from test_push_models import write_dataset

runner = CliRunner()


def test_train_push_pools_the_files_of_one_object_and_fits_the_saved_model_to_all(tmp_path):
    a = write_dataset(tmp_path / "a.h5", 30, seed=1).path
    b = write_dataset(tmp_path / "b.h5", 20, seed=2).path
    duck = write_dataset(tmp_path / "d.h5", 25, obj="duck", surface="rubber", seed=3).path
    out = tmp_path / "out"
    r = runner.invoke(app, ["train-push", str(a), str(b), str(duck), "--pool", "--features", "push-frame",
                            "--model", "linear", "--fit-on", "all", "--out", str(out)])
    assert r.exit_code == 0, r.output
    runs = json.loads((out / "metrics.json").read_text())["runs"]
    assert sorted(runs) == ["brick_wood", "duck_rubber"]  # one model per object and surface
    assert runs["brick_wood"]["counts"]["used"] == 50 and runs["brick_wood"]["fit_on"] == "all"
    assert runs["brick_wood"]["test"]["n"] == 6 + 4  # each file split 80:20 on its own
    m = load_push_model(out / "brick_wood" / "model.h5")
    assert m.extra["n_train"] == 50 and m.extra["datasets"] == [str(a), str(b)]
    assert len(m.extra[DISTANCE_RANGE_META]) == 2
    assert r.output.strip().splitlines()[-1].startswith("wrote: ")


def test_pool_and_universal_exclude_each_other(tmp_path):
    a = write_dataset(tmp_path / "a.h5", 20).path
    r = runner.invoke(app, ["train-push", str(a), "--pool", "--universal"])
    assert r.exit_code == 2 and "exclude each other" in r.output


def test_goal_outside_the_region_names_the_nearest_reachable_goal(tmp_path):
    r = runner.invoke(app, ["push-to", "--goal", "-0.9", "0.0", "--object", "brick", "--surface", "wood",
                            "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "outside the pushable region" in r.output and "(-0.590, 0.000)" in r.output
    assert not (tmp_path / "o").exists()
    r = runner.invoke(app, ["push-to", "0.3", "0.2", "--goal", "0.3", "0.2", "--object", "brick", "--surface", "wood"])
    assert r.exit_code == 2 and "give the goal once" in r.output


def test_nearest_in_region_is_inside_and_no_farther_than_any_region_point():
    rng = np.random.default_rng(0)
    grid = rng.uniform(-0.6, 0.6, (20000, 2))
    inside = grid[in_region(grid, 0.01)]
    for p in ([0.9, 0.1], [0.0, 0.1], [-0.7, -0.7]):
        q = nearest_in_region(p)
        assert in_region(q, 0.01 - 1e-9)[0]
        assert np.linalg.norm(q - p) <= np.linalg.norm(inside - p, axis=1).min() + 1e-3


def test_the_model_steps_are_valid_commands_ending_at_the_default_model(tmp_path):
    root = typer.main.get_command(app)
    steps = push_model_steps(tmp_path, "duck", "rubber")
    for _, argv in steps:
        cmd, args = root, list(argv)
        while hasattr(cmd, "get_command"):
            cmd = cmd.get_command(typer.Context(root), args.pop(0))
        cmd.make_context(argv[0], args)
    train = steps[-1][1]
    assert train[0] == "train-push" and "--pool" in train
    out = train[train.index("--out") + 1]
    assert default_model_path("duck", "rubber").name == "model.h5"
    assert str(tmp_path) in out and out.endswith("push-frame_gp")  # the held-out rule's kind for the duck
    assert default_model_path("duck", "rubber", tmp_path).parents[1] == Path(out)
    linear = steps[-2][1]  # the linear model beside it, as before
    assert linear[linear.index("--model") + 1] == "linear" and linear[-1].endswith("push-frame_linear")


def test_a_negative_goal_as_arguments_needs_no_double_dash(tmp_path):
    r = runner.invoke(app, ["push-to", "-0.9", "-0.2", "--object", "brick", "--surface", "wood"])
    assert r.exit_code == 2 and "goal (-0.900, -0.200) is outside" in r.output


def test_each_model_keeps_its_metrics_beside_it_when_another_object_trains_into_the_folder(tmp_path):
    out = tmp_path / "out"
    for obj, surface in (("brick", "wood"), ("duck", "rubber")):
        ds = write_dataset(tmp_path / f"{obj}.h5", 20, obj=obj, surface=surface).path
        r = runner.invoke(app, ["train-push", str(ds), "--features", "push-frame", "--out", str(out)])
        assert r.exit_code == 0, r.output
    assert sorted(json.loads((out / "metrics.json").read_text())["runs"]) == ["duck_rubber"]  # the last run
    brick = json.loads((out / "brick_wood" / "metrics.json").read_text())
    assert brick["counts"]["used"] == 20 and "test" in brick and brick["config"]["features"] == "push-frame"


def test_the_setup_collections_use_the_given_workers(tmp_path):
    steps = push_model_steps(tmp_path, "ball", "rubber", workers=3)
    assert all(argv[argv.index("--workers") + 1] == "3" for _, argv in steps[:-1])
    assert all("--workers" not in argv for _, argv in push_model_steps(tmp_path, "ball", "rubber"))


@pytest.mark.slow
def test_push_to_from_an_empty_data_root_makes_its_model_and_reaches_the_goal(tmp_path, monkeypatch):
    """The command a new user types, end to end: no model, so push-to makes one with lfd commands and pushes.

    The short version of CI: the three collections at a third of their default sizes, at least 12 trials each
    (train-push needs 10 usable); the same commands, the same pooled train-push. The full-size set-up is timed by
    ``experiments/push_to_fresh.py``."""
    import lfd.cli.push_planning as pp

    short = tuple((name, max(12, n // 3), lengths, seed, hz) for name, n, lengths, seed, hz in pp.PUSH_SETS)
    monkeypatch.setattr(pp, "PUSH_SETS", short)
    root = tmp_path / "data"
    r = runner.invoke(app, ["--data-dir", str(root), "push-to", "--goal", "0.3", "0.2", "--object", "ball",
                            "--surface", "rubber", "--setup-workers", "2", "--seed", "0"])
    assert r.exit_code == 0, r.output
    assert "no push model for the ball on rubber" in r.output and "[4/4] the push model" in r.output
    assert default_model_path("ball", "rubber", root).exists()
    out = root / "push_to" / "ball_rubber"
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["reached_true"] is True and metrics["final_err_true_m"] <= 0.03, r.output
    assert sorted(metrics["model_setup_s"]) == sorted(title for title, _ in pp.push_model_steps(root, "ball", "rubber"))
    assert metrics["first_push_after_s"] > 0 and (out / "report.html").exists() and (out / "paths.png").exists()
    assert r.output.strip().splitlines()[-1].startswith("wrote: ")
    assert r.output.strip().splitlines()[-1].startswith("wrote: ")
    # learning by doing from that model: every push lands in the dataset, and the learned model beside the run
    learn, out2 = root / "pushes" / "ball_rubber_learned" / "pushes.h5", root / "push_to" / "learn"
    r = runner.invoke(app, ["--data-dir", str(root), "push-to", "--start", "0.3", "0.2", "--goal", "0.4", "0.0",
                            "--object", "ball", "--surface", "rubber", "--learn", str(learn), "--model",
                            str(default_model_path("ball", "rubber", root)), "--out", str(out2), "--seed", "1"])
    assert r.exit_code == 0, r.output
    m2 = json.loads((out2 / "metrics.json").read_text())
    from lfd.io.push_dataset import PushDataset

    assert len(PushDataset.open(learn)) == m2["pushes"] > 0 and m2["model"].endswith("+learned")
    assert load_push_model(out2 / "learned_model.h5").extra["learned_pushes"] == m2["pushes"]


def test_push_to_refuses_a_learning_dataset_of_another_object_before_anything_moves(tmp_path):
    from lfd.learn.push_learning import travel_prior
    from lfd.tasks.ur10.push_experience import PushExperience

    PushExperience(tmp_path / "duck.h5", "duck", "rubber", travel_prior((0.02, 0.12)))
    r = runner.invoke(app, ["push-to", "--goal", "0.3", "0.2", "--object", "brick", "--surface", "rubber",
                            "--learn", str(tmp_path / "duck.h5"), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "object='duck', not 'brick'" in r.output, r.output
    assert not (tmp_path / "o" / "metrics.json").exists()
    r = runner.invoke(app, ["push-to", "--goal", "0.3", "0.2", "--object", "brick", "--surface", "rubber",
                            "--learn", str(tmp_path / "pushes.txt")])
    assert r.exit_code == 2 and "expected a file ending in .h5" in r.output, r.output
