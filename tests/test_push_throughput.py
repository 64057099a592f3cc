"""The collection speed-ups checked against independent truth: the one-pass RGB-D renderer against
mujoco.Renderer, world rays against explicit back-projection, the bincount voxel filter against a
per-voxel loop, the batched closed-form UR-10 IK against forward kinematics (every branch), the
closed-form push planner against the iterative one, and the early stillness check."""

import mujoco
import numpy as np
import pytest

import lfd  # noqa: F401  (MUJOCO_GL before MuJoCo renders)
from lfd.perception.pointcloud import PointCloud, render_cloud, voxel_downsample
from lfd.robots.ur10 import (
    BRANCHES,
    ur10_analytic_ik,
    ur10_analytic_ik_batch,
    ur10_dh_fk,
    ur10_dh_fk_batch,
)
from lfd.sim.camera import RGBDRenderer
from lfd.sim.cell import Cell
from lfd.sim.transforms import transform_points

SCENE = """
<mujoco>
  <visual><global offwidth="320" offheight="240"/><quality offsamples="{samples}"/></visual>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom type="box" size="1 1 0.02" pos="0 0 -0.02" rgba="0.5 0.5 0.5 1"/>
    <body name="box" pos="0.1 0.05 0.05"><freejoint/>
      <geom type="box" size="0.05 0.04 0.05" rgba="0.9 0.8 0.1 1"/></body>
    <body name="centre"/>
    <camera name="c" pos="0.9 0.8 1.0" mode="targetbody" target="centre" fovy="55"/>
  </worldbody>
</mujoco>
"""


@pytest.mark.parametrize("samples", [0, 4])
def test_rgbd_renderer_matches_mujoco_renderer(samples):
    cell = Cell.from_xml_string(SCENE.format(samples=samples))
    cam = cell.camera_id("c")
    ref = mujoco.Renderer(cell.model, 120, 160)
    ref.update_scene(cell.data, camera="c")
    ref.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
    ref.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
    rgb_ref = ref.render().copy()
    ref.enable_depth_rendering()
    ref.update_scene(cell.data, camera="c")
    depth_ref = ref.render().copy()
    ref.close()
    r = RGBDRenderer(cell.model, 160, 120)
    assert r.single_pass == (samples == 0)
    rgb, depth = r.render(cell.data, cam)
    assert np.array_equal(rgb, rgb_ref)
    seen = depth_ref < 4.0  # the background differs (skybox vs cleared depth); clouds drop it
    assert seen.mean() > 0.5
    assert np.array_equal(depth[seen], depth_ref[seen])
    assert np.all(depth[~seen] > 4.0)
    # an unchanged state is not rendered again; a moved object is
    n = r.renders
    assert r.render(cell.data, cam)[0] is rgb and r.render(cell.data, cam, depth=False)[0] is rgb
    assert r.renders == n
    cell.set_object_pose("box", [0.3, 0.0, 0.05])
    rgb2, _ = r.render(cell.data, cam)
    assert r.renders > n and not np.array_equal(rgb2, rgb)
    cell.model.geom_rgba[0] = [0.2, 0.6, 0.2, 1.0]  # a recoloured table at the same state
    rgb3, _ = r.render(cell.data, cam)
    assert not np.array_equal(rgb3, rgb2)
    r.close()
    cell.close()


def test_render_cloud_equals_explicit_backprojection_and_passthrough():
    from lfd.perception.pointcloud import FastRenderer, passthrough

    cell = Cell.from_xml_string(SCENE.format(samples=0))
    fr = FastRenderer(cell, 160, 120)
    rgb, depth = fr.rgbd("c")
    # independent: pinhole back-projection in the camera frame, then cam2world
    k = cell.camera_intrinsics("c", 160, 120)
    valid = depth < 4.0
    v, u = np.nonzero(valid)
    z = depth[v, u].astype(np.float64)
    pts_cam = np.stack([(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z], axis=1)
    expect = transform_points(cell.camera_pose("c"), pts_cam)
    cloud = render_cloud(cell, "c", 160, 120, renderer=fr)
    np.testing.assert_allclose(cloud.points, expect, atol=1e-6)
    assert np.array_equal(cloud.colors, rgb[v, u])
    lo, hi = np.array([-0.5, -0.5, 0.01]), np.array([0.5, 0.5, 0.2])
    boxed = render_cloud(cell, "c", 160, 120, renderer=fr, box=(lo, hi))
    ref = passthrough(cloud, lo, hi)
    assert len(boxed) == len(ref) > 50
    np.testing.assert_array_equal(boxed.points, ref.points)
    fr.close()
    cell.close()


def test_voxel_filter_means_per_voxel():
    rng = np.random.default_rng(3)
    pts = rng.uniform(-0.3, 0.3, (4000, 3)).astype(np.float32)
    cols = rng.integers(0, 256, (4000, 3)).astype(np.uint8)
    out = voxel_downsample(PointCloud(pts, cols), 0.05)
    # independent truth: group by voxel with a dict
    groups: dict[tuple[int, ...], list[int]] = {}
    for i, c in enumerate(np.floor(pts / 0.05).astype(int)):
        groups.setdefault(tuple(c), []).append(i)
    assert len(out) == len(groups)
    for p, c in zip(out.points, out.colors, strict=True):
        idx = groups[tuple(np.floor(p / 0.05).astype(int))]  # a voxel's mean lies inside it
        np.testing.assert_allclose(p, pts[idx].astype(np.float64).mean(axis=0), atol=1e-6)
        assert np.array_equal(c, np.round(cols[idx].mean(axis=0)))


def test_batched_closed_form_ik_round_trip_every_branch():
    rng = np.random.default_rng(11)
    q = rng.uniform(-np.pi, np.pi, (300, 6))
    poses = ur10_dh_fk_batch(q)
    np.testing.assert_allclose(poses[7], ur10_dh_fk(q[7]), atol=1e-12)
    sols, valid = ur10_analytic_ik_batch(poses)
    assert valid.sum(axis=1).min() >= 2
    # every valid branch reproduces the pose (independent FK), and the original joints are among them
    back = ur10_dh_fk_batch(sols[valid])
    np.testing.assert_allclose(back, np.repeat(poses[:, None], 8, axis=1)[valid], atol=1e-9)
    dist = np.abs((sols - q[:, None, :] + np.pi) % (2 * np.pi) - np.pi).max(axis=2)
    assert np.all(np.nanmin(dist, axis=1) < 1e-7)
    # same solutions and branch labels as the one-pose solver
    for i in range(0, 300, 15):
        one = ur10_analytic_ik(poses[i])
        assert len(one) == valid[i].sum()
        for s in one:
            k = BRANCHES.index((s.shoulder, s.wrist, s.elbow))
            assert np.abs((sols[i, k] - s.q + np.pi) % (2 * np.pi) - np.pi).max() < 1e-9
    # out of reach: no branch
    far = poses[:1].copy()
    far[0, :3, 3] = [3.0, 0.0, 0.0]
    assert not ur10_analytic_ik_batch(far)[1].any()


@pytest.fixture(scope="module")
def ctx():
    from lfd.tasks.ur10.cell import PushCell, PushCellConfig

    c = PushCell(PushCellConfig(object="brick", surface="wood"))
    yield c
    c.close()


def test_world_closed_form_matches_mujoco_fk(ctx):
    from lfd.tasks.ur10.push_closed_form import closed_form_for

    cf = closed_form_for(ctx.ik)
    assert cf is not None and closed_form_for(ctx.ik) is cf
    rng = np.random.default_rng(5)
    for q in rng.uniform(-np.pi, np.pi, (10, 6)):
        pos, rot = ctx.ik.fk(q)
        t = cf.fk_batch(q[None])[0]
        np.testing.assert_allclose(t[:3, 3], pos, atol=1e-9)
        np.testing.assert_allclose(t[:3, :3], rot, atol=1e-9)
        sols, valid = cf.ik_batch(pos[None], rot)
        for s in sols[0][valid[0]]:  # every branch lands on the tool pose, by MuJoCo's FK
            p2, r2 = ctx.ik.fk(s)
            np.testing.assert_allclose(p2, pos, atol=1e-8)
            np.testing.assert_allclose(r2, rot, atol=1e-8)


def test_closed_form_push_plans_agree_with_iterative(ctx):
    from lfd.tasks.ur10.push_primitive import PushCommand, plan_push

    rng = np.random.default_rng(2)
    same = 0
    n = 12
    for _ in range(n):
        xy = ctx.scene.random_object_position(rng, "brick")[:2]
        cmd = PushCommand(np.array([xy[0], xy[1], ctx.catalogue.push_z]), float(rng.uniform(-np.pi, np.pi)), 0.1,
                          speed=0.25)
        seeds = ctx.push_seeds(cmd.start)
        a = plan_push(ctx.arm, ctx.ik, cmd, q_start=ctx.home, seeds=seeds, method="closed_form")
        b = plan_push(ctx.arm, ctx.ik, cmd, q_start=ctx.home, seeds=seeds, method="iterative")
        same += a.reason == b.reason
        if a.success:
            assert a.descent is not None and a.push is not None and a.retreat is not None
            for line in (a.push, a.retreat):
                # every waypoint is on the straight line (MuJoCo FK) and at the push orientation
                for q, p in zip(line.q_path[::10], line.positions[::10], strict=True):
                    pos, rot = ctx.ik.fk(q)
                    assert np.linalg.norm(pos - p) <= ctx.ik.position_tol
                    assert np.degrees(np.arccos(np.clip((np.trace(rot.T @ cmd.rotation) - 1) / 2, -1, 1))) < 0.2
            for q in a.descent.q_path[::10]:  # straight down onto the pre-push point
                pos, _ = ctx.ik.fk(q)
                assert np.linalg.norm(pos[:2] - cmd.start[:2]) <= ctx.ik.position_tol
            for line in (a.descent, a.push, a.retreat):
                assert np.all(np.abs(np.diff(line.q_path, axis=0)) <= ctx.arm.max_velocity * 0.015 + 1e-9)
    assert same >= n - 2  # the iterative solver fails now and then where a solution exists


def test_still_from_the_last_tracking_samples():
    from lfd.tasks.ur10.cycle import CycleSettings, _still

    s = CycleSettings()
    at_rest = [np.array([0.1, 0.2]), np.array([0.101, 0.2]), np.array([0.1, 0.201])]
    assert _still(at_rest, s)
    assert not _still(at_rest[:2], s)
    assert not _still([np.array([0.1, 0.2]), np.array([0.11, 0.2]), np.array([0.12, 0.2])], s)


def test_end_only_record_gives_the_full_records_labels_and_poses(ctx, tmp_path):
    """``record="end"`` defers the push's tracking renders and skips images, joints and scene clouds:
    the same trial (same seed, same start) must end with the same labels, poses and vision errors."""
    from lfd.tasks.ur10.collection import CollectionConfig, run_trial

    cfg = {"object": "brick", "surface": "wood", "n": 1, "out": str(tmp_path / "x.h5"), "seed": 7}
    full = run_trial(ctx, CollectionConfig(**cfg).validate(), 0, None)
    end = run_trial(ctx, CollectionConfig(**cfg, record="end").validate(), 0, None)
    assert full.attrs["executed"]  # a push that ran, tracked by vision before the wait
    for key, value in full.attrs.items():
        if key in ("wall_s", "vision_err_median_mm"):  # the tracking's error is not recorded in "end"
            continue
        assert np.array_equal(np.asarray(end.attrs[key]), np.asarray(value)), key
    for key in ("object_start/points", "object_end/points"):
        assert np.array_equal(end.arrays[key], full.arrays[key])
    assert len(full.arrays["vision_pos"]) > 3 and len(full.arrays["joints/q"]) > 100
    for key in ("vision_pos", "joints/q", "cloud_start/points", "cloud_end/points"):
        assert len(end.arrays[key]) == 0, key
    assert all(len(frames) == 0 for _, frames in end.images.values())
    assert np.isnan(end.attrs["vision_err_median_mm"])
