"""Bad input gets a one-line message and exit code 2, never a traceback, and nothing is written.

Each expected message is a regular expression naming the offending value (or file) and what was expected.
"""

import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from lfd.cli import app
from lfd.errors import InvalidInputError
from lfd.learn.calibration import fit_calibration

runner = CliRunner()


@pytest.mark.parametrize(("args", "needle"), [
    (["scene", "katana", "--out", "{tmp}/snap"], r"--out '.*snap': expected a file ending in \.png"),
    (["scene", "katana", "--out", "{tmp}/snap.jpg"], r"--out '.*snap\.jpg': expected a file ending in \.png"),
    (["scene", "nowhere", "--out", "{tmp}/s.png"], r"unknown cell 'nowhere'\. Available cells: \['katana', 'ur10'\]"),
])
def test_scene_bad_input(tmp_path: Path, args: list[str], needle: str):
    before = sorted(tmp_path.iterdir())
    result = runner.invoke(app, [a.format(tmp=tmp_path) for a in args])
    assert result.exit_code == 2, result.output
    assert re.search(needle, result.output), result.output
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
    (["--step", "0"], r"--step: expected an integer >= 1.*, got 0"),
    (["--max-iter", "-5"], r"--max-iter: expected an integer >= 1, got -5"),
    (["--margin", "0"], r"--margin: expected a finite number > 0.*, got 0\.0"),
    (["--min-rate", "-1"], r"--min-rate: expected a finite number > 0 \[1/s\], got -1"),
    (["--trim-rest", "1.5"], r"--trim-rest: expected a finite number in \(0, 1\).*, got 1\.5"),
    (["--K", "0"], r"--K: expected an integer >= 1.*, got 0"),
    (["--out", "{tmp}"], r"--out '.*' is a folder; give a file path, e\.g\. .*out\.h5"),
    (["--out", "{tmp}/model.txt"], r"--out '.*model\.txt': expected a file ending in \.h5 or \.hdf5"),
    (["--out", "{tmp}/demos.h5"], r"--out '.*demos\.h5' exists and is not a DS model file; refusing to overwrite"),
])
def test_train_seds_bad_options(tmp_path: Path, extra: list[str], needle: str):
    demo_file = _write_demo_file(tmp_path)
    before = {p: p.read_bytes() for p in tmp_path.iterdir()}
    result = runner.invoke(app, ["train-seds", "--demos", str(demo_file), "--K", "1", "--max-iter", "5",
                                 *[a.format(tmp=tmp_path) for a in extra]])
    assert result.exit_code == 2, result.output
    assert re.search(needle, result.output), result.output
    assert "Traceback" not in result.output
    assert {p: p.read_bytes() for p in tmp_path.iterdir()} == before


@pytest.mark.parametrize(("extra", "needle"), [
    (["--step", "0"], r"--step: expected an integer >= 1.*, got 0"),
    (["--n-random", "-3"], r"--n-random: expected an integer >= 0.*, got -3"),
])
def test_eval_seds_bad_options(tmp_path: Path, extra: list[str], needle: str):
    demo_file = _write_demo_file(tmp_path)
    result = runner.invoke(app, ["eval-seds", str(tmp_path / "missing.h5"), "--demos", str(demo_file), *extra])
    assert result.exit_code == 2, result.output
    assert re.search(needle, result.output), result.output


@pytest.mark.parametrize(("args", "needle"), [
    (["collect", "images", "--test-per-object", "-3"], r"--test-per-object: expected an integer >= 0, got -3"),
    (["collect", "images", "--images-per-object", "0"], r"--images-per-object: expected an integer >= 1, got 0"),
    (["collect", "images", "--test-fraction", "1.5"],
     r"--test-fraction: expected a finite number in \(0, 1\), got 1\.5"),
    (["collect", "images", "--width", "4"], r"--width: expected an integer >= 16, got 4"),
    (["collect", "images", "--out", "{tmp}"],
     r"--out '.*' is a folder; give the image-set file, e\.g\. .*image_set\.h5"),
    (["collect", "images", "--out", "{tmp}/demos.h5"], r"--out '.*demos\.h5' exists and is not an lfd image set"),
    (["train-pca", "--n-components", "0", "--images", "{tmp}/missing.h5"],
     r"--n-components: expected an integer >= 1, got 0"),
    (["train-pca", "--energy", "0", "--images", "{tmp}/missing.h5"],
     r"--energy: expected a finite number in \(0, 1\], got 0"),
    (["collect", "calibration", "--validate", "-1"], r"--validate: expected an integer >= 0, got -1"),
    (["collect", "calibration", "--points", "1"], r"--points: expected an integer >= 2, got 1"),
    (["collect", "calibration", "--pixel-noise", "-1"], r"--pixel-noise: expected a finite number >= 0 \[px\], got -1"),
])
def test_perception_commands_refuse_bad_options_before_any_work(tmp_path: Path, args: list[str], needle: str):
    _write_demo_file(tmp_path)  # a file of another kind, to be left untouched
    before = {p: p.read_bytes() for p in tmp_path.iterdir()}
    result = runner.invoke(app, [a.format(tmp=tmp_path) for a in args], env={"LFD_DATA": str(tmp_path / "data")})
    assert result.exit_code == 2, result.output
    assert re.search(needle, result.output), result.output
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
    expected = (r"demo_000: missing dataset 't' or 'pos' \(found \[" if drop == "pos"
                else r"demo_000: lacks the attribute 'target' \(every demo_NNN needs it\)")
    assert re.search(expected, result.output) and "Traceback" not in result.output, result.output
    assert not (tmp_path / "run").exists()


def test_run_ds_refuses_a_2d_model_and_an_out_file(tmp_path: Path):
    import numpy as np

    from lfd.learn.seds import fit_seds

    x = np.linspace(1.0, 0.0, 40)[:, None] * np.ones((1, 2))
    model_2d = fit_seds(x, np.gradient(x, 0.05, axis=0), 1, max_iter=5).model.save(tmp_path / "m2.h5")
    base = ["run-ds", "--task", "pick", "--target", "0.22", "0.05", "-0.095"]
    result = runner.invoke(app, [*base, "--model", str(model_2d), "--out", str(tmp_path / "run")])
    assert result.exit_code == 2 and re.search(r"m2\.h5: the model is 2-D; run-ds needs a 3-D model", result.output), \
        result.output
    x3 = np.linspace(0.1, 0.0, 40)[:, None] * np.ones((1, 3))
    model_3d = fit_seds(x3, np.gradient(x3, 0.05, axis=0), 1, max_iter=5).model.save(tmp_path / "m3.h5")
    (tmp_path / "taken").write_text("keep me")
    result = runner.invoke(app, [*base, "--model", str(model_3d), "--out", str(tmp_path / "taken")])
    assert result.exit_code == 2 and re.search(r"--out '.*taken' is a file; give a folder", result.output), \
        result.output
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
    key, new = next(iter(change.items()))
    with pytest.raises(DataFileError, match=rf"was collected with {key}=.*, not {re.escape(repr(new))}; resume it with "
                       "the same setting"):
        check_resume_options(ds, replace(cfg, **change))


def test_collect_pushes_refuses_a_corrupt_metrics_file_before_any_work(tmp_path: Path):
    bad = tmp_path / "metrics.json"
    bad.write_text("{ not json")
    result = runner.invoke(app, ["collect", "pushes", "--object", "ball", "--surface", "wood", "--n", "1",
                                 "--out", str(tmp_path / "pushes.h5")])
    assert result.exit_code == 2, result.output
    assert re.search(r"metrics\.json: not valid JSON \(.*\); move it away", result.output), result.output
    assert "Traceback" not in result.output
    assert bad.read_text() == "{ not json"
    assert not (tmp_path / "pushes.h5").exists()
