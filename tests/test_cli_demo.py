"""`lfd demo` chains the real stage commands: every step parses; the whole run is a slow test."""

import json

import pytest
import typer
import typer.main
from typer.testing import CliRunner

from lfd.cli import app
from lfd.cli.demo import demo_steps


def test_every_demo_step_is_a_valid_command_line(tmp_path):
    root = typer.main.get_command(app)
    for title, argv in demo_steps(tmp_path, seed=3):
        cmd, args = root, list(argv)
        while hasattr(cmd, "get_command"):  # a group: descend to the subcommand
            cmd = cmd.get_command(typer.Context(root), args.pop(0))
            assert cmd is not None, f"unknown command in step '{title}': {argv}"
        cmd.make_context(argv[0], args)  # raises on an unknown option or a bad value
        assert "--seed" in argv or argv[0] in ("train-pca", "calibrate"), f"step '{title}' does not pass the seed"


@pytest.mark.slow
def test_demo_runs_end_to_end(tmp_path):
    result = CliRunner().invoke(app, ["demo", "--out", str(tmp_path), "--seed", "0"])
    assert result.exit_code == 0, result.output
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["ds_pick_final_error_mm"] < 5.0
    from lfd.viz.mp4 import probe_video

    video = probe_video(tmp_path / "run_pick" / "video.mp4")
    assert video.codec == "h264" and video.frames >= 25  # at least a second of the DS run
    assert metrics["tower_blocks_stacked"] >= 1 and (tmp_path / "tower" / "tower_front.png").is_file()
