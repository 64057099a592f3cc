"""Point clouds from depth cameras against a synthetic scene with known object positions."""

import numpy as np
import pytest

from lfd.errors import InvalidInputError
from lfd.perception.color_filter import STUDY_THRESHOLDS, RGBThreshold, threshold_for
from lfd.perception.pointcloud import (
    PointCloud,
    VisionSystem,
    estimate_position,
    perturb_extrinsics,
    remove_statistical_outliers,
    render_cloud,
    voxel_downsample,
)
from lfd.sim.cell import Cell

# A grey 2 m table with its surface at z = 0, three coloured primitives, four corner cameras
# 1.03 m up aimed at the centre (the study's layout).
SCENE = """
<mujoco model="pc_test">
  <visual><global offwidth="640" offheight="480"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.5 0.5 0.5"/></visual>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" diffuse="0.6 0.6 0.6"/>
    <body name="table" pos="0 0 -0.02"><geom type="box" size="1 1 0.02" rgba="0.55 0.55 0.55 1"/></body>
    <body name="centre" pos="0 0 0"/>
    <body name="ball" pos="0.25 0.1 0.035"><freejoint/>
      <geom type="sphere" size="0.035" rgba="0.85 0.05 0.02 1"/></body>
    <body name="duck" pos="-0.3 0.2 0.04"><freejoint/>
      <geom type="ellipsoid" size="0.05 0.04 0.04" rgba="0.1 0.15 0.8 1"/></body>
    <body name="brick" pos="0.1 -0.35 0.03"><freejoint/>
      <geom type="box" size="0.04 0.03 0.03" rgba="0.9 0.8 0.05 1"/></body>
    <camera name="c1" pos="0.95 0.95 1.03" mode="targetbody" target="centre" fovy="55"/>
    <camera name="c2" pos="-0.95 0.95 1.03" mode="targetbody" target="centre" fovy="55"/>
    <camera name="c3" pos="-0.95 -0.95 1.03" mode="targetbody" target="centre" fovy="55"/>
    <camera name="c4" pos="0.95 -0.95 1.03" mode="targetbody" target="centre" fovy="55"/>
  </worldbody>
</mujoco>
"""
CAMS = ("c1", "c2", "c3", "c4")
TRUE = {"ball": (0.25, 0.1, 0.035), "duck": (-0.3, 0.2, 0.04), "brick": (0.1, -0.35, 0.03)}


@pytest.fixture(scope="module")
def cell():
    c = Cell.from_xml_string(SCENE)
    yield c
    c.close()


def _vision(cell, **kw):
    return VisionSystem.for_table(cell, CAMS, table_z=0.0, half_x=1.0, half_y=1.0, **kw)


def test_table_points_lie_on_the_table_plane_in_the_world_frame(cell):
    # Independent truth: the table top is the plane z = 0; pixels of the table must map onto it.
    cloud = render_cloud(cell, "c2", 160, 120)
    grey = np.all(np.abs(cloud.colors.astype(int) - cloud.colors[:, :1].astype(int)) < 3, axis=1)
    table = cloud.points[grey & (np.abs(cloud.points[:, 0]) < 0.9) & (np.abs(cloud.points[:, 1]) < 0.9)]
    assert len(table) > 1000
    assert np.max(np.abs(table[:, 2])) < 2e-3


def test_ball_points_lie_on_the_sphere(cell):
    cloud = render_cloud(cell, "c3", 320, 240)
    red = cloud.points[STUDY_THRESHOLDS["ball"].mask(cloud.colors)]
    assert len(red) > 20
    r = np.linalg.norm(red - np.array(TRUE["ball"]), axis=1)
    assert np.median(np.abs(r - 0.035)) < 2e-3


@pytest.mark.parametrize("name", ["ball", "duck", "brick"])
def test_extent_estimate_finds_known_positions_and_mean_is_biased_up(cell, name):
    vs = _vision(cell, depth_noise_m=0.002)
    cloud = vs.capture(np.random.default_rng(0))
    det = vs.locate(cloud, threshold_for(name))
    assert det.found and det.n_points > 50
    assert np.linalg.norm(det.position - np.array(TRUE[name])) < 3e-3
    # the study's plain mean of surface points sits above the centre
    mean = estimate_position(det.points.points, table_z=0.0, method="mean")
    assert mean[2] - TRUE[name][2] > 0.008
    vs.close()


def test_locate_now_equals_capture_then_locate(cell):
    vs = _vision(cell, depth_noise_m=0.001)
    a = vs.locate(vs.capture(np.random.default_rng(5)), threshold_for("brick"))
    b = vs.locate_now(threshold_for("brick"), np.random.default_rng(5))
    assert a.n_points == b.n_points
    np.testing.assert_allclose(a.position, b.position, atol=1e-9)
    vs.close()


def test_drifted_extrinsics_move_the_estimate(cell):
    vs = _vision(cell)
    vs.drift(np.random.default_rng(3), translation_m=0.01, rotation_deg=0.0)
    det = vs.locate(vs.capture(), threshold_for("ball"))
    err = np.linalg.norm(det.position - np.array(TRUE["ball"]))
    assert 1e-3 < err < 0.02
    vs.close()


def test_perturb_extrinsics_has_the_requested_size():
    t = np.eye(4)
    d = perturb_extrinsics(t, np.random.default_rng(0), translation_m=0.005, rotation_deg=1.0)
    assert np.linalg.norm(d[:3, 3]) == pytest.approx(0.005)
    angle = np.degrees(np.arccos((np.trace(d[:3, :3]) - 1) / 2))
    assert angle == pytest.approx(1.0)


def test_outlier_removal_and_voxel_downsample():
    rng = np.random.default_rng(0)
    pts = np.vstack([rng.normal(0, 0.005, (200, 3)), [[0.3, 0.3, 0.3]]]).astype(np.float32)
    cloud = PointCloud(pts, np.zeros((201, 3), np.uint8))
    kept = remove_statistical_outliers(cloud, k=8, std_ratio=2.0)
    assert len(kept) < 201 and not np.any(np.all(kept.points == pts[-1], axis=1))
    grid = np.stack(np.meshgrid(np.arange(10), np.arange(10), [0], indexing="ij"), -1).reshape(-1, 3) * 0.01
    dense = PointCloud((grid + 0.0049).astype(np.float32), np.full((100, 3), 9, np.uint8))
    both = PointCloud(np.vstack([dense.points, dense.points + 0.001]), np.vstack([dense.colors] * 2))
    assert len(voxel_downsample(both, 0.01)) == 100


def test_thresholds_are_the_studys():
    assert STUDY_THRESHOLDS["ball"].describe() == "R > 60, G < 75, B < 20"
    assert STUDY_THRESHOLDS["ball"].mask([[200, 10, 5], [200, 10, 30]]).tolist() == [True, False]
    assert RGBThreshold().mask(np.zeros((2, 3))).all()
    with pytest.raises(InvalidInputError, match="Known objects"):
        threshold_for("cat")
    with pytest.raises(InvalidInputError, match="position method"):
        estimate_position(np.zeros((3, 3)), table_z=0.0, method="median")



def test_depth_of_the_image_centre_is_the_distance_to_the_target(cell):
    # Independent truth: c1 aims at the table centre, sqrt(2 * 0.95^2 + 1.03^2) m away.
    from lfd.perception.pointcloud import FastRenderer

    r = FastRenderer(cell, 160, 120)
    d = r.depth("c1")
    r.close()
    assert float(d[59:61, 79:81].mean()) == pytest.approx(np.sqrt(2 * 0.95**2 + 1.03**2), abs=1e-3)
