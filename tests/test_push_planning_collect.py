"""``collect pushes --distance-range``: the push length drawn per trial, recorded, and fixed for a file."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from lfd.errors import DataFileError, InvalidInputError
from lfd.io.push_dataset import PushDataset
from lfd.tasks.ur10.collection import CollectionConfig, check_resume_options

ARGS = ["collect", "pushes", "--object", "brick", "--surface", "wood", "--episode-len", "1", "--image-hz", "0",
        "--seed", "3"]


def test_trial_distance_is_seeded_and_inside_the_range():
    c = CollectionConfig("brick", "wood", 5, "x.h5", seed=3, distance_range=(0.04, 0.12)).validate()
    d = [c.trial_distance(i) for i in range(200)]
    assert all(0.04 <= v <= 0.12 for v in d) and np.std(d) > 0.015
    assert d == [c.trial_distance(i) for i in range(200)]  # deterministic
    assert CollectionConfig("brick", "wood", 5, "x.h5").trial_distance(7) == 0.10  # fixed without a range


@pytest.mark.parametrize("bad", [(-0.1, 0.1), (0.12, 0.04), (0.05, 0.5)])
def test_bad_distance_ranges_are_refused(bad):
    with pytest.raises(InvalidInputError, match="distance range"):
        CollectionConfig("brick", "wood", 5, "x.h5", distance_range=bad).validate()


def test_resume_with_another_distance_setting_is_refused(tmp_path):
    a = CollectionConfig("brick", "wood", 5, str(tmp_path / "p.h5"), distance_range=(0.04, 0.12))
    ds = PushDataset.open(a.out, create={"object": "brick", "surface": "wood", "seed": 0,
                                         "collection": a.file_attrs()})
    check_resume_options(ds, a)  # same setting: fine
    for other in (CollectionConfig("brick", "wood", 5, a.out),
                  CollectionConfig("brick", "wood", 5, a.out, distance_range=(0.04, 0.10))):
        with pytest.raises(DataFileError, match="distance_range"):
            check_resume_options(ds, other)


def test_cli_records_the_drawn_distance_and_refuses_a_changed_range(tmp_path):
    from lfd.cli import app

    path = tmp_path / "brick.h5"
    res = CliRunner().invoke(app, [*ARGS, "--n", "1", "--out", str(path), "--distance-range", "0.04", "0.12"])
    assert res.exit_code == 0, res.output
    attrs = PushDataset.open(path).trial_attrs()[0]
    cfg = CollectionConfig("brick", "wood", 1, str(path), seed=3, distance_range=(0.04, 0.12))
    assert attrs["distance"] == pytest.approx(cfg.trial_distance(0))
    assert json.loads(PushDataset.open(path).attrs["collection"])["distance_range"] == [0.04, 0.12]
    res = CliRunner().invoke(app, [*ARGS, "--n", "2", "--out", str(path)])
    assert res.exit_code == 2 and "distance_range" in res.output


def test_collection_decisions_are_fenced_from_ground_truth(monkeypatch):
    from lfd.errors import GroundTruthAccessError
    from lfd.tasks.ur10.cell import PushCell
    from lfd.tasks.ur10.collection import run_trial

    config = CollectionConfig("brick", "wood", 1, "", image_hz=0.0, depth_width=64, depth_height=48)
    ctx = PushCell(config.cell_config())
    try:
        def cheat(threshold, rng=None):  # "vision" that looks up the true pose
            ctx.cell.body_pose("brick")

        monkeypatch.setattr(ctx.vision, "locate_now", cheat)
        with pytest.raises(GroundTruthAccessError):
            run_trial(ctx, config, 0, None)
        assert not ctx.cell.fenced  # the fence is down again after the trial
        with ctx.cell.scoring():
            ctx.true_body()  # scoring reads are allowed
    finally:
        ctx.close()
