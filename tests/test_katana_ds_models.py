"""The shipped Katana DS path takes any DS model file: an LPV-DS model runs through ``lfd run-ds`` and
through the tower's motion legs (the ``build-tower --pick-model/--place-model`` plumbing)."""

import json

import numpy as np
from typer.testing import CliRunner

from lfd.cli import app
from lfd.learn.dynamical_system import load_ds
from lfd.learn.lpvds import LPVDSModel


def linear_lpvds(path, rate: float = 2.0):
    """A one-component LPV-DS with ``xdot = -rate x`` (x relative to the target), ``P = I``; saved to ``path``."""
    model = LPVDSModel([1.0], np.zeros((1, 3)), 0.01 * np.eye(3)[None], -rate * np.eye(3)[None], np.eye(3),
                       attractor=[0.2, 0.0, -0.09])
    return model.save(path)


def test_run_ds_accepts_an_lpvds_model_file(tmp_path, monkeypatch):
    monkeypatch.setenv("LFD_DATA", str(tmp_path))
    model = linear_lpvds(tmp_path / "lpvds_pick.h5")
    out = tmp_path / "run"
    res = CliRunner().invoke(app, ["run-ds", "--task", "pick", "--model", str(model), "--target", "0.21", "0.02",
                                   "-0.095", "--seed", "1", "--no-video", "--max-time", "8", "--out", str(out)])
    assert res.exit_code == 0, res.output
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["converged"] and metrics["final_error_mm"] < 5.0


def test_tower_motion_legs_run_an_lpvds_model(tmp_path):
    from lfd.robots.katana import base_to_world
    from lfd.tasks.katana.setup import katana_cell
    from lfd.tasks.katana.tower import BuildLog, TowerConfig, TowerMotion

    model = load_ds(linear_lpvds(tmp_path / "lpvds_place.h5"))
    assert isinstance(model, LPVDSModel)
    setup = katana_cell()
    log = BuildLog()
    motion = TowerMotion(setup.cell, setup.arm, setup.ik, TowerConfig(ds_max_time=8.0), log)
    target = base_to_world(setup.cell, np.array([0.22, 0.0, -0.04]))
    motion.reach(model, target, 0.0, "approach")
    ds = [e for e in log.events if e["kind"] == "ds"]
    assert ds and ds[-1]["converged"]  # every leg (via points round the base, then the target) ran the LPV-DS
    setup.cell.close()
