"""Kinesthetic teaching: the simulated teacher back-drives an arm whose motors are off.

Checked against independent truth: recorded tool positions equal an independent forward kinematics
of the recorded joints; demonstrations start at rest and end at the taught target.
"""

import numpy as np
import pytest

from lfd.io.demos import load_h5
from lfd.robots.arm import Arm
from lfd.robots.spec import ArmSpec
from lfd.sim.cell import Cell
from lfd.tasks.katana.demo_recording import TeachingSetup, collect_demos, demo_rng, record_demonstration
from lfd.tasks.katana.teaching_hand import HandGains, TeacherHand, Tremor, make_hand_path, motors_off
from lfd.viz.katana_plots import plot_demos

SPEC = ArmSpec(name="tiny", joints=("j1", "j2", "j3"), actuators=("a1", "a2", "a3"), tool_site="tool",
               base_body="base", home=(0.0, 0.5, -1.0), ik_seed=(0.0, 0.5, -1.0), max_velocity=(1.0, 1.0, 1.0),
               arm_bodies=("l1",), obstacle_bodies=("table",))
#: Base frame of the tiny arm: the body "base", 5 cm above the world origin (axes parallel).
SETUP = TeachingSetup("pick", target_low=(0.25, -0.1, 0.0), target_high=(0.32, 0.1, 0.03),
                      start_low=(-0.05, -0.1, 0.08), start_high=(0.03, 0.1, 0.12), point_down=False)
#: The demonstration ends when the hand holds the tool at the target and the arm is at rest; the
#: residual is the spring's static error plus tremor (measured 0.1-2.3 mm on both arms). 5 mm is the
#: accuracy the DS execution is asked for, so the demos must be at least that good.
END_TOL_M = 0.005


def tiny_fk_base(q):
    """Independent FK of the tiny arm in its base frame: shoulder 0.1 above the base, links 0.25, 0.2."""
    q1, q2, q3 = q
    r = 0.25 * np.cos(q2) + 0.2 * np.cos(q2 + q3)
    z = 0.1 + 0.25 * np.sin(q2) + 0.2 * np.sin(q2 + q3)
    return np.array([r * np.cos(q1), r * np.sin(q1), z])


@pytest.fixture
def cell(tiny_arm_xml):
    c = Cell.from_xml_string(tiny_arm_xml)
    yield c
    c.close()


def test_demo_starts_at_rest_ends_at_target_and_matches_fk(cell):
    demo = record_demonstration(cell, SPEC, SETUP, demo_rng(0, 0))
    assert demo.frame == "base"
    assert np.allclose(np.diff(demo.t), 0.01)  # 100 Hz
    assert np.linalg.norm(demo.vel[0]) < 2e-3  # at rest when the motors go off
    assert np.linalg.norm(demo.vel[-1]) < 5e-3  # and at rest at the end
    assert demo.final_error_m < END_TOL_M
    fk = np.array([tiny_fk_base(q) for q in demo.joints])
    np.testing.assert_allclose(demo.pos, fk, atol=1e-9)
    # the arm's dynamics shape the motion: it lags the teacher's intended path
    assert np.linalg.norm(demo.hand - demo.pos, axis=1).max() > 0.005
    assert np.linalg.norm(demo.pos[0] - demo.target) > 0.05


def test_motors_off_leaves_only_passive_dynamics(cell):
    arm = Arm(cell, SPEC)
    arm.teleport([0.0, 0.4, -0.8])
    arm.set_command([1.0, 1.0, -1.0])  # a set-point far away: ignored while the motors are off
    with motors_off(arm):
        cell.step(250)
        assert np.abs(cell.data.actuator_force[arm.act_idx]).max() == 0.0
        np.testing.assert_allclose(arm.q, [0.0, 0.4, -0.8], atol=1e-6)  # gravity compensated
    assert np.abs(cell.model.actuator_gainprm[arm.act_idx, 0]).min() > 0  # servos back on
    np.testing.assert_allclose(arm.command, arm.q)  # holding where the arm is


def test_hand_path_and_tremor_are_seeded_and_rest_at_the_ends():
    rng = np.random.default_rng(3)
    path = make_hand_path([0.2, 0.0, 0.2], [0.3, 0.1, 0.05], "pick", rng)
    np.testing.assert_allclose(path.position(0.0), [0.2, 0.0, 0.2])
    np.testing.assert_allclose(path.position(path.duration_s + 1.0), [0.3, 0.1, 0.05])
    eps = 1e-4
    v_end = (path.position(path.duration_s) - path.position(path.duration_s - eps)) / eps
    assert np.linalg.norm(v_end) < 1e-3
    # pick: the last part of the path comes down from above the target
    p = path.sample(np.linspace(0.85, 1.0, 5) * path.duration_s)
    assert np.all(np.diff(p[:, 2]) < 0)
    tremor = Tremor.random(np.random.default_rng(1), rms_m=0.001)
    samples = np.array([tremor.offset(t) for t in np.arange(1.0, 11.0, 0.001)])
    assert np.sqrt((samples ** 2).mean()) == pytest.approx(0.001, rel=0.25)
    assert np.allclose(tremor.offset(0.0), 0.0)
    a = make_hand_path([0.2, 0.0, 0.2], [0.3, 0.1, 0.05], "place", np.random.default_rng(5))
    b = make_hand_path([0.2, 0.0, 0.2], [0.3, 0.1, 0.05], "place", np.random.default_rng(5))
    np.testing.assert_array_equal(a.control_points, b.control_points)
    assert a.control_points[1, 2] > 0.2 and a.control_points[2, 2] > 0.05  # a lifting arc


def test_teacher_wrench_pulls_toward_the_hand(cell):
    arm = Arm(cell, SPEC)
    path = make_hand_path(arm.tool_pose()[0], arm.tool_pose()[0] + [0.0, 0.0, 0.05], "place",
                          np.random.default_rng(0))
    hand = TeacherHand(arm, path, None, HandGains(), down=None)
    with motors_off(arm):
        force = hand.step(path.duration_s)  # the hand is at the end, 5 cm above the tool
    assert force[2] > 0 and abs(force[0]) < 1e-6 + abs(force[2])


def test_collect_resumes_and_matches_an_uninterrupted_run(cell, tmp_path):
    full = collect_demos(cell, SPEC, SETUP, 3, tmp_path / "full.h5", seed=4)
    part = collect_demos(cell, SPEC, SETUP, 2, tmp_path / "part.h5", seed=4)
    assert part.new == 2
    resumed = collect_demos(cell, SPEC, SETUP, 3, tmp_path / "part.h5", seed=4)
    assert (resumed.new, resumed.resumed) == (1, 2)
    for a, b in zip(full.demos, resumed.demos, strict=True):
        np.testing.assert_array_equal(a.joints, b.joints)
    demos, meta = load_h5(tmp_path / "part.h5")  # the learning core's reader
    assert meta["task"] == "pick" and meta["frame"] == "base" and meta["units"] == "m"
    assert len(demos) == 3 and demos[0].joints.shape[1] == 3 and demos[0].quat.shape[1] == 4
    assert not (tmp_path / "part.h5.tmp").exists()
    from lfd.errors import DataFileError

    with pytest.raises(DataFileError, match="seed"):
        collect_demos(cell, SPEC, SETUP, 3, tmp_path / "part.h5", seed=5)
    assert plot_demos(full.demos, tmp_path / "demos.png").stat().st_size > 10_000
