"""``lfd info FILE`` names each kind of file lfd writes and the commands that read it."""

from __future__ import annotations

import h5py
import numpy as np
from typer.testing import CliRunner

from lfd.cli import app
from lfd.io.calibration_points import CalibrationPoints, save_points
from lfd.io.demos import make_demo, write_demos
from lfd.viz.mp4 import H264Writer
from test_push_models import write_dataset

runner = CliRunner()


def _info(path) -> tuple[int, str]:
    res = runner.invoke(app, ["info", str(path)])
    return res.exit_code, res.output


def test_info_names_demos_points_datasets_and_videos(tmp_path):
    t = np.linspace(0, 1, 20)
    write_demos(tmp_path / "pick.h5", [make_demo(t, np.column_stack([t, t, t]))], task="pick")
    code, out = _info(tmp_path / "pick.h5")
    assert code == 0 and "demonstrations" in out and "lfd train-seds --demos" in out and "demo_000/pos: (20, 3)" in out

    xy = np.zeros((3, 2))
    save_points(tmp_path / "points.json", CalibrationPoints(xy, xy, np.array(["fit"] * 3), xy, {"camera": "overhead"}))
    code, out = _info(tmp_path / "points.json")
    assert code == 0 and "calibration point pairs" in out and "lfd calibrate --points" in out

    ds = write_dataset(tmp_path / "pushes.h5", 3).path
    code, out = _info(ds)
    assert code == 0 and "push dataset" in out and "lfd train-push" in out

    with H264Writer(tmp_path / "v.mp4", fps=10) as video:
        for _ in range(5):
            video.write(np.zeros((32, 32, 3), np.uint8))
    code, out = _info(tmp_path / "v.mp4")
    assert code == 0 and "codec: h264" in out and "frames: 5" in out


def test_info_tells_a_foreign_file_and_refuses_a_missing_one(tmp_path):
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = np.zeros(3)
    code, out = _info(tmp_path / "other.h5")
    assert code == 1 and "not a file lfd writes" in out
    code, out = _info(tmp_path / "nowhere.h5")
    assert code == 2 and "file not found" in out
