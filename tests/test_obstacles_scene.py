"""Obstacles in the push cell: seeded layouts inside the documented ranges, redrawn (and logged) when they leave
the object no room, added to the scene only when asked; the cameras find them within a stated tolerance; a goal
inside one is refused before anything moves."""

import logging

import numpy as np
import pytest

from lfd.errors import UnreachableError
from lfd.learn.push_baselines import MeanTravelBaseline
from lfd.plan.obstacle_clearance import footprint_distance, segment_clearance
from lfd.sim import obstacles as ob
from lfd.sim import ur10_scene
from lfd.sim.cell import Cell

START, GOAL = (0.35, -0.35), (-0.35, -0.35)


def test_layouts_are_seeded_inside_the_ranges_and_apart():
    a = ob.draw_layout(3, 4, 0.057, [START, GOAL], crossing=True)
    assert a == ob.draw_layout(3, 4, 0.057, [START, GOAL], crossing=True)
    assert a != ob.draw_layout(4, 4, 0.057, [START, GOAL], crossing=True)
    assert len(a.boxes) == 4
    for b in a.boxes:
        assert all(ob.HALF_SIDE_RANGE[0] <= h <= ob.HALF_SIDE_RANGE[1] for h in b.half)
        assert ob.HEIGHT_RANGE[0] <= b.height <= ob.HEIGHT_RANGE[1]
        assert np.hypot(*b.centre) <= ob.CENTRE_RADIUS
        others = [o.footprint() for o in a.boxes if o is not b]
        assert footprint_distance(b.footprint().corners(), others).min() >= ob.MIN_GAP - 1e-9
    # the first box crosses the straight line; start and goal keep the object's radius + 2 cm
    assert segment_clearance([START], [GOAL], [a.boxes[0].footprint()])[0] == 0.0
    assert footprint_distance([START, GOAL], a.footprints()).min() >= 0.057 + 0.02


def test_a_layout_without_room_is_redrawn_and_the_redraw_logged(caplog):
    with caplog.at_level(logging.INFO, logger="lfd.sim.obstacles"):
        lay = ob.draw_layout(30, 4, 0.057, [START, GOAL], crossing=True)
    assert len(lay.redraws) == 1 and "from an obstacle" in lay.redraws[0]
    assert "redrawn" in caplog.text
    assert ob.layout_room_reason(lay.boxes, 0.057, [START, GOAL]) == ""
    wall = ob.ObstacleBox("w", (0.0, -0.3), (0.02, 0.07), 0.05, 0.0)
    across = ob.ObstacleBox("v", (0.0, 0.0), (0.02, 0.6), 0.05, 0.0)  # cuts the table in two
    assert "no free table joins" in ob.layout_room_reason([across], 0.057, [(0.3, -0.35), (-0.3, -0.35)])
    assert ob.layout_room_reason([wall], 0.057, [(0.3, -0.35), (-0.3, -0.35)]) == ""  # around it
    assert "from an obstacle" in ob.layout_room_reason([wall], 0.057, [(0.0, -0.3)])


def test_obstacles_join_the_scene_only_when_asked():
    plain = ur10_scene.load_push_cell("ball")
    study = Cell.load("ur10")
    assert plain.model.ngeom == study.model.ngeom
    lay = ob.draw_layout(3, 2, 0.035, [START, GOAL])
    cell = ur10_scene.load_push_cell("ball", lay.boxes)
    assert cell.model.ngeom == study.model.ngeom + 2
    g = cell.geom_id("obstacle_1")
    np.testing.assert_allclose(cell.model.geom_size[g], [*lay.boxes[1].half, lay.boxes[1].height / 2])
    for c in (plain, study, cell):
        c.close()


@pytest.fixture(scope="module")
def duck_cell():
    from lfd.tasks.ur10.push_to import make_push_cell
    from lfd.tasks.ur10.push_to_config import PushToConfig

    lay = ob.draw_layout(5, 4, 0.057, [START, GOAL], crossing=True)
    ctx = make_push_cell(PushToConfig("duck", "wood", GOAL, seed=5), lay)
    yield ctx, lay
    ctx.close()


def _match(sensed, box):
    """Centre offset [m], largest half-side error [m], yaw error [rad] of the sensed footprint nearest ``box``."""
    f = min(sensed, key=lambda s: np.hypot(s.centre[0] - box.centre[0], s.centre[1] - box.centre[1]))
    dc = float(np.hypot(f.centre[0] - box.centre[0], f.centre[1] - box.centre[1]))
    best = np.inf, np.inf
    for turn in (0, 1):  # a rectangle turned by 90 deg is itself with its sides swapped
        half = f.half[::-1] if turn else f.half
        dyaw = (f.yaw + turn * np.pi / 2 - box.yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4
        dh = float(np.max(np.abs(np.subtract(half, box.half))))
        if abs(dyaw) < np.pi / 8 and dh < best[0]:
            best = dh, abs(float(dyaw))
    return dc, best[0], best[1]


def test_the_cameras_find_every_box_within_tolerance(duck_cell):
    from lfd.tasks.ur10.push_obstacles import REACH_OF_PUSHES, sense_obstacles
    from lfd.tasks.ur10.push_to import place_start
    from lfd.tasks.ur10.push_to_config import PushToConfig

    ctx, lay = duck_cell
    place_start(ctx, PushToConfig("duck", "wood", GOAL, start=START, start_yaw=0.3), np.random.default_rng(0))
    rng = np.random.default_rng(1)
    with ctx.cell.ground_truth_fence():
        det = ctx.vision.locate_now(ctx.threshold, rng)
        sensed = sense_obstacles(ctx, det, rng)
    assert len(sensed) == len(lay.boxes)  # the walls, pillars and parked objects are beyond every push
    for box in lay.boxes:
        dc, dh, dyaw = _match(sensed, box)
        # stated tolerance: centre within 1 cm, each half side within 5 mm, yaw within 3 deg
        assert dc < 0.01 and dh < 0.005 and dyaw < np.deg2rad(3.0), (box, dc, dh, dyaw)
    assert all(np.hypot(*f.centre) <= REACH_OF_PUSHES for f in sensed)
    # the duck itself is no obstacle
    assert footprint_distance(det.position[None, :2], sensed)[0] > ctx.catalogue.radius


def test_a_goal_inside_an_obstacle_is_refused_before_anything_moves(duck_cell):
    from lfd.tasks.ur10.push_to import place_start, run_push_to
    from lfd.tasks.ur10.push_to_config import PushToConfig

    ctx, lay = duck_cell
    inside = lay.boxes[1].centre
    config = PushToConfig("duck", "wood", inside, start=START, start_yaw=0.0, obstacles=4).validate()
    place_start(ctx, config, np.random.default_rng(0))
    q0 = ctx.arm.q.copy()
    p0 = ctx.true_centre()[0]
    with pytest.raises(UnreachableError, match="refused before moving: the goal is inside the obstacle"):
        run_push_to(ctx, MeanTravelBaseline(0.1), config, np.random.default_rng(0))
    np.testing.assert_allclose(ctx.arm.q, q0, atol=1e-9)
    np.testing.assert_allclose(ctx.true_centre()[0], p0, atol=1e-9)


def test_bad_obstacle_counts_are_refused_by_the_commands():
    from typer.testing import CliRunner

    from lfd.cli import app

    res = CliRunner().invoke(app, ["push-to", "0.3", "-0.3", "--object", "ball", "--surface", "wood", "--obstacles",
                                   "7"])
    assert res.exit_code == 2 and "obstacles: expected an integer 0 to 6, got 7" in res.output
    res = CliRunner().invoke(app, ["scene", "katana", "--obstacles", "2"])
    assert res.exit_code == 2 and "expected cell ur10" in res.output
