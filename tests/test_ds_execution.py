"""DS execution on the Katana through IK (``lfd run-ds``), checked with a known linear DS and end to end."""

import json

import mujoco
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
from lfd.tasks.katana.demo_recording import katana_teaching_setup, sample_initial_posture
from lfd.tasks.katana.ds.loop import run_ds, simulate_ds
from lfd.tasks.katana.setup import park_blocks


def linear_ds(rate: float = 2.0, spin: float = 0.0) -> SEDSModel:
    """A one-component SEDS model whose field is exactly ``xdot = A x``, ``A = -rate I + spin [e_z]x``
    (stable: ``A + A^T = -2 rate I``)."""
    a = -rate * np.eye(3) + spin * np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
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
    setup = katana_teaching_setup("pick")
    cell.reset()
    park_blocks(cell, at_xy=setup.park_xy)
    rng = np.random.default_rng(seed)
    Arm(cell, KATANA).teleport(sample_initial_posture(cell, KATANA, ik, setup, rng, target_base=target)[1])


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
    """Reduced configuration: 3 demonstrations, K = 2, 60 iterations, no video; trained with the README's
    minimum contraction rate (0.5 /s). With the relative margin alone this model crawled: 19.3 s to converge
    with margin 0.01 and not within the 20 s limit with 0.05 (2.6 mm left)."""
    monkeypatch.setenv("LFD_DATA", str(tmp_path))
    runner = CliRunner()
    res = runner.invoke(app, ["collect", "demos", "--task", "pick", "--n", "3", "--no-plot"])
    assert res.exit_code == 0, res.output
    model = tmp_path / "models" / "seds_pick.h5"
    res = runner.invoke(app, ["train-seds", "--demos", str(tmp_path / "demos" / "pick.h5"), "--K", "2",
                              "--max-iter", "60", "--step", "3", "--min-rate", "0.5", "--out", str(model)])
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


def test_halfspace_projection_is_exact_and_never_moves_away_from_a_member():
    from lfd.tasks.katana.ds.constraints import project_halfspaces

    normals = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    offsets = np.array([0.0, 0.1])
    # independent truth: the projection onto {z >= 0, x >= 0.1} clips each coordinate
    np.testing.assert_allclose(project_halfspaces(np.array([-0.3, 0.2, -0.5]), normals, offsets), [0.1, 0.2, 0.0])
    np.testing.assert_allclose(project_halfspaces(np.array([0.3, 0.2, -0.5]), normals, offsets), [0.3, 0.2, 0.0])
    rng = np.random.default_rng(0)
    n = rng.normal(size=(3, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    inside = rng.normal(size=3)
    offs = n @ inside - rng.uniform(0, 0.5, 3)  # a non-empty set holding `inside`
    for x in rng.normal(size=(200, 3)) * 2:
        p = project_halfspaces(x, n, offs)
        assert np.all(n @ p >= offs - 1e-9)
        assert np.linalg.norm(p - inside) <= np.linalg.norm(x - inside) + 1e-12  # non-expansive w.r.t. members
        # optimality: no feasible random point nearby is closer to x
        cand = p + rng.normal(size=(50, 3)) * 0.05
        feas = cand[np.all(cand @ n.T >= offs, axis=1)]
        assert np.all(np.linalg.norm(feas - x, axis=1) >= np.linalg.norm(p - x) - 1e-12)


def test_separating_halfspace():
    from lfd.tasks.katana.ds.constraints import separating_halfspace

    rng = np.random.default_rng(1)
    ball = rng.normal(size=(400, 3))
    ball /= np.linalg.norm(ball, axis=1, keepdims=True)  # unit sphere: the keep-out is the unit ball
    a, b = np.array([2.0, 0.5, 0.0]), np.array([2.0, -0.5, 0.3])
    hs = separating_halfspace(ball, a, b)
    assert hs is not None and hs.margin > 0.3
    assert np.all(ball @ hs.normal <= hs.offset + 1e-9)
    assert a @ hs.normal >= hs.offset + hs.margin - 1e-9 and b @ hs.normal >= hs.offset + hs.margin - 1e-9
    assert separating_halfspace(ball, [2.0, 0.0, 0.0], [-2.0, 0.0, 0.0]) is None  # the segment crosses the ball
    assert separating_halfspace(ball, a, b, min_margin=5.0) is None


def test_katana_keep_out_halfspace_is_top_down_reachable_and_clear_of_the_pedestal(katana):
    """Independent truth: every point of the half-space built for a far, sideways pick (the kind of motion
    that touched the pedestal) above the floor has a closed-form top-down solution, and with that posture
    MuJoCo finds no contact between the arm and the table or pedestal."""
    import mujoco

    from lfd.robots.katana import top_down_candidates
    from lfd.tasks.katana.ds.constraints import katana_keep_out, separating_halfspace, table_floor
    from lfd.tasks.katana.ds.loop import current_yaw

    cell, ik = katana
    setup = katana_teaching_setup("pick")
    cell.reset()
    park_blocks(cell, at_xy=setup.park_xy)
    arm = Arm(cell, KATANA)
    start, target = np.array([0.198, -0.072, 0.007]), np.array([0.173, 0.056, -0.091])
    arm.teleport(ik.solve(arm.cell.data.xpos[cell.body_id("katana_base")] + start, axis=[0, 0, -1.0]).q)
    mujoco.mj_forward(cell.model, cell.data)
    yaw = current_yaw(arm)
    keep_out = katana_keep_out(cell, KATANA, yaw)
    hs = separating_halfspace(keep_out.points, start, target)
    assert hs is not None and hs.margin > 0.01
    assert keep_out.reach is not None and keep_out.reach.contains(target) and keep_out.reach.contains(start)
    floor = table_floor(cell, KATANA)
    rng = np.random.default_rng(2)
    pts = rng.uniform([0.05, -0.3, floor], [0.4, 0.3, 0.12], size=(4000, 3))
    pts = pts[[p @ hs.normal >= hs.offset and keep_out.reach.contains(p) for p in pts]][:150]
    assert len(pts) > 100
    r = np.hypot(pts[:, 0], pts[:, 1])
    assert r.min() < 0.17 and r.max() > 0.29  # the set reaches in toward the base and out to the reach limit
    for p in pts:
        cands = [q for q in top_down_candidates(p, yaw, symmetric=True) if abs(q[0]) < np.pi / 2]
        assert cands, f"no top-down pose at {p}"
        q = min(cands, key=lambda c: abs(c[4]))
        arm.teleport(q)
        mujoco.mj_forward(cell.model, cell.data)
        assert not arm.arm_contacts(), f"arm touches an obstacle with the tool at {p}"


def test_reach_limit_projection_on_a_cylinder():
    from lfd.tasks.katana.ds.constraints import ReachLimit

    # r <= 1, -1 <= z <= 1 (independent truth: clip r and z separately)
    solid = ReachLimit(np.array([[-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]), np.array([-1.0, -1.0, -1.0]))
    np.testing.assert_allclose(solid.project(np.array([2.0, 0.0, 0.5])), [1.0, 0.0, 0.5])
    np.testing.assert_allclose(solid.project(np.array([3.0, 4.0, 2.0])), [0.6, 0.8, 1.0])
    np.testing.assert_allclose(solid.project(np.array([0.1, 0.2, -0.3])), [0.1, 0.2, -0.3])
    assert solid.contains(np.array([0.6, 0.8, 0.0])) and not solid.contains(np.array([0.6, 0.81, 0.0]))


def test_keep_out_keeps_a_swirling_ds_convergent_and_off_the_pedestal(katana):
    """A DS that swirls about the vertical would sweep the gripper past the pedestal (as the learned pick
    DS did from far sideways starts); projected, the distance to the target never grows, the reference
    stays in the convex set, and the executed motion touches nothing and never drops the top-down pose."""
    from lfd.tasks.katana.ds.constraints import katana_keep_out, separating_halfspace, table_floor
    from lfd.tasks.katana.ds.loop import current_yaw

    cell, ik = katana
    model = linear_ds(1.5, spin=-4.0)
    target = np.array([0.17, 0.06, -0.09])
    cell.reset()
    park_blocks(cell, at_xy=katana_teaching_setup("pick").park_xy)
    arm = Arm(cell, KATANA)
    start = np.array([0.2, -0.07, 0.0])
    arm.teleport(ik.solve(cell.data.xpos[cell.body_id("katana_base")] + start, axis=[0, 0, -1.0]).q)
    mujoco.mj_forward(cell.model, cell.data)
    keep_out = katana_keep_out(cell, KATANA, current_yaw(arm))
    floor = table_floor(cell, KATANA)
    free = simulate_ds(model, start, target, floor_z=floor)
    assert np.hypot(free[:, 0], free[:, 1]).min() < 0.12  # unprojected, it swings in toward the base
    path = simulate_ds(model, start, target, floor_z=floor, keep_out=keep_out)
    dist = np.linalg.norm(path - target, axis=1)
    assert np.all(np.diff(dist) <= 1e-12) and dist[-1] < 0.001
    hs = separating_halfspace(keep_out.points, start, target)
    assert np.all(path @ hs.normal >= hs.offset - 1e-9) and np.all(path[:, 2] >= min(floor, target[2]) - 1e-9)
    run = run_ds(cell, KATANA, model, target, ik=ik, floor_z=floor, keep_out=keep_out)
    assert run.converged and run.final_error_m < 0.005
    assert run.contact_steps == 0 and run.joint_limit_violations == 0 and run.ik_fallbacks == 0
    arm.teleport(run.joints[0])  # the same motion without the keep-out touches the pedestal
    assert run_ds(cell, KATANA, model, target, ik=ik, floor_z=floor).contact_steps > 0
