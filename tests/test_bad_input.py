"""Bad input gets a one-line message and exit code 2, never a traceback, and nothing is written."""

from pathlib import Path

import pytest
from typer.testing import CliRunner

from lfd.cli import app
from lfd.errors import InvalidInputError
from lfd.learn.calibration import fit_calibration

runner = CliRunner()


@pytest.mark.parametrize(("args", "needle"), [
    (["scene", "katana", "--out", "{tmp}/snap"], ".png"),
    (["scene", "katana", "--out", "{tmp}/snap.jpg"], ".png"),
    (["scene", "nowhere", "--out", "{tmp}/s.png"], "Available cells"),
])
def test_scene_bad_input(tmp_path: Path, args: list[str], needle: str):
    before = sorted(tmp_path.iterdir())
    result = runner.invoke(app, [a.format(tmp=tmp_path) for a in args])
    assert result.exit_code == 2, result.output
    assert needle in result.output
    assert "Traceback" not in result.output
    assert sorted(tmp_path.iterdir()) == before


@pytest.mark.parametrize("uv", [[[10.0, 10.0], [10.0, 10.0]], [[5.0, 5.0], [5.5, 5.2], [5.2, 5.4]]])
def test_calibration_refuses_coincident_pixels(uv):
    xy = [[0.10, 0.05], [0.20, 0.05], [0.15, 0.10]][:len(uv)]
    for method in ("two-stage", "umeyama"):
        with pytest.raises(InvalidInputError, match="degenerate"):
            fit_calibration(uv, xy, method=method)


def test_calibration_refuses_coincident_table_points():
    with pytest.raises(InvalidInputError, match="degenerate"):
        fit_calibration([[10.0, 10.0], [200.0, 150.0]], [[0.1, 0.1], [0.1, 0.1]])




def _write_demo_file(tmp_path: Path) -> Path:
    import numpy as np

    from lfd.io.demos import make_demo, write_demos

    t = np.linspace(0.0, 1.0, 50)
    demos = [make_demo(t, np.stack([1 - t, (1 - t) ** 2 + k * 0.05], axis=1) * 0.1) for k in range(2)]
    return write_demos(tmp_path / "demos.h5", demos, task="test", frame="test")


@pytest.mark.parametrize(("extra", "needle"), [
    (["--step", "0"], "--step"),
    (["--max-iter", "-5"], "--max-iter"),
    (["--margin", "0"], "--margin"),
    (["--min-rate", "-1"], "--min-rate"),
    (["--trim-rest", "1.5"], "--trim-rest"),
    (["--K", "0"], "--K"),
    (["--out", "{tmp}"], "folder"),
    (["--out", "{tmp}/model.txt"], ".h5"),
    (["--out", "{tmp}/demos.h5"], "not a DS model"),
])
def test_train_seds_bad_options(tmp_path: Path, extra: list[str], needle: str):
    demo_file = _write_demo_file(tmp_path)
    before = {p: p.read_bytes() for p in tmp_path.iterdir()}
    result = runner.invoke(app, ["train-seds", "--demos", str(demo_file), "--K", "1", "--max-iter", "5",
                                 *[a.format(tmp=tmp_path) for a in extra]])
    assert result.exit_code == 2, result.output
    assert needle in result.output
    assert "Traceback" not in result.output
    assert {p: p.read_bytes() for p in tmp_path.iterdir()} == before


@pytest.mark.parametrize(("extra", "needle"), [(["--step", "0"], "--step"), (["--n-random", "-3"], "--n-random")])
def test_eval_seds_bad_options(tmp_path: Path, extra: list[str], needle: str):
    demo_file = _write_demo_file(tmp_path)
    result = runner.invoke(app, ["eval-seds", str(tmp_path / "missing.h5"), "--demos", str(demo_file), *extra])
    assert result.exit_code == 2, result.output
    assert needle in result.output


@pytest.mark.parametrize(("args", "needle"), [
    (["collect", "images", "--test-per-object", "-3"], "--test-per-object"),
    (["collect", "images", "--images-per-object", "0"], "--images-per-object"),
    (["collect", "images", "--test-fraction", "1.5"], "--test-fraction"),
    (["collect", "images", "--width", "4"], "--width"),
    (["collect", "images", "--out", "{tmp}"], "folder"),
    (["collect", "images", "--out", "{tmp}/demos.h5"], "not an lfd image set"),
    (["train-pca", "--n-components", "0", "--images", "{tmp}/missing.h5"], "--n-components"),
    (["train-pca", "--energy", "0", "--images", "{tmp}/missing.h5"], "--energy"),
    (["collect", "calibration", "--validate", "-1"], "--validate"),
    (["collect", "calibration", "--points", "1"], "--points"),
    (["collect", "calibration", "--pixel-noise", "-1"], "noise"),
])
def test_perception_commands_refuse_bad_options_before_any_work(tmp_path: Path, args: list[str], needle: str):
    _write_demo_file(tmp_path)  # a file of another kind, to be left untouched
    before = {p: p.read_bytes() for p in tmp_path.iterdir()}
    result = runner.invoke(app, [a.format(tmp=tmp_path) for a in args], env={"LFD_DATA": str(tmp_path / "data")})
    assert result.exit_code == 2, result.output
    assert needle in result.output
    assert "Traceback" not in result.output
    assert {p: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_image_set_of_other_settings_is_kept_unless_overwrite(tmp_path: Path):
    import h5py

    from lfd.io.image_sets import FORMAT, check_target

    path = tmp_path / "set.h5"
    with h5py.File(path, "w") as f:
        f.attrs["format"] = FORMAT
        f.attrs["plan_hash"] = "abc"
    check_target(path, "abc")  # same plan: resume
    with pytest.raises(InvalidInputError, match="other settings"):
        check_target(path, "other")
    check_target(path, "other", overwrite=True)


def _katana_demo_file(tmp_path: Path, drop: str | None = None) -> Path:
    """A valid 3-D ``lfd.demos/1`` file (base frame) with one item removed."""
    import h5py
    import numpy as np

    from lfd.io.demos import make_demo, write_demos

    t = np.linspace(0.0, 1.0, 30)
    pos = np.stack([0.2 + 0.05 * (1 - t), 0.05 * (1 - t), -0.05 + 0.05 * (1 - t)], axis=1)
    path = write_demos(tmp_path / "pick.h5", [make_demo(t, pos)], task="pick", frame="katana_base")
    if drop is not None:
        with h5py.File(path, "a") as f:
            if drop in f["demo_000"]:
                del f["demo_000"][drop]
            else:
                del f["demo_000"].attrs[drop]
    return path


@pytest.mark.parametrize("drop", ["pos", "target"])
def test_run_ds_refuses_demo_file_missing_items_before_moving(tmp_path: Path, drop: str):
    import numpy as np

    from lfd.learn.seds import fit_seds

    x = np.linspace(0.1, 0.0, 40)[:, None] * np.ones((1, 3))
    model_file = fit_seds(x, np.gradient(x, 0.05, axis=0), 1, max_iter=5).model.save(tmp_path / "m.h5")
    demos = _katana_demo_file(tmp_path, drop)
    result = runner.invoke(app, ["run-ds", "--task", "pick", "--target", "0.22", "0.05", "-0.095", "--model",
                                 str(model_file), "--demos", str(demos), "--out", str(tmp_path / "run")])
    assert result.exit_code == 2, result.output
    assert drop in result.output and "Traceback" not in result.output
    assert not (tmp_path / "run").exists()


def test_run_ds_refuses_a_2d_model_and_an_out_file(tmp_path: Path):
    import numpy as np

    from lfd.learn.seds import fit_seds

    x = np.linspace(1.0, 0.0, 40)[:, None] * np.ones((1, 2))
    model_2d = fit_seds(x, np.gradient(x, 0.05, axis=0), 1, max_iter=5).model.save(tmp_path / "m2.h5")
    base = ["run-ds", "--task", "pick", "--target", "0.22", "0.05", "-0.095"]
    result = runner.invoke(app, [*base, "--model", str(model_2d), "--out", str(tmp_path / "run")])
    assert result.exit_code == 2 and "2-D" in result.output, result.output
    x3 = np.linspace(0.1, 0.0, 40)[:, None] * np.ones((1, 3))
    model_3d = fit_seds(x3, np.gradient(x3, 0.05, axis=0), 1, max_iter=5).model.save(tmp_path / "m3.h5")
    (tmp_path / "taken").write_text("keep me")
    result = runner.invoke(app, [*base, "--model", str(model_3d), "--out", str(tmp_path / "taken")])
    assert result.exit_code == 2 and "is a file" in result.output, result.output
    assert (tmp_path / "taken").read_text() == "keep me"


@pytest.mark.parametrize("change", [{"push_speed": 0.1}, {"directions": "32"}, {"drift_mm": 5.0},
                                    {"depth_noise_m": 0.0}, {"episode_len": 5}])
def test_push_resume_with_other_settings_is_refused(tmp_path: Path, change: dict):
    from dataclasses import replace

    from lfd.errors import DataFileError
    from lfd.io.push_dataset import PushDataset
    from lfd.tasks.ur10.collection import CollectionConfig, check_resume_options

    cfg = CollectionConfig(object="ball", surface="wood", n=2, out=str(tmp_path / "p.h5"))
    ds = PushDataset.open(cfg.out, create={"object": "ball", "surface": "wood", "seed": 0,
                                           "collection": cfg.file_attrs()})
    check_resume_options(ds, cfg)  # the same settings resume
    with pytest.raises(DataFileError, match=next(iter(change))):
        check_resume_options(ds, replace(cfg, **change))


def test_collect_pushes_refuses_a_corrupt_metrics_file_before_any_work(tmp_path: Path):
    bad = tmp_path / "metrics.json"
    bad.write_text("{ not json")
    result = runner.invoke(app, ["collect", "pushes", "--object", "ball", "--surface", "wood", "--n", "1",
                                 "--out", str(tmp_path / "pushes.h5")])
    assert result.exit_code == 2, result.output
    assert "not valid JSON" in result.output and "Traceback" not in result.output
    assert bad.read_text() == "{ not json"
    assert not (tmp_path / "pushes.h5").exists()
