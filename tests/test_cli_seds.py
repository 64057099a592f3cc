"""lfd train-seds / eval-seds through CliRunner, on tiny CSV demonstrations."""

import json

from typer.testing import CliRunner

from csv_demos import write_csv_demos
from lfd.cli import app

runner = CliRunner()


def test_train_then_eval(tmp_path):
    demos = write_csv_demos(tmp_path / "demos")
    out = tmp_path / "out" / "model.h5"
    res = runner.invoke(app, ["train-seds", "--demos", str(demos), "--K", "2", "--trials", "2",
                              "--max-iter", "30", "--seed", "1", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "trial 1/2" in res.output and "trial 2/2" in res.output and "final error" in res.output
    assert out.exists() and out.with_suffix(".png").exists() and (out.parent / "metrics.json").exists()
    res = runner.invoke(app, ["eval-seds", str(out), "--demos", str(demos), "--json", "--n-random", "10"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    assert set(data) == {"model", "rmse", "edot", "dtwd", "max_eig", "converged_fraction", "speed_multiple", "scale",
                         "arrive_tol", "dtw_tol"}
    assert data["model"] == "lfd.seds/1"
    assert data["max_eig"] < 0 and data["converged_fraction"] == 1.0


def test_margin_default_follows_the_library_and_min_rate_trim_rest(tmp_path):
    import inspect

    from lfd.cli.seds import train_seds
    from lfd.learn.seds import DEFAULT_MARGIN, SEDSModel

    assert inspect.signature(train_seds).parameters["margin"].default == DEFAULT_MARGIN
    demos = write_csv_demos(tmp_path / "demos")
    out = tmp_path / "m.h5"
    res = runner.invoke(app, ["train-seds", "--demos", str(demos), "--K", "2", "--max-iter", "20", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert SEDSModel.load(out).metadata["margin"] == DEFAULT_MARGIN
    res = runner.invoke(app, ["train-seds", "--demos", str(demos), "--K", "2", "--max-iter", "20", "--min-rate", "2",
                              "--trim-rest", "0.05", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "guaranteed contraction rate 2 /s" in res.output
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["min_rate"] == 2.0 and m["trim_rest"] == 0.05 and abs(m["contraction_rate_per_s"] - 2.0) < 1e-9
    assert m["max_eig"] <= -4.0 * (1 - 1e-9)
    assert SEDSModel.load(out).metadata["min_rate"] == 2.0
    res = runner.invoke(app, ["train-seds", "--demos", str(demos), "--K", "2", "--min-rate", "-1", "--out", str(out)])
    assert res.exit_code == 2 and "--min-rate" in res.output


def test_select_k_bic(tmp_path):
    demos = write_csv_demos(tmp_path / "demos", 2)
    out = tmp_path / "m.h5"
    res = runner.invoke(app, ["train-seds", "--demos", str(demos / "demo_0.csv"), "--demos",
                              str(demos / "demo_1.csv"), "--select-k", "bic", "--max-iter", "10",
                              "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "GMM-BIC" in res.output


def test_missing_and_corrupt_files_exit_2(tmp_path):
    res = runner.invoke(app, ["train-seds", "--demos", str(tmp_path / "nope.csv"), "--out", str(tmp_path / "m.h5")])
    assert res.exit_code == 2
    assert "not found" in res.output
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"garbage")
    res = runner.invoke(app, ["eval-seds", str(bad), "--demos", str(tmp_path)])
    assert res.exit_code == 2
    assert "HDF5" in res.output
    res = runner.invoke(app, ["train-seds", "--demos", str(tmp_path), "--objective", "foo"])
    assert res.exit_code == 2 and "objective" in res.output


def test_two_models_in_one_folder_keep_their_own_metrics(tmp_path):
    """Training pick then place into one folder (as the README does): neither overwrites the other's metrics."""
    demos = write_csv_demos(tmp_path / "demos", 2)
    models = tmp_path / "models"
    args = ["--demos", str(demos), "--K", "1", "--max-iter", "5"]
    assert runner.invoke(app, ["train-seds", *args, "--out", str(models / "a.h5")]).exit_code == 0
    assert json.loads((models / "metrics.json").read_text())["model"].endswith("a.h5")  # alone: metrics.json
    res = runner.invoke(app, ["train-seds", *args, "--seed", "3", "--out", str(models / "b.h5")])
    assert res.exit_code == 0, res.output
    assert not (models / "metrics.json").exists()  # a's was renamed, not overwritten
    a, b = (json.loads((models / f"{n}_metrics.json").read_text()) for n in ("a", "b"))
    assert a["model"].endswith("a.h5") and a["seed"] == 0
    assert b["model"].endswith("b.h5") and b["seed"] == 3
    assert (models / "a.png").exists() and (models / "b.png").exists()
    # retraining a now writes a_metrics.json and leaves b's alone
    assert runner.invoke(app, ["train-seds", *args, "--seed", "5", "--out", str(models / "a.h5")]).exit_code == 0
    assert json.loads((models / "a_metrics.json").read_text())["seed"] == 5
    assert json.loads((models / "b_metrics.json").read_text())["seed"] == 3
    assert sorted(p.name for p in models.glob("*.json")) == ["a_metrics.json", "b_metrics.json"]
