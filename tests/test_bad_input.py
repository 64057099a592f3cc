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
