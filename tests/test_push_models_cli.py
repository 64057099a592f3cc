"""``lfd train-push`` through typer's CliRunner on tiny synthetic push datasets."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from lfd.cli import app
from lfd.io.push_dataset import stack_pushes
from lfd.io.push_models import load_push_model
from lfd.learn.push_baselines import ExtrapolationBaseline
from lfd.tasks.ur10.training import split_indices
from test_push_models import write_dataset

runner = CliRunner()


def test_train_push_writes_model_metrics_and_figures(tmp_path):
    path = write_dataset(tmp_path / "brick_wood.h5", 40, extra_flags={0: {"toppled": True}}).path
    out = tmp_path / "out"
    r = runner.invoke(app, ["train-push", str(path), "--features", "push-frame", "--model", "linear",
                            "--seed", "3", "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "1 toppled" in r.output
    run = json.loads((out / "metrics.json").read_text())["runs"]["brick_wood"]
    for name in ("model.h5", "arrows.png", "learning_curve.png", "residuals.png"):
        assert (out / "brick_wood" / name).stat().st_size > 0
    assert run["counts"]["used"] == 39 and run["test"]["n"] == 8 and run["train"]["n"] == 31
    assert len(run["cv"]["rmse_folds"]) == 5
    # the law is travel 0.13 + 0.05 X0 with 5 mm sideways noise: the model is near the noise, the
    # 10 cm extrapolation about 3 cm off, and the saved model predicts the metrics' test score
    assert run["test"]["rmse"] < 0.012 < 0.02 < run["baselines"]["brick_wood"]["extrapolation"]["test"]["rmse"]
    assert run["mean_travel_m"] == pytest.approx(0.13, abs=0.02)
    a = stack_pushes(path)
    te = a.subset(split_indices(len(a), 3)[1])
    m = load_push_model(out / "brick_wood" / "model.h5")
    err = np.linalg.norm(m.predict(te.start_xy, te.theta) - te.end_true, axis=1)
    assert np.sqrt(np.mean(err ** 2)) == pytest.approx(run["test"]["rmse"], rel=1e-12)
    ext = np.linalg.norm(ExtrapolationBaseline().predict(te.start_xy, te.theta) - te.end_true, axis=1)
    assert run["test"]["beats_extrapolation"] == pytest.approx(np.mean(err < ext))


def test_train_push_universal(tmp_path):
    a = write_dataset(tmp_path / "a.h5", 20, obj="duck", surface="rubber", travel=0.15, seed=1).path
    b = write_dataset(tmp_path / "b.h5", 20, obj="ball", surface="wood", travel=0.27, seed=2).path
    out = tmp_path / "u"
    r = runner.invoke(app, ["train-push", str(a), str(b), "--model", "knn", "--features", "push-frame",
                            "--universal", "--out", str(out)])
    assert r.exit_code == 0, r.output
    run = json.loads((out / "metrics.json").read_text())["runs"]["universal"]
    assert set(run["per_dataset"]) == {"duck_rubber", "ball_wood"}
    assert "within_2sigma" not in run["test"]  # knn has no standard deviation
    m = load_push_model(out / "universal" / "model.h5", object_name="ball", surface="wood")
    assert np.linalg.norm(m.predict([0.0, 0.0], 0.0) - [0.27, 0.0]) < 0.03  # the ball's own travel


@pytest.mark.parametrize(("args", "message"), [
    (["--model", "svm"], "linear, knn, gbr, gp"),
    (["--features", "phi7"], "phi0, phi1, phi2, phi3, push-frame"),
    (["--distance", "maybe"], "auto, yes or no"),
])
def test_train_push_bad_options(tmp_path, args, message):
    path = write_dataset(tmp_path / "d.h5", 12).path
    r = runner.invoke(app, ["train-push", str(path), *args, "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and message in r.output
    assert not (tmp_path / "o").exists()


def test_train_push_bad_or_empty_dataset(tmp_path):
    r = runner.invoke(app, ["train-push", str(tmp_path / "missing.h5")])
    assert r.exit_code == 2 and "not found" in r.output
    (tmp_path / "junk.h5").write_text("junk")
    r = runner.invoke(app, ["train-push", str(tmp_path / "junk.h5"), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "not a readable HDF5" in r.output
    few = write_dataset(tmp_path / "few.h5", 6).path
    r = runner.invoke(app, ["train-push", str(few), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "6 usable pushes (need 10)" in r.output
