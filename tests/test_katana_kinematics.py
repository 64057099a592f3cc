"""Katana forward kinematics against an independent implementation of the ROBOTS.md chain."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lfd.robots.ik import IKSolver
from lfd.robots.katana import JOINT_LOWER, JOINT_UPPER, KATANA, base_pose, base_to_world, fk_base, world_to_base
from lfd.sim.cell import Cell

# ROBOTS.md table: (parent -> child offset, URDF rpy) per joint, each joint about its local z.
CHAIN = [((0, 0, 0.2015), (0, 0, 0)), ((0, 0, 0), (np.pi / 2, 0, 0)), ((0.19, 0, 0), (0, 0, 0)),
         ((0.139, 0, 0), (np.pi, 0, 0)), ((0.1523, 0, 0), (np.pi / 2, 0, -np.pi / 2))]
TOOL = ((0, 0, -0.1505), (0, np.pi / 2, 0))


def reference_fk(q):
    """tool2base from homogeneous transforms built with scipy (URDF rpy = extrinsic xyz)."""
    def h(xyz, rpy):
        t = np.eye(4)
        t[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()
        t[:3, 3] = xyz
        return t
    t = np.eye(4)
    for (xyz, rpy), qi in zip(CHAIN, q, strict=True):
        t = t @ h(xyz, rpy) @ h((0, 0, 0), (0, 0, qi))
    return t @ h(*TOOL)


@pytest.fixture(scope="module")
def cell():
    return Cell.load("katana")


@pytest.fixture(scope="module")
def ik(cell):
    return IKSolver(cell, KATANA)


def test_zero_pose(cell, ik):
    tool_world, rot = ik.fk(np.zeros(5))
    tool_base = world_to_base(cell, tool_world)
    assert np.allclose(tool_base, [0.6318, 0.0, 0.2015], atol=1e-6)
    assert np.allclose(rot[:, 0], [1, 0, 0], atol=1e-9)  # approach axis along base +x
    assert np.allclose(reference_fk(np.zeros(5))[:3, 3], [0.6318, 0.0, 0.2015], atol=1e-12)


def test_mujoco_fk_matches_reference(cell, ik):
    rng = np.random.default_rng(1)
    b2w = base_pose(cell)
    for _ in range(100):
        q = rng.uniform(JOINT_LOWER, JOINT_UPPER)
        pos, rot = ik.fk(q)
        ref = b2w @ reference_fk(q)
        assert np.linalg.norm(pos - ref[:3, 3]) < 1e-6
        assert np.allclose(rot, ref[:3, :3], atol=1e-6)
        assert np.allclose(fk_base(q), reference_fk(q), atol=1e-9)


def test_base_frame_round_trip(cell):
    pts = np.random.default_rng(2).normal(size=(7, 3))
    assert np.allclose(world_to_base(cell, base_to_world(cell, pts)), pts)
    assert np.allclose(base_to_world(cell, np.zeros(3)), cell.body_pose("katana_base").position)
