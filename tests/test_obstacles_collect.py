"""Obstacles in ``collect pushes`` and the Gymnasium env: one layout definition for collect, push-to, the env and
``lfd scene``; the table survey against the true boxes; a trial's record round-trips through the dataset file;
decisions never read the true boxes (a falsified copy of them changes nothing a trial decides); a dataset with
obstacles is refused where it cannot be used; the env observes the sensed boxes."""

import dataclasses
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from lfd.cli import app
from lfd.envs import UR10PushEnv
from lfd.errors import DataFileError, InvalidInputError
from lfd.io.push_dataset import PushDataset, stack_pushes
from lfd.plan.obstacle_clearance import Footprint, footprint_distance
from lfd.sim import ur10_scene
from lfd.sim.obstacles import ObstacleLayout, draw_layout
from lfd.tasks.ur10.cell import PushCell
from lfd.tasks.ur10.collection import CollectionConfig, check_resume_options, run_trial
from lfd.tasks.ur10.collection.campaign import dataset_header
from lfd.tasks.ur10.collection.obstacles import TrialObstacles
from lfd.tasks.ur10.push_obstacles import push_to_layout
from lfd.tasks.ur10.push_to_config import PushToConfig

SEED = 1
N = 3


def _config(tmp_path, **kw):
    base = dict(object="brick", surface="wood", n=1, out=str(tmp_path / "pushes.h5"), seed=SEED, record="end",
                obstacles=N)
    return CollectionConfig(**(base | kw)).validate()


# ------------------------------------------------------------------ no cell needed
def test_one_layout_for_collect_push_to_env_and_scene(tmp_path):
    collect = _config(tmp_path).layout()
    push_to = push_to_layout(PushToConfig("brick", "wood", goal=(0.3, -0.3), start=(0.3, 0.3), seed=SEED,
                                          obstacles=N))
    env = UR10PushEnv("brick", "wood", obstacles=N, obstacle_seed=SEED).layout
    scene = draw_layout(SEED, N, max(o.radius for o in ur10_scene.OBJECTS.values()))
    assert push_to is not None and env is not None and not push_to.redraws
    assert len(collect.boxes) == N
    assert collect.boxes == push_to.boxes == env.boxes == scene.boxes
    assert _config(tmp_path).cell_config().obstacles == collect.boxes
    other = _config(tmp_path, seed=SEED + 1).layout()
    assert other.boxes != collect.boxes
    assert _config(tmp_path, obstacles=0).layout() is None
    assert _config(tmp_path, obstacles=0).cell_config().obstacles == ()
    # a push-to start without room redraws push-to's layout (and says so); the others keep the seed's first draw
    redrawn = push_to_layout(PushToConfig("brick", "wood", goal=(0.3, -0.3), start=(-0.3, -0.2), seed=SEED,
                                          obstacles=N))
    assert redrawn is not None and redrawn.redraws and redrawn.boxes != collect.boxes


def test_bad_obstacle_counts_are_refused(tmp_path):
    with pytest.raises(InvalidInputError, match="obstacles: expected an integer 0 to 6, got 7"):
        _config(tmp_path, obstacles=7)
    with pytest.raises(InvalidInputError, match="obstacles"):
        UR10PushEnv(obstacles=-1)
    with pytest.raises(InvalidInputError, match="expected obstacles >= 1"):
        _config(tmp_path, obstacles=0, directions="obstacles")
    r = CliRunner().invoke(app, ["collect", "pushes", "--object", "brick", "--surface", "wood", "--obstacles", "9",
                                 "--out", str(tmp_path / "x.h5")])
    assert r.exit_code != 0 and "--obstacles" in r.output and not (tmp_path / "x.h5").exists()


def _fake_trial(i):
    return {"executed": True, "skipped": False, "toppled": False, "stuck": False, "theta": 0.0, "distance": 0.1,
            "start_pos_vision": [0.1 * i, 0.0, 0.02], "end_pos_vision": [0.1 * i + 0.08, 0.0, 0.02],
            "start_pos_true": [0.1 * i, 0.0, 0.02], "end_pos_true": [0.1 * i + 0.08, 0.0, 0.02]}


def test_a_dataset_with_obstacles_is_refused_by_training(tmp_path):
    from lfd.io.push_dataset import TrialRecord

    cfg = _config(tmp_path)
    ds = PushDataset.open(cfg.out, create=dataset_header(cfg))
    for i in range(3):
        ds.write_trial(TrialRecord(i, _fake_trial(i)))
    with pytest.raises(DataFileError, match="collected with 3 obstacles on the table"):
        stack_pushes(cfg.out)
    assert len(stack_pushes(cfg.out, allow_obstacles=True)) == 3
    r = CliRunner().invoke(app, ["train-push", cfg.out, "--out", str(tmp_path / "model")])
    assert r.exit_code != 0 and "collected with 3 obstacles" in r.output and "without --obstacles" in r.output
    # resuming it without obstacles (or with another number) mixes two designs: refused
    for n in (0, 2):
        with pytest.raises(DataFileError, match="obstacles=3"):
            check_resume_options(PushDataset.open(cfg.out), _config(tmp_path, obstacles=n))
    check_resume_options(PushDataset.open(cfg.out), cfg)


# ------------------------------------------------------------------ with the cell (one trial, recorded once)
@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    cfg = _config(tmp_path_factory.mktemp("obstacles"))
    ctx = PushCell(cfg.cell_config())
    survey = TrialObstacles.survey(ctx, cfg.seed)
    rec = run_trial(ctx, cfg, 0, None, survey)
    yield ctx, cfg, survey, rec
    ctx.close()


def test_the_survey_finds_the_true_boxes_and_nothing_else(recorded):
    _, cfg, survey, _ = recorded
    fps = survey.footprints
    assert len(fps) == N
    for box in cfg.layout().boxes:
        f = min(fps, key=lambda g: np.hypot(g.centre[0] - box.centre[0], g.centre[1] - box.centre[1]))
        assert np.hypot(f.centre[0] - box.centre[0], f.centre[1] - box.centre[1]) < 0.01
        # the half sides up to the box's symmetry (a quarter turn swaps them)
        assert min(np.abs(np.subtract(f.half, box.half)).max(), np.abs(np.subtract(f.half[::-1], box.half)).max()) \
            < 0.006


def test_a_trial_round_trips_through_the_dataset(recorded, tmp_path):
    ctx, cfg, survey, rec = recorded
    cfg = dataclasses.replace(cfg, out=str(tmp_path / "pushes.h5"))
    ds = PushDataset.open(cfg.out, create=dataset_header(cfg))
    ds.write_trial(rec)
    back = PushDataset.open(cfg.out)
    assert int(back.attrs["obstacles"]) == N
    assert ObstacleLayout.from_dict(back.attrs["obstacle_layout"]).boxes == cfg.layout().boxes
    a = back.trial_attrs()[0]
    sensed = tuple(Footprint.from_dict(d) for d in json.loads(a["obstacles_sensed"]))
    assert sensed == survey.footprints
    for key in ("against_obstacle", "against_obstacle_true", "obstacle_gap_vision_m", "obstacle_gap_true_m",
                "obstacle_contact_steps_true", "arm_obstacle_contact_steps_true", "theta", "skipped_attempts"):
        assert a[key] == (json.dumps(rec.attrs[key]) if isinstance(rec.attrs[key], list) else rec.attrs[key]), key
    assert a["against_obstacle_true"] == (a["obstacle_gap_true_m"] <= 0.005)
    assert a["arm_obstacle_contact_steps_true"] == 0
    # the start keeps the gripper's room from every box, by the true boxes too
    start = np.asarray(rec.attrs["start_pos_true"])[:2]
    true_fps = [b.footprint() for b in cfg.layout().boxes]
    assert footprint_distance(start[None], true_fps)[0] > survey.room - 0.01


def test_decisions_never_read_the_true_boxes(recorded):
    """The same trial with the cell's record of the true boxes moved 30 cm (the scene unchanged): everything it
    decides (the survey, the placement, the push and its labels by vision) is the same."""
    ctx, cfg, survey, rec = recorded
    true_config = ctx.config
    moved = tuple(dataclasses.replace(b, centre=(b.centre[0] + 0.3, b.centre[1] - 0.3)) for b in true_config.obstacles)
    ctx.config = dataclasses.replace(true_config, obstacles=moved)
    try:
        again = run_trial(ctx, cfg, 0, None)  # surveys again, under the falsified record
    finally:
        ctx.config = true_config
    for key in ("obstacles_sensed", "theta", "distance", "skipped_attempts", "push_x", "push_y", "executed",
                "start_pos_vision", "end_pos_vision", "against_obstacle", "obstacle_gap_vision_m", "success"):
        assert again.attrs[key] == rec.attrs[key], key


def test_env_observes_the_sensed_boxes(recorded):
    _, cfg, survey, _ = recorded
    env = UR10PushEnv("brick", "wood", obstacles=N, obstacle_seed=SEED, max_pushes=1)
    try:
        obs, info = env.reset(seed=4)
        assert env.observation_space.contains(obs)
        rows = obs["obstacles"]
        assert rows.shape == (N, 6) and np.all(rows[:, 5] == 1.0)
        # the collection's survey of the same seed: the same sensed boxes, not the true ones
        expected = np.array([[*f.centre, *f.half, f.yaw, 1.0] for f in survey.footprints])
        np.testing.assert_allclose(rows, expected)
        true = np.array([b.centre for b in cfg.layout().boxes])
        assert not np.any(np.all(np.isclose(rows[:, None, :2], true[None], atol=1e-9), axis=2))
        fps = [Footprint(tuple(r[:2]), tuple(r[2:4]), r[4]) for r in rows]
        assert footprint_distance(np.asarray(info["start_xy"])[None], fps)[0] >= survey.room
        assert footprint_distance(obs["desired_goal"][None], fps)[0] >= survey.settings.object_band
    finally:
        env.close()


# ------------------------------------------------------------------ pushes aimed at the boxes (no cell)
def _obstacles_with(box):
    from lfd.plan.obstacle_clearance import ClearanceSettings

    st = ClearanceSettings(object_radius=0.045, clearance=0.02, spread_k=0.0, tool_radius=0.05, tool_behind=0.08,
                           tool_clearance=0.015, approach_offset=0.10, end_room=0.085)
    return TrialObstacles((box,), st)


def test_an_aimed_push_drives_the_object_front_into_the_box_and_keeps_the_gripper_clear():
    from lfd.tasks.ur10.collection.obstacles import AIM_PRESS

    box = Footprint((0.30, 0.0), (0.05, 0.05), 0.0)  # its near face at x = 0.25
    obst = _obstacles_with(box)
    # a 6 cm long object (points 3 cm ahead of and behind its centre) at x = 0.05: face 20 cm ahead of the centre
    pts = np.array([[0.05 + dx, dy, 0.02] for dx in (-0.03, 0.0, 0.03) for dy in (-0.015, 0.015)])
    got = []
    for seed in range(20):
        aim = obst.aim(np.random.default_rng(seed), (0.05, 0.0), pts, (0.02, 0.20))
        if aim is None:
            continue
        theta, d = aim
        u = np.array([np.cos(theta), np.sin(theta)])
        # the line meets the face at 0.20 / cos(theta); the front (3 cm ahead) and the back (3 cm, closed first)
        face = 0.20 / np.cos(theta)
        along = (pts[:, :2] - [0.05, 0.0]) @ u
        assert d == pytest.approx(face - along.max() + along.min() + AIM_PRESS, abs=0.004)
        assert abs(theta) < np.arctan2(0.05, 0.20) + 1e-9  # toward a point of the box
        tool_end = np.array([0.05, 0.0]) + d * u
        assert footprint_distance(tool_end[None], [box])[0] >= 0.015  # the tool stops short of the box
        got.append(d)
    assert len(got) >= 10
    # a box out of reach, or nearer than the shortest push allows: no aimed push
    assert obst.aim(np.random.default_rng(0), (-0.40, 0.0), pts - [0.45, 0, 0], (0.02, 0.20)) is None
    near = _obstacles_with(Footprint((0.13, 0.0), (0.05, 0.05), 0.0))
    assert all(near.aim(np.random.default_rng(s), (0.05, 0.0), pts, (0.02, 0.20)) is None for s in range(10))
