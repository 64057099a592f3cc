"""Katana scene helpers: block catalogue vs the MJCF, random layouts, marked spots, tower reach."""

import mujoco
import numpy as np
import pytest

from lfd.errors import InvalidInputError, SceneError
from lfd.robots.katana import world_to_base
from lfd.sim.cell import Cell
from lfd.sim.katana_scene import (
    BLOCKS,
    CAPTURE_HEIGHT,
    REACH_R_MAX,
    REACH_R_MIN,
    TOWER_ORDER,
    apply_layout,
    block_info,
    block_reachable,
    capture_tool_position,
    radial_yaw,
    random_block_layout,
    top_down_reachable,
    tower_heights,
    tower_spot_position,
    transit_height,
)
from lfd.sim.transforms import quat_to_matrix


@pytest.fixture(scope="module")
def cell():
    return Cell.load("katana")


def test_catalogue_matches_model(cell):
    m = cell.model
    assert len(BLOCKS) >= 5 and len({b.shape for b in BLOCKS.values()}) >= 3
    assert len({b.colour for b in BLOCKS.values()}) == len(BLOCKS)
    for name, info in BLOCKS.items():
        g = [i for i in range(m.ngeom) if m.geom_bodyid[i] == cell.body_id(name)]
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for gid in g:  # bounding box in the body frame: mesh vertices, else the (axis-aligned) geom AABB
            rot = quat_to_matrix(m.geom_quat[gid])
            if m.geom_type[gid] == mujoco.mjtGeom.mjGEOM_MESH:
                mid = m.geom_dataid[gid]
                verts = m.mesh_vert[m.mesh_vertadr[mid]:m.mesh_vertadr[mid] + m.mesh_vertnum[mid]]
                pts = verts @ rot.T + m.geom_pos[gid]
                lo, hi = np.minimum(lo, pts.min(axis=0)), np.maximum(hi, pts.max(axis=0))
            else:
                assert np.allclose(rot, np.eye(3))
                c, half = m.geom_aabb[gid][:3] + m.geom_pos[gid], m.geom_aabb[gid][3:]
                lo, hi = np.minimum(lo, c - half), np.maximum(hi, c + half)
        assert np.allclose(hi - lo, info.size, atol=2e-4), name
        assert np.allclose((hi + lo) / 2, 0.0, atol=2e-4), name  # body origin = bbox centre
        assert 0.02 <= info.grasp_width <= 0.07  # fits the open gripper (0.095 m)
        assert 0.0118 + 0.003 <= info.grasp_height <= info.height  # finger tips clear the table


def test_unknown_block_lists_names():
    with pytest.raises(SceneError, match="block_cube"):
        block_info("block_sphere")


def test_random_layout(cell):
    lay1 = random_block_layout(np.random.default_rng(5), cell)
    lay2 = random_block_layout(np.random.default_rng(5), cell)
    assert set(lay1) == set(BLOCKS)
    spots = [capture_tool_position(cell)[:2], tower_spot_position(cell)[:2]]
    for name, (pos, yaw) in lay1.items():
        assert np.allclose(pos, lay2[name][0]) and yaw == lay2[name][1]
        r = np.hypot(*world_to_base(cell, pos)[:2])
        assert REACH_R_MIN <= r <= REACH_R_MAX
        assert pos[2] == pytest.approx(block_info(name).rest_z)
        assert block_reachable(cell, name, pos, yaw)
        for s in spots:
            assert np.linalg.norm(pos[:2] - s) > block_info(name).footprint_radius
        for other, (p2, _) in lay1.items():
            if other != name:
                gap = np.linalg.norm(pos[:2] - p2[:2])
                assert gap > block_info(name).footprint_radius + block_info(other).footprint_radius


def test_layout_rests_on_table(cell):
    cell.reset()
    lay = random_block_layout(np.random.default_rng(11), cell)
    apply_layout(cell, lay)
    cell.step(500)
    for name, (pos, _) in lay.items():
        assert np.linalg.norm(cell.body_pose(name).position - pos) < 1e-3


def test_layout_impossible_raises(cell):
    with pytest.raises(InvalidInputError):
        random_block_layout(np.random.default_rng(0), cell, r_min=0.17, r_max=0.175, angle_range=(0, 0.1),
                            max_tries=50)


def test_full_tower_and_capture_reachable_top_down(cell):
    spot = tower_spot_position(cell)
    yaw = radial_yaw(cell, spot)
    for name, support in zip(TOWER_ORDER, tower_heights(), strict=True):
        info = block_info(name)
        place = np.array([spot[0], spot[1], support + info.grasp_height + 0.003])
        above = transit_height(name, support) - place[2]
        assert top_down_reachable(cell, place, yaw, approach_height=above), name
    assert sum(b.height for b in BLOCKS.values()) > 0.18
    assert top_down_reachable(cell, capture_tool_position(cell), 0.0, approach_height=0.0)
    assert CAPTURE_HEIGHT > 0.05
