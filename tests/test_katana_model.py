"""The Katana tabletop MJCF: compiles, steps, names, limits and masses as in ROBOTS.md, rest drift."""

import mujoco
import numpy as np
import pytest

from lfd.robots.arm import Arm
from lfd.robots.katana import JOINT_LOWER, JOINT_UPPER, KATANA
from lfd.sim.cell import Cell
from lfd.sim.katana_scene import BLOCKS

# ROBOTS.md: body masses [kg]
MASSES = {"katana_base": 1.405, "katana_link1": 0.748, "katana_link2": 0.802, "katana_link3": 0.792,
          "katana_link4": 0.691, "katana_link5": 0.256, "katana_gripper_link": 0.055,
          "katana_finger_left": 0.025, "katana_finger_right": 0.025}
RANGES = [(-3.025528, 2.891097), (-0.135228, 2.168572), (-2.221804, 2.054223), (-2.033309, 1.876133),
          (-2.993240, 2.870985)]


@pytest.fixture(scope="module")
def cell():
    return Cell.load("katana")


def test_compiles_and_steps(cell):
    cell.reset()
    cell.step(50)
    assert np.all(np.isfinite(cell.data.qpos))
    assert cell.model.opt.timestep == pytest.approx(0.002)
    assert cell.model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert cell.model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert cell.model.opt.impratio == pytest.approx(10.0)


def test_names(cell):
    for j in KATANA.joints:
        cell.joint_id(j)
    for a in (*KATANA.actuators, "katana_gripper"):
        cell.actuator_id(a)
    for cam in ("katana_wrist", "overhead", "front"):
        assert cam in cell.camera_names
    for site in ("katana_tool", "capture_cross", "tower_spot"):
        cell.site_id(site)
    for body in ("table", "pedestal", "capture_cross", "katana_base", *BLOCKS):
        cell.body_id(body)
    assert set(BLOCKS) <= set(cell.object_names)
    for n in ("light_key", "light_fill", "light_top"):
        assert mujoco.mj_name2id(cell.model, mujoco.mjtObj.mjOBJ_LIGHT, n) >= 0
    assert cell.model.vis.global_.offwidth == 1280 and cell.model.vis.global_.offheight == 960


def test_limits_masses_gravcomp(cell):
    m = cell.model
    for j, (lo, hi) in zip(KATANA.joints, RANGES, strict=True):
        assert np.allclose(m.jnt_range[cell.joint_id(j)], (lo, hi), atol=1e-6)
    assert np.allclose(JOINT_LOWER, [r[0] for r in RANGES]) and np.allclose(JOINT_UPPER, [r[1] for r in RANGES])
    for body, mass in MASSES.items():
        assert m.body_mass[cell.body_id(body)] == pytest.approx(mass, rel=1e-6)
        if body != "katana_base":
            assert m.body_gravcomp[cell.body_id(body)] == 1.0


def test_home_keyframe_matches_spec(cell):
    cell.reset("home")
    arm = Arm(cell, KATANA)
    assert np.allclose(arm.q, KATANA.home)
    assert np.allclose(arm.command, KATANA.home)
    assert cell.data.ctrl[cell.actuator_id("katana_gripper")] == pytest.approx(KATANA.gripper_open)
    assert not arm.arm_contacts()


def test_home_blocks_and_arm_hold_still_for_5s(cell):
    cell.reset("home")
    arm = Arm(cell, KATANA)
    start = {n: cell.body_pose(n).position for n in BLOCKS}
    tool0 = arm.tool_pose()[0]
    cell.step(int(round(5.0 / cell.timestep)))
    for n in BLOCKS:
        drift = np.linalg.norm(cell.body_pose(n).position - start[n])
        assert drift < 1e-3, f"{n} drifted {drift * 1000:.2f} mm"
        assert cell.body_pose(n).position[2] > 0.0
    assert np.linalg.norm(arm.tool_pose()[0] - tool0) < 1e-3
    assert np.max(np.abs(arm.q - np.asarray(KATANA.home))) < 2e-3


def test_renders(cell):
    cell.reset("home")
    for cam in ("front", "overhead", "katana_wrist"):
        img = cell.render_rgb(cam, 160, 120)
        assert img.shape == (120, 160, 3) and img.std() > 5
