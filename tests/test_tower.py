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


def test_score_tower_counts_stacked_height_and_stability():
    from lfd.tasks.katana.tower import score_tower

    spot = np.array([0.0, 0.0, 0.0])
    before = {"block_brick": np.array([0.0, 0.0, 0.015]), "block_cube": np.array([0.001, 0.0, 0.0525]),
              "block_prism": np.array([0.2, 0.1, 0.0175])}
    after = dict(before)
    s = score_tower(before, after, spot)
    assert sorted(s["stacked"]) == ["block_brick", "block_cube"]
    assert s["height_m"] == pytest.approx(0.075) and s["stood"]
    after = {**before, "block_cube": np.array([0.02, 0.0, 0.0525])}
    assert not score_tower(before, after, spot)["stood"]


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


@pytest.mark.slow
def test_full_five_block_tower_with_trained_models(tmp_path, monkeypatch):
    """The README's command on a fresh data folder: models produced by the stages, then the build."""
    from lfd.cli import app
    from lfd.io.metrics import read_metrics

    monkeypatch.setenv("LFD_DATA", str(tmp_path / "data"))
    res = CliRunner().invoke(app, ["build-tower", "--seed", "3", "--out", str(tmp_path / "tower")])
    assert res.exit_code == 0, res.output
    m = read_metrics(tmp_path / "tower")
    assert m["stacked"] >= 4 and m["stood"]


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
