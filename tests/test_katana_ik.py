"""Katana top-down IK: reachable targets (built by FK) are solved, unreachable ones are refused."""

import numpy as np
import pytest

from lfd.robots.ik import IKSolver, top_down_rotation
from lfd.robots.katana import (
    GRIPPER_OPEN,
    JOINT_LOWER,
    JOINT_UPPER,
    KATANA,
    base_to_world,
    finger_joint_positions,
    solve_top_down,
    tool_yaw,
    top_down_candidates,
)
from lfd.sim.cell import Cell
from lfd.sim.transforms import rotation_angle
from test_katana_kinematics import reference_fk


@pytest.fixture(scope="module")
def cell():
    return Cell.load("katana")


@pytest.fixture(scope="module")
def ik(cell):
    return IKSolver(cell, KATANA)


def reachable_targets(cell, n, seed=0):
    """World (position, yaw) of random joint vectors whose approach axis points down (J4 = J2+J3+pi/2)."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        q = rng.uniform(JOINT_LOWER, JOINT_UPPER)
        q[3] = q[1] + q[2] + np.pi / 2
        if not JOINT_LOWER[3] <= q[3] <= JOINT_UPPER[3]:
            continue
        t = reference_fk(q)
        assert np.allclose(t[:3, 0], [0, 0, -1], atol=1e-9)
        pos = base_to_world(cell, t[:3, 3])
        if pos[2] < 0.0:  # below the table top
            continue
        out.append((pos, tool_yaw(t[:3, :3])))
    return out


def check(cell, q, pos, yaw, symmetric):
    t = reference_fk(q)
    perr = np.linalg.norm(base_to_world(cell, t[:3, 3]) - pos)
    yaws = (yaw, yaw + np.pi) if symmetric else (yaw,)
    oerr = min(rotation_angle(t[:3, :3], top_down_rotation(y)) for y in yaws)
    inside = np.all(q >= JOINT_LOWER - 1e-9) and np.all(q <= JOINT_UPPER + 1e-9)
    return perr <= 1e-3 and oerr <= np.deg2rad(1.0) and inside


@pytest.mark.parametrize("symmetric", [False, True])
def test_200_reachable_top_down_targets(cell, ik, symmetric):
    targets = reachable_targets(cell, 200)
    ok = 0
    for pos, yaw in targets:
        res = solve_top_down(ik, pos, yaw, cell=cell, symmetric=symmetric)
        ok += bool(res.success and check(cell, res.q, pos, yaw, symmetric))
    assert ok >= 198, f"{ok}/200 solved"


def test_50_unreachable_targets_are_refused(cell, ik):
    rng = np.random.default_rng(3)
    targets = []
    for i in range(50):
        a = rng.uniform(-np.pi, np.pi)
        kind = i % 3
        if kind == 0:  # too far
            r, z = rng.uniform(0.36, 0.6), rng.uniform(-0.1, 0.2)
        elif kind == 1:  # too high to point down
            r, z = rng.uniform(0.0, 0.3), rng.uniform(0.16, 0.4)
        else:  # too close to the base axis, low
            r, z = rng.uniform(0.0, 0.08), rng.uniform(-0.12, -0.04)
        targets.append((base_to_world(cell, [r * np.cos(a), r * np.sin(a), z]), rng.uniform(-np.pi, np.pi)))
    for pos, yaw in targets:
        res = solve_top_down(ik, pos, yaw, cell=cell)
        assert not res.success, f"unreachable target {pos} returned as solved"
        assert res.reason and res.position_error_m + res.orientation_error_rad > 1e-4
        assert not top_down_candidates(pos - base_to_world(cell, np.zeros(3)), yaw, symmetric=True)


def test_symmetric_yaw_keeps_j5_inside_limits(cell, ik):
    pos = base_to_world(cell, [0.22, 0.0, -0.08])
    # yaw pi at bearing 0 needs J5 = +-pi (outside +-2.99/2.87); yaw + pi = 0 is the same grasp.
    strict = solve_top_down(ik, pos, np.pi, cell=cell, symmetric=False)
    sym = solve_top_down(ik, pos, np.pi, cell=cell, symmetric=True)
    assert not strict.success
    assert sym.success and abs(sym.q[4]) < 0.1


def _contact_with(cell, geoms_a, geoms_b) -> bool:
    """MuJoCo's own collision detection at the cell's current state: any contact between the two geom sets."""
    import mujoco

    mujoco.mj_forward(cell.model, cell.data)
    return bool(cell.contacts_between(geoms_a, geoms_b))


def test_clearance_agrees_with_the_simulators_contacts_near_the_pedestal():
    """Top-down poses down a vertical line next to the pedestal: the IK model's clearance is negative exactly where
    the simulated arm, set to the same joints, touches the pedestal, and the near-miss poses are not in contact."""
    from lfd.tasks.katana.setup import katana_cell

    setup = katana_cell()
    cell, arm, ik = setup.cell, setup.arm, setup.ik
    pedestal = cell.geoms_above(arm.obstacle_geoms, 0.0)
    assert len(pedestal) == 1  # the table top is not raised above itself
    qadr = [cell.model.jnt_qposadr[cell.joint_id(j)] for j in KATANA.joints]
    signs = []
    for opening in (GRIPPER_OPEN, 0.055):
        fingers = finger_joint_positions(opening)
        for name, value in fingers.items():
            cell.data.qpos[cell.model.jnt_qposadr[cell.joint_id(name)]] = value
        for yaw, z in [(y, z) for y in (-1.18, -0.39, 0.39) for z in (0.06, 0.04, 0.02, 0.015)]:
            res = solve_top_down(ik, np.array([-0.124, 0.127, z]), yaw, cell=cell, q0=arm.q, symmetric=False)
            assert res.success
            gap = ik.clearance(res.q, arm.arm_geoms, pedestal, joints=fingers)
            cell.data.qpos[qadr] = res.q
            touching = _contact_with(cell, arm.arm_geoms, pedestal)
            if abs(gap) > 1e-3:
                assert touching == (gap < 0), (opening, yaw, z, gap)
            signs.append(gap < 0)
    assert any(signs) and not all(signs)  # the line passes both kinds of pose
    cell.close()


def test_grasp_lines_keep_the_arm_off_the_pedestal():
    """A block beside the pedestal: of the grasp yaws offered, the line check takes one whose descent keeps every
    pose LINE_CLEARANCE from the pedestal, and refuses the yaw whose wrist would touch it at the bottom."""
    from lfd.tasks.katana.setup import katana_cell
    from lfd.tasks.katana.tower import BuildLog, TowerConfig, TowerMotion
    from lfd.tasks.katana.tower.motion import LINE_CLEARANCE

    setup = katana_cell()
    motion = TowerMotion(setup.cell, setup.arm, setup.ik, TowerConfig(), BuildLog())
    xy = np.array([-0.124, 0.127])
    assert not motion.line_clear(xy, 0.08, 0.015, -1.18)
    assert not motion.line_clear(xy, 0.08, 0.015, -1.18, 0.055) and motion.line_clear(xy, 0.08, 0.015, 0.39, 0.055)
    yaw, top = motion.line_yaw(xy, 0.08, 0.015, [-1.18, 0.39])
    assert abs(yaw - 0.39) < 1e-6 or abs(abs(yaw - 0.39) - np.pi) < 1e-6
    for z in np.arange(top, 0.015, -0.01):
        res = solve_top_down(setup.ik, np.array([*xy, z]), yaw, cell=setup.cell, q0=setup.arm.q, symmetric=False)
        assert setup.ik.clearance(res.q, setup.arm.arm_geoms, motion.raised_obstacles) >= LINE_CLEARANCE
    setup.cell.close()
