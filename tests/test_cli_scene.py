"""`lfd scene` renders the shipped cells to PNGs of the requested size."""

import cv2
import pytest
from typer.testing import CliRunner

from lfd.cli import app


@pytest.mark.parametrize(("cell", "camera"), [("katana", "overhead"), ("ur10", "side")])
def test_scene_writes_png_of_requested_size(tmp_path, cell, camera):
    out = tmp_path / f"{cell}.png"
    result = CliRunner().invoke(app, ["scene", cell, "--out", str(out), "--camera", camera,
                                      "--width", "160", "--height", "120", "--seed", "3"])
    assert result.exit_code == 0, result.output
    img = cv2.imread(str(out))
    assert img.shape == (120, 160, 3)
    assert img.std() > 5  # not a blank frame
    assert (tmp_path / f"{cell}_metrics.json").is_file()


def test_scene_unknown_camera_lists_valid_ones(tmp_path):
    result = CliRunner().invoke(app, ["scene", "katana", "--out", str(tmp_path / "x.png"), "--camera", "nope"])
    assert result.exit_code == 2
    assert "Available camera names" in result.output and "overhead" in result.output
