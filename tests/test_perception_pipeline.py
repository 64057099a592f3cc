"""collect images -> train-pca, collect calibration -> calibrate -> localize, through the CLI (reduced
sets, small images); image-set round trip; clear exit 2 on missing or corrupt inputs."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from lfd.cli import app
from lfd.io.image_sets import load_image_set
from lfd.io.metrics import read_metrics

runner = CliRunner()


def _ok(args: list[str]) -> str:
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output + str(res.exception)
    return res.output


@pytest.fixture(scope="module")
def image_set(tmp_path_factory):
    out = tmp_path_factory.mktemp("img") / "set.h5"
    _ok(["collect", "images", "--output", str(out), "--objects", "block_cube,block_cylinder,block_brick",
         "--images-per-object", "3", "--test-per-object", "2", "--unknown-images", "2", "--empty-images", "2",
         "--table-images-per-object", "2", "--width", "160", "--height", "120", "--png", "--seed", "1"])
    return out


def test_image_set_schema(image_set):
    s = load_image_set(image_set, require_complete=True)
    assert len(s) == 3 * (3 + 2 + 2) + 4 and s.images.shape[1:] == (120, 160, 3)
    assert s.background is not None and s.background.shape == (120, 160, 3)
    assert set(s.split) == {"train", "test"} and "empty" in set(s.labels)
    assert s.light_pos.shape == (len(s), 3, 3) and s.camera_pose.shape == (len(s), 4, 4)
    # test lighting is jittered: the lights are not all at the same place
    assert np.ptp(s.light_pos[s.split == "test"][:, 0, 0]) > 0
    assert (image_set.parent / "training" / "bknd.png").is_file()
    assert len(list((image_set.parent / "testing").glob("*.png"))) == 3 * 2 + 4
    # 3 cross + 2 table training shots per object; every test shot on the table (the default)
    tr = s.split == "train"
    assert (s.placement[tr] == "cross").sum() == 9 and (s.placement[tr] == "table").sum() == 6
    assert set(s.placement[~tr]) == {"table"}


def test_view_pixel_lies_on_the_object(image_set):
    """The recorded view pixel (where the point the camera was sent above appears) is where the
    object's true centre projects, within the view noise and the block's height: independent truth
    from the stored camera pose and the pinhole model."""
    from lfd.sim.camera import CameraIntrinsics
    from lfd.sim.cell import Cell
    from lfd.sim.transforms import invert_transform, transform_points

    s = load_image_set(image_set)
    fovy = float(Cell.load("katana").model.cam_fovy[Cell.load("katana").camera_id("katana_wrist")])
    k = CameraIntrinsics.from_fovy(fovy, 160, 120)
    on = np.isfinite(s.object_position[:, 0])
    for i in np.flatnonzero(on):
        p = transform_points(invert_transform(s.camera_pose[i]), s.object_position[i][None])
        uv = k.project(p)[0]
        assert np.hypot(*(uv - s.view_uv[i])) < 12.0, (i, uv, s.view_uv[i])


def test_collect_resumes(image_set, tmp_path):
    out = _ok(["collect", "images", "--output", str(image_set), "--objects", "block_cube,block_cylinder,block_brick",
               "--images-per-object", "3", "--test-per-object", "2", "--unknown-images", "2", "--empty-images", "2",
               "--table-images-per-object", "2", "--width", "160", "--height", "120", "--seed", "1"])
    assert "0 new" in out


def test_train_pca_end_to_end(image_set, tmp_path):
    out = _ok(["train-pca", "--images", str(image_set), "--output", str(tmp_path / "pca"), "--width", "64",
               "--height", "48"])
    assert "accuracy" in out
    m = read_metrics(tmp_path / "pca")
    # 6 test images of 3 blocks from 3 training images each at 160 x 120: chance is 1/3, this set gives 4/6;
    # a recogniser that guesses, or rejects everything, fails here
    assert m["n_test"] == 6 and m["accuracy"] >= 0.5
    assert m["reject_rate_by_label"] == {"block_unknown": 1.0, "empty": 1.0}
    assert m["reject_rate_by_label"]["empty"] == 1.0
    for f in ("pca_model.h5", "preprocessing.h5", "confusion_matrix.png", "eigen_images.png",
              "cumulative_energy.png"):
        assert (tmp_path / "pca" / f).is_file()


def test_calibrate_and_localize_end_to_end(tmp_path):
    pts = tmp_path / "cal" / "points.json"
    _ok(["collect", "calibration", "--output", str(pts), "--points", "4", "--validate", "3", "--seed", "2"])
    _ok(["calibrate", "--points", str(pts), "--output", str(tmp_path / "cal" / "calibration.json"),
         "--method", "umeyama"])
    m = read_metrics(tmp_path / "cal")
    assert m["validation_rms_mm"] < 5.0
    _ok(["localize", "--calibration", str(tmp_path / "cal" / "calibration.json"), "--output",
         str(tmp_path / "loc"), "--blocks", "block_cube,block_brick,block_prism", "--seed", "3"])
    loc = read_metrics(tmp_path / "loc")
    assert loc["n_found"] == 3 and loc["max_error_mm"] < 6.0
    assert (tmp_path / "loc" / "overlay.png").is_file()
    # a missed block is not hidden: with room for one blob, two of the three are missed and max/mean are undefined
    # (NaN, stored as null)
    out = _ok(["localize", "--calibration", str(tmp_path / "cal" / "calibration.json"), "--output",
               str(tmp_path / "loc1"), "--blocks", "block_cube,block_brick,block_prism", "--seed", "3",
               "--max-obj", "1"])
    one = read_metrics(tmp_path / "loc1")
    assert one["n_missed"] == 2 and len(one["missed"]) == 2 and "MISSED" in out
    assert one["max_error_mm"] is None and one["mean_error_mm"] is None and one["max_error_found_mm"] < 6.0


def test_missing_and_corrupt_inputs_exit_2(tmp_path):
    res = runner.invoke(app, ["train-pca", "--images", str(tmp_path / "nope.h5")])
    assert res.exit_code == 2 and "not found" in res.output
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"not an hdf5 file")
    res = runner.invoke(app, ["train-pca", "--images", str(bad)])
    assert res.exit_code == 2 and "error" in res.output
    res = runner.invoke(app, ["calibrate", "--points", str(tmp_path / "nope.json")])
    assert res.exit_code == 2 and "not found" in res.output
    (tmp_path / "p.json").write_text(json.dumps({"format": "something-else"}))
    res = runner.invoke(app, ["calibrate", "--points", str(tmp_path / "p.json")])
    assert res.exit_code == 2 and "not an lfd calibration-points file" in res.output
    res = runner.invoke(app, ["localize", "--calibration", str(tmp_path / "nope.json")])
    assert res.exit_code == 2 and "not found" in res.output
    res = runner.invoke(app, ["calibrate", "--method", "magic"])
    assert res.exit_code == 2 and "Available methods" in res.output
