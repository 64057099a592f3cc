"""lfd build-tower: the ground-truth fence, a short end-to-end build (CI), scoring, block poses, the CLI.

The short build uses models produced in-process by the stages at low resolution: 4 calibration points,
a PCA trained on 3 wrist images (160 x 120) of each of the two blocks, and a linear stable DS
(``xdot = -2 x`` relative to the target) standing in for the learned SEDS pick/place models. The full
five-block build with the stages' default models is marked slow.
"""

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from lfd.errors import GroundTruthAccessError
from lfd.sim.katana_scene import BLOCKS

TWO = ("block_brick", "block_cube")


def linear_ds(rate: float = 2.0):
    """A one-component SEDS model with ``xdot = -rate * x`` (x relative to the target), globally stable."""
    from lfd.learn.seds import SEDSModel

    sx = np.eye(3) * 0.01
    cov = np.block([[sx, -rate * sx], [-rate * sx, rate**2 * sx + 1e-6 * np.eye(3)]])
    return SEDSModel(np.ones(1), np.zeros((1, 6)), cov[None])


@pytest.fixture(scope="module")
def small_models():
    from lfd.io.calibration_file import CalibrationFile
    from lfd.learn.calibration import fit_calibration
    from lfd.perception.recognition import Recognition
    from lfd.tasks.katana.calibration import collect_calibration_points
    from lfd.tasks.katana.images import collect_images, plan_image_collection
    from lfd.tasks.katana.setup import load_katana_cell

    pts = collect_calibration_points(4, 0, seed=0)
    uv, xy = pts.select("fit")
    cal = CalibrationFile(fit_calibration(uv, xy), image_size=(640, 480))
    cell = load_katana_cell(with_unknown_block=False)
    plan = plan_image_collection(cell.model, list(TWO), images_per_object=3, test_per_object=0, unknown_objects=(),
                                 empty_images=0, width=160, height=120, seed=0)
    import tempfile

    from lfd.io.image_sets import load_image_set

    with tempfile.TemporaryDirectory() as tmp:
        collect_images(plan, Path(tmp) / "set.h5", cell=cell)
        s = load_image_set(Path(tmp) / "set.h5")
        tr = s.mask("train", list(TWO))
        rec = Recognition.train(s.images[tr], s.labels[tr], s.background)
    cell.close()
    ds = linear_ds()
    return {"calibration": cal, "recognition": rec, "pick": ds, "place": ds}


def test_fence_raises_on_a_truth_read_during_a_build(small_models, tmp_path):
    from lfd.tasks.katana.tower import TowerConfig, build_tower

    cfg = TowerConfig(objects=TWO, out=tmp_path, write_files=False)
    seen = {}

    def cheat(cell):
        with cell.scoring():  # scoring reads are allowed ...
            seen["pose"] = cell.body_pose("block_brick").position
        cell.body_pose("block_brick")  # ... a decision read is not

    with pytest.raises(GroundTruthAccessError, match="ground-truth fence"):
        build_tower(cfg, models=small_models, fence_probe=cheat)
    assert seen["pose"].shape == (3,)


def test_short_tower_end_to_end_with_the_fence_on(small_models, tmp_path):
    from lfd.io.metrics import read_metrics
    from lfd.tasks.katana.tower import TowerConfig, build_tower

    probe = {}
    cfg = TowerConfig(seed=3, objects=TWO, out=tmp_path, overhead_supersample=1)
    res = build_tower(cfg, models=small_models, fence_probe=lambda cell: probe.setdefault("fenced", cell.fenced))
    assert probe["fenced"]
    assert res.failure == "", res.failure_reason
    assert res.stacked == 2 and res.stood and res.full
    assert res.recognised_correctly == 2
    assert res.height_m == pytest.approx(sum(BLOCKS[n].height for n in TWO), abs=0.004)
    assert res.plan["order"] == list(TWO)  # the brick's top is the larger
    m = read_metrics(tmp_path)
    assert m["stacked"] == 2 and m["full_tower"]
    for f in ("plan.json", "log.json", "tower_front.png", "overhead_before.png", "overhead_after.png"):
        assert (tmp_path / f).is_file(), f
    kinds = {e["kind"] for e in read_metrics(tmp_path / "log.json")["events"]}
    assert {"detection", "recognition", "plan", "ds", "grasp", "placement"} <= kinds


def _state(x: float, z: float, tilt: float = 0.0, speed: float = 0.0, held: bool = False) -> dict:
    return {"position": np.array([x, 0.0, z]), "tilt_rad": tilt, "speed_m_s": speed, "spin_rad_s": 0.0, "held": held}


def test_score_tower_counts_stacked_height_and_stability():
    from lfd.tasks.katana.tower import score_tower

    spot = np.array([0.0, 0.0, 0.0])
    # brick (3 cm) on the table, cube (4.5 cm) on it, prism lying elsewhere
    before = {"block_brick": _state(0.0, 0.015), "block_cube": _state(0.001, 0.0525),
              "block_prism": _state(0.2, 0.0175)}
    s = score_tower(before, dict(before), spot)
    assert s["stacked"] == ["block_brick", "block_cube"]
    assert s["height_m"] == pytest.approx(0.075) and s["stood"]
    assert not s["blocks"]["block_prism"]["stacked"]
    # the cube slid 2 cm during the wait: within the axis tolerance but it moved more than 1 cm
    assert not score_tower(before, {**before, "block_cube": _state(0.015, 0.0525)}, spot)["stood"]
    # still held, still moving, tilted, or floating 2 cm above its support: not stacked
    for bad in (_state(0.0, 0.0525, held=True), _state(0.0, 0.0525, speed=0.02), _state(0.0, 0.0525, tilt=0.3),
                _state(0.0, 0.0725)):
        s = score_tower(before, {**before, "block_cube": bad}, spot)
        assert s["stacked"] == ["block_brick"] and not s["stood"]
    # a block above a fallen one does not count: the brick knocked off, the cube resting on the table
    after = {**before, "block_brick": _state(0.1, 0.015), "block_cube": _state(0.0, 0.0225)}
    s = score_tower(before, after, spot)
    assert s["stacked"] == ["block_cube"] and not s["stood"]


def test_footprint_and_yaw_with_symmetry():
    from lfd.perception.block_pose import block_yaw, footprint_of, yaw_error

    rng = np.random.default_rng(0)
    for yaw in rng.uniform(-np.pi, np.pi, 10):
        u, v = np.meshgrid(np.linspace(-0.05, 0.05, 60), np.linspace(-0.0225, 0.0225, 30))
        local = np.stack([u.ravel(), v.ravel()], axis=1)
        c, s = np.cos(yaw), np.sin(yaw)
        pts = local @ np.array([[c, s], [-s, c]]) + np.array([0.1, -0.2])
        fp = footprint_of(pts)
        assert fp.length == pytest.approx(0.1, abs=0.002) and fp.width == pytest.approx(0.045, abs=0.002)
        assert np.allclose(fp.xy, [0.1, -0.2], atol=1e-6)
        assert yaw_error(block_yaw(fp, (0.1, 0.045)), yaw, np.pi) < 1e-3
        assert yaw_error(block_yaw(fp, (0.045, 0.045)), yaw, np.pi / 2) < 1e-3
        assert block_yaw(fp, (0.045, 0.045), rotation_symmetric=True) == 0.0
        assert yaw_error(block_yaw(fp, (0.045, 0.1)), yaw + np.pi / 2, np.pi) < 1e-3


def test_cli_refuses_bad_options_before_any_work(tmp_path):
    from lfd.cli import app

    runner = CliRunner()
    res = runner.invoke(app, ["build-tower", "--strategy", "tallest", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "Available strategies" in res.output
    res = runner.invoke(app, ["build-tower", "--objects", "block_cube,block_foo", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "Available objects" in res.output
    assert not any(tmp_path.iterdir())


def test_bootstrap_steps_write_the_models_build_tower_then_reads(tmp_path):
    """With no models, build-tower runs stage commands; their outputs are the paths it reads afterwards.
    (The stages themselves, and a full five-block tower from their models, are the demo's slow test.)"""
    from lfd.cli.tower import bootstrap_steps, model_paths

    paths = model_paths(tmp_path)
    outs = {Path(argv[argv.index("--out") + 1]) for _, argv in bootstrap_steps(tmp_path, list(paths))}
    assert {paths["calibration"], paths["pick"], paths["place"]} <= outs
    assert paths["pca"] in outs  # train-pca writes the recogniser's folder
    assert bootstrap_steps(tmp_path, []) == []  # nothing missing: nothing runs
    (only_place,) = {argv[argv.index("--out") + 1] for _, argv in bootstrap_steps(tmp_path, ["place"])
                     if argv[0] == "train-seds"}
    assert Path(only_place) == paths["place"]


def test_bootstrap_steps_are_valid_stage_commands(tmp_path):
    """With no models, build-tower runs these stage commands first: every one parses."""
    import typer
    import typer.main

    from lfd.cli import app
    from lfd.cli.tower import bootstrap_steps, model_paths

    root = typer.main.get_command(app)
    steps = bootstrap_steps(tmp_path, list(model_paths(tmp_path)))
    assert [a[0] for _, a in steps] == ["collect", "calibrate", "collect", "train-pca", "collect", "train-seds",
                                         "collect", "train-seds"]
    for title, argv in steps:
        cmd, args = root, list(argv)
        while hasattr(cmd, "get_command"):
            cmd = cmd.get_command(typer.Context(root), args.pop(0))
            assert cmd is not None, title
        cmd.make_context(argv[0], args)


def test_paced_ds_keeps_directions_and_bounds_the_speed():
    from lfd.tasks.katana.tower.motion import PacedDS

    base = linear_ds(rate=2.0)
    paced = PacedDS(base, gain=3.0, v_min=0.05, v_max=0.2)
    X = np.random.default_rng(0).normal(scale=0.1, size=(50, 3))
    V, W = base.velocity(X), paced.velocity(X)
    cos = np.sum(V * W, axis=1) / (np.linalg.norm(V, axis=1) * np.linalg.norm(W, axis=1))
    assert np.allclose(cos, 1.0)  # same streamlines: a positive scalar times f
    speed = np.linalg.norm(W, axis=1)
    assert np.all(speed >= 0.05 - 1e-12) and np.all(speed <= 0.2 + 1e-12)
    assert np.allclose(speed, np.clip(3.0 * np.linalg.norm(V, axis=1), 0.05, 0.2))
    assert np.allclose(paced.velocity_one(X[0]), W[0])


def test_retime_reaches_the_servo_fraction_on_the_same_path():
    from lfd.tasks.katana.tower.motion import retime

    q0 = np.zeros(2)
    path = np.linspace([0.01, 0.005], [1.0, 0.5], 100)  # 1 rad/s and 0.5 rad/s at 10 ms steps
    vmax = np.array([2.0, 2.0])
    fast = retime(path, q0, 0.01, vmax, 0.8, max_factor=10.0)
    assert np.allclose(fast[-1], path[-1])
    peak = np.max(np.abs(np.diff(np.vstack([q0, fast]), axis=0)) / 0.01, axis=0)
    assert peak[0] == pytest.approx(1.6, rel=0.05) and len(fast) == pytest.approx(63, abs=1)
    assert len(retime(path, q0, 0.01, vmax, 0.8, max_factor=1.2)) == pytest.approx(84, abs=1)
    # every retimed point lies on the planned path (joint 2 is half of joint 1 there)
    assert np.allclose(fast[:, 1], 0.5 * fast[:, 0], atol=1e-3)


def test_build_log_charges_time_to_the_innermost_phase():
    from lfd.tasks.katana.tower import BuildLog

    clock = [0.0]
    log = BuildLog(clock=lambda: clock[0])
    log.start()
    clock[0] = 1.0  # outside any phase: other
    with log.phase("approach"):
        clock[0] = 3.0
        with log.phase("look"):
            clock[0] = 3.5
        clock[0] = 4.0
    ph = log.phases()
    assert ph["other"] == 1.0 and ph["approach"] == 2.5 and ph["look"] == 0.5
    assert sum(ph.values()) == pytest.approx(4.0)


# ---------------------------------------------------------------- disturbances (all on small fixtures, no builds)
@pytest.fixture(scope="module")
def scattered():
    """The Katana set-up with the five blocks scattered by seed 0 (the truth for the disturbance tests)."""
    from types import SimpleNamespace

    from lfd.robots.arm import Arm
    from lfd.robots.ik import IKSolver
    from lfd.robots.katana import KATANA
    from lfd.sim.cell import Cell
    from lfd.tasks.katana.tower.scatter import scatter

    cell = Cell.load("katana")
    layout = scatter(cell, tuple(BLOCKS), 0)
    cell.forward()
    yield SimpleNamespace(cell=cell, arm=Arm(cell, KATANA), ik=IKSolver(cell, KATANA)), layout
    cell.close()


def _yaw(quat):
    w, _, _, z = quat / np.linalg.norm(quat)
    return 2.0 * np.arctan2(z, w)


def test_a_moved_block_lands_3_to_6_cm_away_turned_at_rest_and_clear(scattered):
    from lfd.tasks.katana.tower.disturb import Disturber
    from lfd.tasks.katana.tower.scatter import SPOT_CLEARANCE

    setup, layout = scattered
    cell = setup.cell
    snap = cell.copy_state()
    try:
        d = Disturber(cell, setup.arm, "move", seed=5)
        for name in ("block_cube", "block_prism", "block_brick"):
            rec = d.displace(name, "move", "approach")
            with cell.scoring():
                pose = cell.body_pose(name)
                others = {n: cell.body_pose(n).position for n in BLOCKS if n != name}
            moved = float(np.linalg.norm(pose.position[:2] - rec["from_world"][:2]))
            assert 0.03 - 1e-9 <= moved <= 0.06 + 1e-9 and moved == pytest.approx(rec["shift_m"])
            turn = abs((_yaw(pose.quat) - rec["yaw_from"] + np.pi) % (2 * np.pi) - np.pi)
            assert np.radians(15) - 1e-6 <= turn <= np.radians(60) + 1e-6
            assert pose.position[2] == pytest.approx(BLOCKS[name].rest_z)
            spot = cell.site_pose("tower_spot")[0]
            assert np.linalg.norm(pose.position[:2] - spot[:2]) >= BLOCKS[name].footprint_radius + SPOT_CLEARANCE
            for n, p in others.items():  # its footprint circle keeps 2 cm from every other block's
                assert np.linalg.norm(pose.position[:2] - p[:2]) >= \
                    BLOCKS[name].footprint_radius + BLOCKS[n].footprint_radius + 0.02 - 1e-9
        assert not np.any(cell.data.qvel)  # direct pose changes at rest
        assert [r["block"] for r in d.records] == ["block_cube", "block_prism", "block_brick"]
    finally:
        _restore(cell, snap)


def test_the_disturber_fires_at_its_drawn_fraction_of_the_approach_once_per_block(scattered):
    from lfd.tasks.katana.tower.disturb import Disturber

    setup, _ = scattered
    cell = setup.cell
    snap = cell.copy_state()
    try:
        d = Disturber(cell, setup.arm, "move", seed=1)
        tool = setup.arm.tool_pose()[0]
        d.begin("transport", "block_cube", tool + 0.2)  # another phase: nothing drawn
        assert d._pending is None
        d.begin("approach", "block_cube", tool + np.array([0.2, 0.0, 0.0]))
        p = d._pending
        frac = p["fraction"]
        assert 0.05 <= frac <= 0.95
        d(cell)  # the tool is still at the start: too early
        assert not d.records
        for left, fires in ((1 - frac + 0.02, False), (1 - frac - 0.02, True)):  # share of the distance left
            p["target"] = tool + np.array([left * 0.2, 0.0, 0.0])
            p["start"] = p["target"] - np.array([0.2, 0.0, 0.0])
            d(cell)
            assert bool(d.records) == fires
        assert d.records[0]["block"] == "block_cube" and d._pending is None
        d.begin("approach", "block_cube", tool + 0.1)  # the same block's next approach: moved once per pick
        assert d._pending is None
    finally:
        _restore(cell, snap)


def _restore(cell, snap):
    import mujoco

    mujoco.mj_copyData(cell.data, cell.model, snap)
    cell.forward()


def test_a_nudged_top_shifts_but_stays_on_its_support(scattered):
    from lfd.tasks.katana.tower.disturb import NUDGE_MARGIN, Disturber
    from lfd.tasks.katana.tower.scoring import on_tower, true_states

    setup, _ = scattered
    cell = setup.cell
    snap = cell.copy_state()
    try:
        spot = cell.site_pose("tower_spot")[0]
        cell.set_object_pose("block_cylinder", spot + [0, 0, 0.0225])
        cell.set_object_pose("block_small_cube", spot + [0, 0, 0.045 + 0.015])
        rec = Disturber(cell, setup.arm, "nudge", seed=2).displace("block_small_cube", "nudge", "clear_tower",
                                                                    support="block_cylinder")
        assert 0.01 - 1e-9 <= rec["shift_m"] <= 0.0225 - NUDGE_MARGIN + 1e-9  # capped by the support's top
        cell.step(250)  # half a second
        st = true_states(cell, ["block_cylinder", "block_small_cube"])
        assert on_tower(st, spot) == ["block_cylinder", "block_small_cube"]  # shifted, not toppled
        assert np.linalg.norm(st["block_small_cube"]["position"][:2] - spot[:2]) == pytest.approx(rec["shift_m"],
                                                                                                  abs=0.002)
    finally:
        _restore(cell, snap)


def test_a_nudge_keeps_an_off_centre_top_over_its_support(scattered):
    """The prism lying 6 mm off the small cube's centre (a placement's error): every nudge keeps its centre within
    the small cube's top in-radius less the margin about the cube's centre, and the two stay stacked."""
    from lfd.sim.katana_scene import block_info
    from lfd.tasks.katana.tower.disturb import NUDGE_MARGIN, Disturber
    from lfd.tasks.katana.tower.grasp import block_geometry
    from lfd.tasks.katana.tower.scoring import on_tower, true_states

    setup, _ = scattered
    cell = setup.cell
    keep_in = block_geometry(block_info("block_small_cube")).top_inradius - NUDGE_MARGIN
    snap = cell.copy_state()
    try:
        spot = cell.site_pose("tower_spot")[0]
        for seed in (0, 1, 2):
            cell.set_object_pose("block_small_cube", spot + [0, 0, 0.015])
            cell.set_object_pose("block_prism", spot + [0.006, 0, 0.03 + 0.0175])
            rec = Disturber(cell, setup.arm, "nudge", seed=seed).displace("block_prism", "nudge", "clear_tower",
                                                                           support="block_small_cube")
            assert np.linalg.norm(np.asarray(rec["to_world"])[:2] - spot[:2]) <= keep_in + 1e-9
            cell.step(250)
            st = true_states(cell, ["block_small_cube", "block_prism"])
            assert on_tower(st, spot) == ["block_small_cube", "block_prism"], seed  # shifted, not toppled
    finally:
        _restore(cell, snap)


def test_a_wrist_look_finds_the_block_of_its_colour_where_it_lies(scattered):
    from lfd.robots.katana import solve_top_down
    from lfd.sim.katana_scene import radial_yaw
    from lfd.tasks.katana.tower.sensing import find_coloured_block

    setup, layout = scattered
    cell, arm = setup.cell, setup.arm
    snap = cell.copy_state()
    try:
        pos, _ = layout["block_cube"]
        hover = np.array([pos[0] + 0.02, pos[1], 0.16])  # the tool 2 cm off the block, as on an approach
        arm.teleport(solve_top_down(setup.ik, hover, radial_yaw(cell, hover), cell=cell).q)
        cell.forward()
        img = cell.render_rgb("katana_wrist", 160, 120)
        intr = cell.camera_intrinsics("katana_wrist", 160, 120)
        fp = find_coloured_block(img, arm.camera_pose("katana_wrist"), intr, 0.045, 1.0, pos[:2] + 0.03, 0.09)
        assert fp is not None and np.linalg.norm(fp.xy - pos[:2]) < 0.003  # red: the cube
        assert find_coloured_block(img, arm.camera_pose("katana_wrist"), intr, 0.045, 224.0, pos[:2], 0.09) is None
    finally:
        _restore(cell, snap)


def test_run_ds_follows_a_target_moved_while_it_runs():
    from lfd.robots.ik import IKSolver
    from lfd.robots.katana import KATANA, world_to_base
    from lfd.sim.cell import Cell
    from lfd.tasks.katana.ds.loop import run_ds

    with Cell.load("katana") as cell:
        ik = IKSolver(cell, KATANA)
        start = world_to_base(cell, np.array([-0.2, 0.15, 0.16]))
        from lfd.robots.arm import Arm
        from lfd.robots.katana import solve_top_down

        arm = Arm(cell, KATANA)
        arm.teleport(solve_top_down(ik, np.array([-0.2, 0.15, 0.16]), 0.0, cell=cell).q)
        first, moved = start + [0.0, 0.05, 0.0], start + [0.0, 0.09, 0.0]
        run = run_ds(cell, KATANA, linear_ds(4.0), first, ik=ik, yaw=0.0, max_time=3.0, settle_s=0.1,
                     retarget=lambda t, p: moved if t >= 0.25 else None)
    assert run.converged and run.extra["retargets"] == 1
    assert np.allclose(run.target, moved) and run.final_error_m < 0.003
    k = int(np.argmax(np.linalg.norm(run.target_t - moved, axis=1) < 1e-9))  # the step the target moved
    speed = np.linalg.norm(np.diff(run.pos, axis=0), axis=1) / 0.01
    assert 0.2 <= run.t[k] <= 0.27 and np.min(speed[k - 3:k + 3]) > 0.02  # no stop at the switch


def test_placement_check_decisions_and_scoring_of_the_disturbances():
    from lfd.tasks.katana.tower.build import top_action
    from lfd.tasks.katana.tower.scoring import noticed

    fp = {"xy": [0.0, 0.0]}
    assert top_action({"ok": True, "standing": 3, "xy_error_m": 0.003, "footprint": fp}, 3) == "ok"
    assert top_action({"ok": False, "standing": 3, "xy_error_m": 0.015, "footprint": fp}, 3) == "repair"
    assert top_action({"ok": False, "standing": 2, "xy_error_m": 0.015, "footprint": fp}, 3) == "replan"
    recs = [{"kind": "move", "block": "block_cube", "t": 10.0},
            {"kind": "move", "block": "block_brick", "t": 30.0},
            {"kind": "nudge", "block": "block_cube", "t": 40.0, "axis_offset_after_m": 0.012}]
    events = [{"kind": "tracked", "label": "block_cube", "t": 10.4, "retarget": True},
              {"kind": "grasp", "label": "block_cube", "t": 12.0},
              {"kind": "grasp", "label": "block_brick", "t": 31.0},  # grasped without noticing
              {"kind": "placement", "label": "block_cube", "t": 41.0, "xy_error_m": 0.0125},
              {"kind": "repair", "label": "block_cube", "t": 42.0}]
    a, b, c = noticed(recs, events)
    assert a["noticed"] and a["retargeted"] and a["noticed_after_s"] == pytest.approx(0.4)
    assert not b["noticed"]
    assert c["noticed"] and c["repaired"] and c["check_offset_m"] == 0.0125


def test_cli_refuses_an_unknown_disturbance(tmp_path):
    from lfd.cli import app

    res = CliRunner().invoke(app, ["build-tower", "--disturb", "wobble", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "Available disturbances" in res.output and "nudge" in res.output


def test_the_placement_check_sees_a_shifted_top_that_left_its_support_under_the_axis(scattered):
    from lfd.robots.katana import solve_top_down
    from lfd.sim.katana_scene import radial_yaw
    from lfd.tasks.katana.tower import BuildLog, TowerConfig, TowerSensing
    from lfd.tasks.katana.tower.build import top_action

    setup, _ = scattered
    cell, arm = setup.cell, setup.arm
    snap = cell.copy_state()
    try:
        spot = cell.site_pose("tower_spot")[0]
        shift = np.array([0.011, 0.011, 0.0])  # 15.6 mm: the small cube's edge now at the axis
        cell.set_object_pose("block_cylinder", spot + [0, 0, 0.0225])
        cell.set_object_pose("block_small_cube", spot + shift + [0, 0, 0.06])
        above = spot + [0, 0, 0.16]
        arm.teleport(solve_top_down(setup.ik, above, radial_yaw(cell, above), cell=cell).q)
        cell.forward()
        sense = TowerSensing(cell, arm, setup.ik, None, None, TowerConfig(), BuildLog())
        chk = sense.verify_top("block_small_cube", ["block_cylinder", "block_small_cube"], 0.075, spot)
        assert chk["standing"] == 2 and chk["xy_error_m"] == pytest.approx(0.0156, abs=0.003)
        assert top_action(chk, 2) == "repair"
    finally:
        _restore(cell, snap)
