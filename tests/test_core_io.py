"""metrics.json and MP4/PNG writers: round trips."""

import json

import cv2
import numpy as np
import pytest

from lfd.errors import DataFileError
from lfd.io.metrics import read_metrics, write_metrics
from lfd.viz.video import save_png, write_mp4


def test_metrics_round_trip_with_numpy_and_nan(tmp_path):
    path = write_metrics(tmp_path / "run", {"a": np.float32(1.5), "b": np.arange(3), "c": float("nan")})
    assert path.name == "metrics.json"
    assert read_metrics(tmp_path / "run") == {"a": 1.5, "b": [0, 1, 2], "c": None}
    json.loads(path.read_text())


def test_mp4_has_every_frame(tmp_path):
    frames = [np.full((48, 64, 3), i * 20, np.uint8) for i in range(6)]
    path = write_mp4(tmp_path / "v.mp4", frames, fps=10)
    cap = cv2.VideoCapture(str(path))
    assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 6
    ok, first = cap.read()
    assert ok and first.shape == (48, 64, 3)
    with pytest.raises(DataFileError, match="no frames"):
        write_mp4(tmp_path / "empty.mp4", [], fps=10)


def test_png_round_trip(tmp_path):
    img = np.zeros((10, 12, 3), np.uint8)
    img[..., 0] = 200  # red in RGB
    back = cv2.imread(str(save_png(tmp_path / "x.png", img)))
    assert back[0, 0].tolist() == [0, 0, 200]  # BGR on disk
