"""recognize_at: the wrist camera goes above a table point (tool down, view height), grabs an image the
size of the model's and classifies it, under the ground-truth fence; unreachable points give a reason."""

from __future__ import annotations

import numpy as np
import pytest

from lfd.perception.recognition import UNKNOWN_NAME
from lfd.robots.katana import tool_yaw
from lfd.tasks.katana.images import collect_images, plan_image_collection
from lfd.tasks.katana.recognition import VIEW_HEIGHT, BlockView, load_recognition, recognize_at
from lfd.tasks.katana.setup import KATANA_BLOCKS, katana_cell

OBJECTS = ("block_cube", "block_brick", "block_cylinder")


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    """A small model trained as ``lfd train-pca`` trains (its defaults), on cross and table shots."""
    from lfd.io.image_sets import load_image_set
    from lfd.tasks.katana.pca_training import train_on_image_set

    folder = tmp_path_factory.mktemp("rec")
    setup = katana_cell(with_unknown_block=False)
    plan = plan_image_collection(setup.cell.model, OBJECTS, images_per_object=3, table_images_per_object=4,
                                 test_per_object=0, unknown_objects=(), empty_images=0, seed=0, width=160,
                                 height=120, jitter_train=True, cell=setup.cell)
    collect_images(plan, folder / "set.h5", cell=setup.cell)
    train_on_image_set(load_image_set(folder / "set.h5")).save(folder / "pca")
    return load_recognition(folder / "pca")


def test_view_above_point_under_fence(model):
    from lfd.sim.katana_scene import capture_cross_position

    setup = katana_cell()
    cross = capture_cross_position(setup.cell)
    setup.cell.set_object_pose("block_brick", cross + np.array([0.0, 0.0, 0.015]), 0.3)
    with setup.cell.ground_truth_fence():
        view = recognize_at(setup.cell, setup.arm, setup.ik, model, cross[:2], clear_height=0.2)
    assert isinstance(view, BlockView) and view.ok and view.reason == ""
    assert view.image is not None and view.image.shape == (120, 160, 3)
    p, r = setup.arm.tool_pose()
    assert np.linalg.norm(p - [cross[0], cross[1], VIEW_HEIGHT]) < 2e-3
    assert r[2, 0] < -0.99  # approach axis (+x) straight down
    assert abs(np.cos(tool_yaw(r) - view.tool_yaw)) > 0.99
    assert view.label == "block_brick" and view.known


def test_blocks_recognised_where_they_lie_among_the_others(model):
    """A random layout of the trained blocks plus two untrained ones nearby: each trained block is
    named from above its (noisy) position, an untrained one is rejected, all under the fence."""
    from lfd.sim.katana_scene import apply_layout, random_block_layout

    setup = katana_cell()
    names = [*OBJECTS, "block_prism", "block_small_cube"]
    layout = random_block_layout(np.random.default_rng(5), setup.cell, names)
    apply_layout(setup.cell, layout)
    rng = np.random.default_rng(1)
    with setup.cell.ground_truth_fence():
        got = {n: recognize_at(setup.cell, setup.arm, setup.ik, model, p[:2] + rng.normal(0, 0.002, 2)).label
               for n, (p, _) in layout.items()}
    assert {n: got[n] for n in OBJECTS} == {n: n for n in OBJECTS}
    assert got["block_prism"] == UNKNOWN_NAME and got["block_small_cube"] == UNKNOWN_NAME


def test_cli_defaults_are_the_library_defaults():
    import typer.main

    from lfd.cli import app
    from lfd.tasks.katana.pca_training import TrainSettings

    root = typer.main.get_command(app)
    params = {p.name: p.default for p in root.get_command(None, "train-pca").params}  # type: ignore[union-attr]
    d = TrainSettings()
    assert (params["channels"], params["reject_factor"], params["per_class"], params["energy"]) == \
        (d.prep.channels, d.reject_factor, d.per_class, d.energy)


def test_unreachable_point_gives_reason_and_no_image(model):
    setup = katana_cell()
    view = recognize_at(setup.cell, setup.arm, setup.ik, model, np.array([5.0, 5.0]))
    assert not view.ok and view.image is None and view.label == UNKNOWN_NAME
    assert "reach" in view.reason


def test_block_list_defined_once():
    from lfd.sim.katana_scene import BLOCKS

    assert tuple(BLOCKS) == KATANA_BLOCKS
