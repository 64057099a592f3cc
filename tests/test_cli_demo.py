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
    """Every stage of both studies from nothing, with the stages' own commands. Its tower is the full
    five-block build from the models those stages trained: it must stand, every block stacked, at rest and
    released."""
    result = CliRunner().invoke(app, ["demo", "--out", str(tmp_path), "--seed", "0"])
    assert result.exit_code == 0, result.output
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["ds_pick_final_error_mm"] < 5.0
    from lfd.viz.mp4 import probe_video

    video = probe_video(tmp_path / "run_pick" / "video.mp4")
    assert video.codec == "h264" and video.frames >= 25  # at least a second of the DS run
    tower = json.loads((tmp_path / "tower" / "metrics.json").read_text())
    assert tower["full_tower"] and tower["stacked"] == 5 and tower["stood"], tower.get("failure_reason")
    assert all(b["stacked"] and b["at_rest"] and b["released"] for b in tower["blocks"].values())
    assert (tmp_path / "tower" / "tower_front.png").is_file()
    headline = ("pca_accuracy", "pca_reject_rate", "calibration_validation_rms_mm", "localization_max_error_mm",
                "localization_missed_blocks", "seds_final_error", "ds_pick_final_error_mm", "ds_pick_duration_s",
                "tower_blocks_stacked", "tower_height_cm", "tower_stood_5s", "tower_sim_s", "tower_wall_s",
                "push_trials", "push_vision_median_err_mm", "push_model_test_rmse_cm",
                "push_extrapolation_test_rmse_cm", "push_to_reached", "push_to_pushes", "push_to_final_error_cm")
    missing = [k for k in headline if k not in metrics or f"  {k}" not in result.output]
    assert not missing, missing  # every headline figure is printed and recorded
    assert probe_video(tmp_path / "tower" / "video.mp4").codec == "h264"
    assert probe_video(tmp_path / "push_to" / "push_to.mp4").codec == "h264"
    page = (tmp_path / "report.html").read_text()
    assert "push_to/push_to.mp4" in page and "tower/video.mp4" in page
