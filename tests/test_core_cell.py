"""The Cell API on a tiny inline scene: names, placement, cameras, errors."""

import numpy as np
import pytest

from lfd.errors import InvalidInputError, SceneError
from lfd.sim.cell import Cell


@pytest.fixture
def cell(tiny_arm_xml):
    with Cell.from_xml_string(tiny_arm_xml) as c:
        yield c


def test_names_and_home_keyframe(cell):
    assert cell.object_names == ["box"]
    assert cell.camera_names == ["top"]
    assert cell.data.qpos[1] == pytest.approx(0.5)  # home keyframe applied


def test_unknown_names_list_the_valid_ones(cell):
    with pytest.raises(SceneError, match="Available camera names: \\['top'\\]"):
        cell.render_rgb("nope")
    with pytest.raises(SceneError, match="not a free object"):
        cell.set_object_pose("l2", [0, 0, 0])
    with pytest.raises(SceneError, match="unknown cell"):
        Cell.load("kuka")


def test_bad_scene_files_are_reported(tmp_path):
    with pytest.raises(SceneError, match="not found"):
        Cell.from_file(tmp_path / "missing.xml")
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><geom type='sphere'/></worldbody>")
    with pytest.raises(SceneError, match="does not compile"):
        Cell.from_file(bad)


def test_set_object_pose_and_rest(cell):
    cell.set_object_pose("box", [0.1, -0.2, 0.02], yaw=0.4)
    pose = cell.body_pose("box")
    np.testing.assert_allclose(pose.position, [0.1, -0.2, 0.02])
    assert pose.yaw == pytest.approx(0.4)
    with pytest.raises(InvalidInputError, match="NaN"):
        cell.set_object_pose("box", [np.nan, 0, 0])
    with pytest.raises(InvalidInputError, match="expected shape \\(3,\\)"):
        cell.set_object_pose("box", [0, 0])


def test_depth_backprojects_to_the_table_plane(cell):
    # Project a known table point into the 'top' camera, read the depth there, back-project it.
    w, h = 64, 48
    point = np.array([-0.3, -0.3, 0.0])
    intr = cell.camera_intrinsics("top", w, h)
    cam2world = cell.camera_pose("top")
    p_cam = np.linalg.inv(cam2world)[:3, :3] @ point + np.linalg.inv(cam2world)[:3, 3]
    u, v = np.round(intr.project(p_cam[None, :])[0]).astype(int)
    pts_cam = intr.backproject(cell.render_depth("top", w, h))
    back = cam2world[:3, :3] @ pts_cam[v, u] + cam2world[:3, 3]
    assert back[2] == pytest.approx(0.0, abs=2e-3)
    np.testing.assert_allclose(back[:2], point[:2], atol=0.03)  # within one pixel footprint


def test_projection_of_a_known_point(cell):
    w, h = 64, 48
    cell.set_object_pose("box", [0.3, 0.2, 0.02])
    intr = cell.camera_intrinsics("top", w, h)
    world2cam = np.linalg.inv(cell.camera_pose("top"))
    p = world2cam[:3, :3] @ [0.3, 0.2, 0.04] + world2cam[:3, 3]
    u, v = intr.project(p[None, :])[0]
    rgb = cell.render_rgb("top", w, h)
    assert rgb[int(round(v)), int(round(u)), 0] > 150  # the red box is where the model says
    assert rgb[int(round(v)), int(round(u)), 1] < 80
