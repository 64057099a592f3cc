"""The H.264 writer: the file's codec and decoded frame count are what was written; odd sizes are cropped even."""

import numpy as np
import pytest

from lfd.errors import DataFileError, InvalidInputError
from lfd.viz.mp4 import H264Writer, probe_video


def _frames(n: int, h: int = 61, w: int = 81) -> list[np.ndarray]:
    out = []
    for i in range(n):
        f = np.zeros((h, w, 3), np.uint8)
        f[:, (2 * i) % w] = (255, 128, 0)
        out.append(f)
    return out


def test_written_video_is_h264_with_every_frame(tmp_path):
    path = tmp_path / "v.mp4"
    with H264Writer(path, fps=20) as video:
        for f in _frames(23):
            video.write(f)
    info = probe_video(path)
    assert (info.codec, info.frames, info.width, info.height, info.fps) == ("h264", 23, 80, 60, 20.0)
    assert not list(tmp_path.glob(".*partial*"))  # the temporary file was renamed


def test_a_frame_of_another_size_is_refused_and_a_failed_recording_leaves_no_file(tmp_path):
    path = tmp_path / "v.mp4"
    with pytest.raises(InvalidInputError, match="like the first frame"), H264Writer(path) as video:
        video.write(_frames(1)[0])
        video.write(np.zeros((10, 10, 3), np.uint8))
    assert not path.exists() and not list(tmp_path.iterdir())


def test_probe_refuses_a_file_that_is_not_a_video(tmp_path):
    bad = tmp_path / "bad.mp4"
    bad.write_bytes(b"not a video")
    with pytest.raises(DataFileError, match="no readable video"):
        probe_video(bad)
