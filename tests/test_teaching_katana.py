"""Kinesthetic teaching on the Katana cell and the ``lfd collect demos`` command."""

import numpy as np
from typer.testing import CliRunner

from lfd.cli import app
from lfd.io.demos import load_h5
from lfd.robots.katana import KATANA, fk_base
from lfd.sim.cell import Cell
from lfd.tasks.katana.demo_recording import demo_rng, katana_teaching_setup, record_demonstration


def test_katana_pick_demo_matches_fk_and_points_down():
    cell = Cell.load("katana")
    demo = record_demonstration(cell, KATANA, katana_teaching_setup("pick"), demo_rng(0, 0))
    cell.close()
    assert demo.frame == "katana_base"
    tool2base = [fk_base(q) for q in demo.joints]  # the ROBOTS.md chain, numpy only
    np.testing.assert_allclose(demo.pos, [T[:3, 3] for T in tool2base], atol=1e-6)
    assert np.linalg.norm(demo.vel[0]) < 2e-3 and demo.final_error_m < 0.005
    # the wrist spring keeps the approach axis within a few degrees of straight down at the end
    assert -tool2base[-1][2, 0] > np.cos(np.deg2rad(10))
    assert demo.pos[0, 2] - demo.target[2] > 0.05  # approached from above


def test_collect_demos_cli_writes_file_plot_and_metrics(tmp_path):
    runner = CliRunner()
    out = tmp_path / "place.h5"
    res = runner.invoke(app, ["collect", "demos", "--task", "place", "--n", "2", "--seed", "1", "--out", str(out)])
    assert res.exit_code == 0, res.output
    demos, meta = load_h5(out)
    assert len(demos) == 2 and meta["task"] == "place" and meta["frame"] == "katana_base"
    assert (tmp_path / "place.png").exists() and (tmp_path / "place_metrics.json").exists()
    bad = runner.invoke(app, ["collect", "demos", "--task", "push", "--out", str(out)])
    assert bad.exit_code == 2 and "Available tasks" in bad.output
