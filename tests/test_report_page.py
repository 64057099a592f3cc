"""The report page: a static file whose every picture and video loads in a browser opened from disk."""

import numpy as np
import pytest

from browser import chromium, element_text
from lfd.viz.mp4 import H264Writer
from lfd.viz.report import ReportMedia, find_media, write_report


def _run_folder(tmp_path):
    import cv2

    (tmp_path / "plots").mkdir()
    img = np.full((60, 80, 3), 200, np.uint8)
    cv2.imwrite(str(tmp_path / "plots" / "a.png"), img)
    cv2.imwrite(str(tmp_path / "b.png"), img[:, :, ::-1])
    with H264Writer(tmp_path / "run.mp4", fps=10) as video:
        for i in range(12):
            f = np.zeros((64, 96, 3), np.uint8)
            f[:, 8 * i % 96] = 255
            video.write(f)
    return tmp_path


def test_the_page_lists_headline_figures_media_and_commands(tmp_path):
    folder = _run_folder(tmp_path)
    page = write_report(folder, "a run", {"blocks stacked": 5, "height [m]": 0.1834}, command="lfd build-tower",
                        commands=["lfd collect demos --task pick"])
    text = page.read_text()
    assert "blocks stacked" in text and "0.1834" in text and "lfd collect demos --task pick" in text
    assert [m.caption for m in find_media(folder)] == ["b.png", "plots/a.png", "run.mp4"]
    assert 'src="plots/a.png"' in text and '<video controls' in text and 'src="run.mp4"' in text


def test_every_image_and_video_loads_in_headless_chromium(tmp_path):
    chromium()
    folder = _run_folder(tmp_path)
    page = write_report(folder, "a run", {"stood": True})
    assert element_text(page, "media-status") == "images 2/2, videos 1/1"


def test_a_missing_picture_shows_as_failed(tmp_path):
    chromium()
    folder = _run_folder(tmp_path)
    page = write_report(folder, "a run", {}, media=[ReportMedia(folder / "b.png"), ReportMedia(folder / "gone.png")])
    status = element_text(page, "media-status")
    assert status.startswith("images 1/2, videos 0/0 failed:") and "gone.png" in status


@pytest.mark.parametrize(("bad", "escaped"), [("<script>", "&lt;script&gt;"), ("a & b", "a &amp; b")])
def test_text_is_escaped(tmp_path, bad, escaped):
    text = write_report(tmp_path, bad, {bad: bad}).read_text()
    assert escaped in text and f">{bad}<" not in text
