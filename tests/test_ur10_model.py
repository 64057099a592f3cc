"""The UR-10 push cell MJCF: compiles and steps, names, kinematics against the DH table, rest drift."""

import mujoco
import numpy as np
import pytest

from lfd.robots.arm import Arm
from lfd.robots.ur10 import (
    UR10,
    UR10_HOME,
    UR10_MOUNT_POSITION,
    UR10_MOUNT_ROTATION,
    base2world,
    tcp2flange,
    ur10_dh_fk,
    ur10_flange_world,
    ur10_tcp_world,
)
from lfd.sim.cell import Cell


@pytest.fixture(scope="module")
def cell() -> Cell:
    return Cell.load("ur10")


def test_compiles_and_steps(cell: Cell) -> None:
    cell.reset()
    cell.step(50)
    assert np.all(np.isfinite(cell.data.qpos))
    assert cell.model.opt.timestep == pytest.approx(0.002)


def test_names(cell: Cell) -> None:
    for j in UR10.joints:
        cell.joint_id(j)
    for a in UR10.actuators:
        cell.actuator_id(a)
    for s in ("ur10_tcp", "ur10_flange"):
        cell.site_id(s)
    for b in ("table", "walls", "cell_frame", "ur10_base", "ur10_gripper"):
        cell.body_id(b)
    for g in ("table_half_a", "table_half_b", "ceiling", "pillar_1", "pillar_4", "wall_px"):
        cell.geom_id(g)
    assert set(cell.camera_names) == {"depth_cam_1", "depth_cam_2", "depth_cam_3", "depth_cam_4", "side",
                                      "ur10_wrist"}
    assert set(cell.object_names) == {"ball", "duck", "brick"}
    assert cell.model.vis.global_.offwidth == 1280 and cell.model.vis.global_.offheight == 960


def test_servos_and_masses(cell: Cell) -> None:
    m = cell.model
    kp = [m.actuator_gainprm[cell.actuator_id(a)][0] for a in UR10.actuators]
    assert kp == [4000, 4000, 3500, 3200, 3200, 3200]
    force = [m.actuator_forcerange[cell.actuator_id(a)][1] for a in UR10.actuators]
    assert force == [330, 330, 150, 56, 56, 56]
    dof = [m.jnt_dofadr[cell.joint_id(j)] for j in UR10.joints]
    assert np.allclose(m.dof_damping[dof], [350, 350, 200, 30, 30, 30])
    assert np.allclose(m.dof_armature[dof], 0.1)
    masses = [m.body_mass[cell.body_id(b)] for b in ("ur10_base", "ur10_shoulder_link", "ur10_upper_arm_link",
                                                     "ur10_forearm_link", "ur10_wrist_1_link",
                                                     "ur10_wrist_2_link", "ur10_wrist_3_link", "ur10_gripper")]
    assert np.allclose(masses, [4.0, 7.778, 12.93, 3.87, 1.96, 1.96, 0.202, 0.9])
    arm = Arm(cell, UR10)
    assert np.allclose(arm.lower, [-2 * np.pi, -2 * np.pi, -np.pi, -2 * np.pi, -2 * np.pi, -2 * np.pi])
    # the explicit exclude of the base/shoulder pair (ROBOTS.md)
    pairs = {(int(x) >> 16, int(x) & 0xFFFF) for x in m.exclude_signature}
    b, s = cell.body_id("ur10_base"), cell.body_id("ur10_shoulder_link")
    assert (b, s) in pairs or (s, b) in pairs


def test_mount(cell: Cell) -> None:
    cell.reset()
    pose = cell.body_pose("ur10_base")
    assert np.allclose(pose.position, UR10_MOUNT_POSITION)
    rot = cell.data.xmat[cell.body_id("ur10_base")].reshape(3, 3)
    assert np.allclose(rot, UR10_MOUNT_ROTATION, atol=1e-12)
    assert pose.position[2] == pytest.approx(1.43)  # table top at z = 0


def test_fk_matches_dh(cell: Cell) -> None:
    """MuJoCo's flange site and tool site match the independent DH chain to 1e-6 m."""
    arm = Arm(cell, UR10)
    rng = np.random.default_rng(3)
    data = mujoco.MjData(cell.model)
    for _ in range(50):
        q = rng.uniform(arm.lower, arm.upper)
        data.qpos[arm.qpos_idx] = q
        mujoco.mj_kinematics(cell.model, data)
        for site, truth in (("ur10_flange", ur10_flange_world(q)), ("ur10_tcp", ur10_tcp_world(q))):
            s = cell.site_id(site)
            assert np.linalg.norm(data.site_xpos[s] - truth[:3, 3]) < 1e-6
            assert np.abs(data.site_xmat[s].reshape(3, 3) - truth[:3, :3]).max() < 1e-6


def test_dh_zero_pose() -> None:
    """At q = 0 the UR DH chain is stretched along base -x: flange at (a2 + a3, -(d4 + d6), d1 - d5)."""
    t = ur10_dh_fk(np.zeros(6))
    assert np.allclose(t[:3, 3], [-0.612 - 0.5723, -(0.163941 + 0.0922), 0.1273 - 0.1157])
    assert np.allclose(tcp2flange()[:3, 0], [0, 0, 1])  # approach = flange z
    assert np.allclose(base2world()[:3, 2], [0, 0, -1])  # hung upside down


def test_home_pose(cell: Cell) -> None:
    cell.reset()
    arm = Arm(cell, UR10)
    assert np.allclose(arm.q, UR10_HOME) and np.allclose(arm.command, UR10_HOME)
    pos, rot = arm.tool_pose()
    assert rot[:, 0] @ np.array([0, 0, -1]) > 0.999  # tool pointing down
    assert 0.5 < pos[2] < 1.0
    assert not arm.arm_contacts()


def test_rest_drift_short(cell: Cell) -> None:
    """Arm holding home, objects at rest: < 1 mm drift over 1 s (5 s in the slow test)."""
    _check_drift(cell, 1.0)


@pytest.mark.slow
def test_rest_drift_5s(cell: Cell) -> None:
    _check_drift(cell, 5.0)


def _check_drift(cell: Cell, seconds: float) -> None:
    cell.reset()
    arm = Arm(cell, UR10)
    start = {n: cell.body_pose(n).position for n in cell.object_names}
    tool0 = arm.tool_pose()[0]
    cell.step(int(round(seconds / cell.timestep)))
    for n, p in start.items():
        assert np.linalg.norm(cell.body_pose(n).position - p) < 1e-3, n
    assert np.linalg.norm(arm.tool_pose()[0] - tool0) < 1e-3
