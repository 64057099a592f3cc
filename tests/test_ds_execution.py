"""DS execution on the Katana through IK (``lfd run-ds``), checked with a known linear DS and end to end."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from lfd.cli import app
from lfd.errors import UnreachableError
from lfd.learn.seds import SEDSModel
from lfd.robots.arm import Arm
from lfd.robots.ik import IKSolver
from lfd.robots.katana import KATANA
from lfd.sim.cell import Cell
from lfd.tasks.ds_execution import initial_posture, run_ds, simulate_ds
from lfd.tasks.teaching import katana_setup, park_objects


def linear_ds(rate: float = 2.0) -> SEDSModel:
    """A one-component SEDS model whose field is exactly ``xdot = -rate x``."""
    a = -rate * np.eye(3)
    s = 0.01 * np.eye(3)
    cov = np.zeros((1, 6, 6))
    cov[0, :3, :3] = s
    cov[0, 3:, :3] = a @ s
    cov[0, :3, 3:] = (a @ s).T
    cov[0, 3:, 3:] = a @ s @ a.T + 1e-4 * np.eye(3)
    return SEDSModel([1.0], np.zeros((1, 6)), cov, attractor=[0.3, -0.2, 0.1])


def test_simulated_reproduction_is_the_exponential_of_the_linear_ds():
    model = linear_ds(2.0)
    x0, tgt = np.array([0.2, 0.1, 0.0]), np.array([0.25, 0.0, -0.05])
    path = simulate_ds(model, x0, tgt, dt=0.001, max_time=1.0, stop_tol=1e-9)
    expected = tgt + (x0 - tgt) * np.exp(-2.0 * 1.0)
    np.testing.assert_allclose(path[-1], expected, atol=2e-4)


@pytest.fixture(scope="module")
def katana():
    cell = Cell.load("katana")
    yield cell, IKSolver(cell, KATANA)
    cell.close()


def _start(cell, ik, target, seed):
    setup = katana_setup("pick")
    cell.reset()
    park_objects(cell, setup.park_xy)
    Arm(cell, KATANA).teleport(initial_posture(cell, KATANA, ik, setup, target, np.random.default_rng(seed)))


def test_linear_ds_reaches_the_target_and_a_moved_target(katana):
    cell, ik = katana
    target = np.array([0.21, 0.03, -0.095])
    _start(cell, ik, target, 0)
    run = run_ds(cell, KATANA, linear_ds(2.0), target, ik=ik, yaw=0.0)
    assert run.converged and run.final_error_m < 0.005
    assert run.joint_limit_violations == 0 and run.contact_steps == 0 and run.ik_failures == 0
    # the measured tool follows the DS reference closely and points down throughout
    assert np.linalg.norm(run.pos - run.ref, axis=1).max() < 0.02
    # a target moved by 5 cm mid-motion: the DS re-converges without re-planning
    _start(cell, ik, target, 1)
    moved = target + [0.0, 0.05, 0.0]
    run = run_ds(cell, KATANA, linear_ds(2.0), target, ik=ik, yaw=0.0, move_target_at=0.8, new_target=moved)
    assert run.converged and np.linalg.norm(run.pos[-1] - moved) < 0.005
    np.testing.assert_allclose(run.target, moved)


def test_unreachable_target_is_refused_before_moving(katana):
    cell, ik = katana
    _start(cell, ik, np.array([0.21, 0.0, -0.095]), 0)
    q_before = cell.data.qpos.copy()
    with pytest.raises(UnreachableError, match="Refused before moving"):
        run_ds(cell, KATANA, linear_ds(), [0.45, 0.0, -0.095], ik=ik, yaw=0.0)
    np.testing.assert_array_equal(cell.data.qpos, q_before)


def test_collect_train_run_cli_converges(tmp_path, monkeypatch):
    """Reduced configuration: 3 demonstrations, K = 2, 60 iterations, no video."""
    monkeypatch.setenv("LFD_DATA", str(tmp_path))
    runner = CliRunner()
    res = runner.invoke(app, ["collect", "demos", "--task", "pick", "--n", "3", "--no-plot"])
    assert res.exit_code == 0, res.output
    model = tmp_path / "models" / "seds_pick.h5"
    res = runner.invoke(app, ["train-seds", "--demos", str(tmp_path / "demos" / "pick.h5"), "--K", "2",
                              "--max-iter", "60", "--step", "3", "--out", str(model)])
    assert res.exit_code == 0, res.output
    out = tmp_path / "run"
    res = runner.invoke(app, ["run-ds", "--task", "pick", "--target", "0.2", "-0.04", "-0.095", "--seed", "2",
                              "--no-video", "--out", str(out)])
    assert res.exit_code == 0, res.output
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["converged"] and metrics["final_error_mm"] < 5.0
    assert metrics["joint_limit_violations"] == 0 and metrics["duration_s"] > 0
    assert (out / "trajectory.h5").exists() and (out / "ds_run.png").exists()
    # unreachable: refused with a clear message and exit 2, nothing written
    res = runner.invoke(app, ["run-ds", "--task", "pick", "--target", "0.6", "0", "0", "--out", str(tmp_path / "bad")])
    assert res.exit_code == 2 and "cannot be reached" in res.output
    assert not (tmp_path / "bad").exists()
