"""UR-10 push cell scene helpers: surfaces, pushable region, object checks, colours as rendered."""

import mujoco
import numpy as np
import pytest

from lfd.errors import InvalidInputError
from lfd.sim.cell import Cell
from lfd.sim.ur10_scene import (
    OBJECTS,
    PARKING,
    SURFACES,
    ensure_reachable,
    in_pushable_region,
    object_in_reach,
    object_on_table,
    object_upright,
    park_objects,
    random_object_position,
    reset_object,
    set_table_surface,
    table_surface,
)


@pytest.fixture(scope="module")
def cell() -> Cell:
    """The cell with every object: the study's three and the two new ones."""
    from lfd.sim.ur10_scene import load_push_cell

    return load_push_cell("can")


def test_default_halves_and_switch(cell: Cell) -> None:
    cell.reset()
    assert table_surface(cell) == ("wood", "rubber")
    set_table_surface(cell, "rubber")
    assert table_surface(cell) == ("rubber", "rubber")
    g = cell.geom_id("table_half_a")
    assert np.allclose(cell.model.geom_friction[g], SURFACES["rubber"].friction)
    set_table_surface(cell, "wood")
    assert table_surface(cell) == ("wood", "wood")
    with pytest.raises(InvalidInputError, match="Available surfaces"):
        set_table_surface(cell, "glass")
    # the objects' own friction is below both surfaces, so the surface decides (MuJoCo takes the max); only the
    # new slab's grippy base (0.75) is above the wood's, so on wood the slab decides
    for name in OBJECTS:
        for gid in cell.body_geoms([name]):
            if name == "slab":
                assert SURFACES["wood"].friction[0] < cell.model.geom_friction[gid][0] < SURFACES["rubber"].friction[0]
            else:
                assert cell.model.geom_friction[gid][0] < SURFACES["wood"].friction[0]


def test_random_positions_in_region() -> None:
    rng = np.random.default_rng(0)
    for _ in range(200):
        p = random_object_position(rng, "brick")
        assert in_pushable_region(p[:2], margin=0.1)
    assert not in_pushable_region([0.0, 0.06])  # under the arm
    assert not in_pushable_region([0.65, 0.0])
    with pytest.raises(InvalidInputError, match="Available objects"):
        random_object_position(rng, "cup")


def test_object_checks_and_reset(cell: Cell) -> None:
    cell.reset()
    rng = np.random.default_rng(1)
    for name in OBJECTS:
        assert object_on_table(cell, name) and object_upright(cell, name)
    cell.set_object_pose("duck", [1.3, 0.0, 0.0])  # beyond the wall
    assert not object_on_table(cell, "duck")
    assert ensure_reachable(cell, "duck", rng)
    assert object_in_reach(cell, "duck")
    cell.set_object_pose("brick", [0.3, 0.3, 0.03], quat=[0.7071, 0.7071, 0, 0])  # on its side
    assert not object_upright(cell, "brick")
    assert ensure_reachable(cell, "brick", rng)
    assert not ensure_reachable(cell, "brick", rng)
    p = reset_object(cell, "ball", rng)
    assert np.allclose(cell.body_pose("ball").position, p)
    park_objects(cell, keep="ball")
    for name in ("duck", "brick"):
        assert object_on_table(cell, name) and not in_pushable_region(cell.body_pose(name).position[:2])
    cell.step(250)  # parked and reset objects rest where they were put
    assert np.linalg.norm(cell.body_pose("ball").position - p) < 1e-3


def _render_with_segmentation(cell: Cell, camera: str) -> tuple[np.ndarray, np.ndarray]:
    rgb = cell.render_rgb(camera, 320, 240)
    r = cell._renderer(320, 240)
    r.enable_segmentation_rendering()
    r.update_scene(cell.data, camera=camera)
    seg = r.render()[:, :, :2].copy()
    r.disable_segmentation_rendering()
    return rgb, seg


def test_colours_pass_filters(cell: Cell) -> None:
    """In every depth camera, most visible pixels of each object pass its RGB filter and no cell
    surface pixel (table, walls, frame, arm) away from the objects' edges passes any filter. The two new objects
    are moved from their parking spots into view first."""
    cell.reset()
    for name, xy in (("can", (0.0, -0.3)), ("slab", (-0.3, 0.3))):
        cell.set_object_pose(name, [*xy, OBJECTS[name].rest_z], 0.4)
    for cam in ("depth_cam_1", "depth_cam_3"):
        rgb, seg = _render_with_segmentation(cell, cam)
        geom_ids, obj_type = seg[:, :, 0], seg[:, :, 1]
        body = np.full(geom_ids.shape, -1)
        is_geom = obj_type == int(mujoco.mjtObj.mjOBJ_GEOM)
        body[is_geom] = cell.model.geom_bodyid[geom_ids[is_geom]]
        any_object = np.zeros(body.shape, dtype=bool)
        for name, obj in OBJECTS.items():
            mask = body == cell.body_id(name)
            any_object |= mask
            assert mask.sum() > 20, (cam, name)
            assert obj.rgb_filter.mask(rgb[mask]).mean() > 0.6, (cam, name)
        # grow the object masks by 2 px: anti-aliased edges mix colours
        grown = any_object.copy()
        for dy in (-2, -1, 0, 1, 2):
            for dx in (-2, -1, 0, 1, 2):
                grown |= np.roll(np.roll(any_object, dy, axis=0), dx, axis=1)
        background = rgb[~grown]
        for name, obj in OBJECTS.items():
            assert obj.rgb_filter.mask(background).sum() == 0, (cam, name)


def test_the_new_objects_join_the_cell_only_when_chosen_and_leave_the_study_scene_as_it_is() -> None:
    from lfd.sim.ur10_scene import STUDY_OBJECTS, load_push_cell

    study = load_push_cell("duck")
    assert study.model.nq == Cell.load("ur10").model.nq and "can" not in study.object_names
    cell = load_push_cell("can")
    assert {"can", "slab", *STUDY_OBJECTS} <= set(cell.object_names)
    assert cell.model.nq == study.model.nq + 14  # two free bodies
    cell.reset()
    for name in ("can", "slab"):  # the home keyframe parks them at rest
        np.testing.assert_allclose(cell.body_pose(name).position[:2], PARKING[name], atol=1e-6)
    np.testing.assert_allclose(cell.data.qpos[:study.model.nq], study.data.qpos)  # the arm and the study's objects
    cell.step(200)
    for name in ("can", "slab"):
        assert np.linalg.norm(cell.body_pose(name).position[:2] - PARKING[name]) < 1e-4


def test_adding_the_new_objects_writes_no_mujoco_log(tmp_path, monkeypatch) -> None:
    """MuJoCo warns about attaching bodies without a prefix; the warning must not become a MUJOCO_LOG.TXT in the
    user's working folder, and MuJoCo's own warning handler is restored afterwards."""
    import mujoco

    from lfd.sim.ur10_scene import load_push_cell

    monkeypatch.chdir(tmp_path)
    before = mujoco.get_mju_user_warning()
    assert "slab" in load_push_cell("slab").object_names
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert mujoco.get_mju_user_warning() is before
