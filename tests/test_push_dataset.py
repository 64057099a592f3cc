"""HDF5 push datasets: round trip, partial groups from a kill, corrupt files, resume bookkeeping."""

import json

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from lfd.errors import DataFileError
from lfd.io.push_dataset import SCHEMA_VERSION, PushDataset, TrialRecord, trial_name
from lfd.tasks.ur10.collection import CollectionConfig, choose_direction, pending_tasks, trial_rng

ATTRS = {"object": "brick", "surface": "wood", "seed": 3}


def _record(i: int) -> TrialRecord:
    return TrialRecord(
        i,
        {"theta": 0.5, "success": True, "skipped_attempts": ["push_line"], "end_pose": [0.1, 0.2, 0, 1, 0, 0, 0]},
        {"time": np.arange(5) * 0.2, "vision_pos": np.ones((5, 3)), "joints/q": np.zeros((300, 6))},
        {"side": (np.array([0.0, 0.5]), [b"\xff\xd8abc", b"\xff\xd8de"])},
    )


def test_round_trip_and_attributes(tmp_path):
    ds = PushDataset.open(tmp_path / "d.h5", create=ATTRS)
    ds.write_trial(_record(0))
    ds.write_trial(_record(2))
    again = PushDataset.open(tmp_path / "d.h5")
    assert again.indices() == [0, 2]
    assert again.attrs["object"] == "brick" and again.attrs["seed"] == 3
    assert again.attrs["lfd_version"] and again.attrs["schema_version"] == SCHEMA_VERSION == 2
    t = again.read_trial(2)
    assert t["attrs"]["index"] == 2 and json.loads(t["attrs"]["skipped_attempts"]) == ["push_line"]
    np.testing.assert_array_equal(t["joints/q"], np.zeros((300, 6)))
    assert t["images/side/jpeg"] == [b"\xff\xd8abc", b"\xff\xd8de"]
    with pytest.raises(DataFileError, match="already recorded"):
        ds.write_trial(_record(2))


def test_leftovers_of_a_kill_are_cleaned_and_finished_parts_kept(tmp_path):
    import shutil

    from lfd.io.push_dataset import parts_dir

    path = tmp_path / "d.h5"
    ds = PushDataset.open(path, create=ATTRS)
    ds.write_trial(_record(0))
    index_after_0 = path.read_bytes()
    ds.write_trial(_record(1))
    # a kill between the part's rename and the index's: the index does not link trial 1 yet
    path.write_bytes(index_after_0)
    # a kill in the middle of writing trial 2: a half-written temporary file
    (parts_dir(path) / ".trial_00002.h5.tmp").write_bytes(b"\x89HDF\r\n half a file")
    assert PushDataset.open(path).indices() == [0, 1]  # readers find the finished part
    ds = PushDataset.open(path, create=ATTRS)  # a writer cleans up and relinks before its first write
    ds.write_trial(_record(3))
    assert sorted(p.name for p in parts_dir(path).iterdir()) == ["trial_00000.h5", "trial_00001.h5",
                                                                  "trial_00003.h5"]
    with h5py.File(path, "r") as f:
        assert sorted(f) == ["trial_00000", "trial_00001", "trial_00003"]
        np.testing.assert_array_equal(f["trial_00001/joints/q"][()], np.zeros((300, 6)))
    # the index and its parts move together (links are relative)
    shutil.move(str(path), str(tmp_path / "moved.h5"))
    shutil.move(str(parts_dir(path)), str(parts_dir(tmp_path / "moved.h5")))
    assert PushDataset.open(tmp_path / "moved.h5").read_trial(1)["attrs"]["index"] == 1


def test_a_new_dataset_never_adopts_parts_whose_index_was_deleted(tmp_path):
    from lfd.io.push_dataset import parts_dir

    path = tmp_path / "d.h5"
    PushDataset.open(path, create=ATTRS).write_trial(_record(0))
    path.unlink()  # "start over": the old trials must not come back
    ds = PushDataset.open(path, create=ATTRS)
    assert ds.indices() == []
    (kept,) = [p for p in tmp_path.iterdir() if p.name.startswith("d.h5.parts.orphaned-")]
    assert (kept / "trial_00000.h5").is_file() and not parts_dir(path).exists()


def test_single_file_layout_is_read_and_moved_into_parts_on_resume(tmp_path):
    from lfd.io.push_dataset import parts_dir

    path = tmp_path / "old.h5"
    with h5py.File(path, "w") as f:  # the layout of files written before the parts folder
        for k, v in {**ATTRS, "schema_version": 1, "lfd_version": "0.1.0"}.items():
            f.attrs[k] = v
        g = f.create_group(trial_name(0))
        g.attrs["index"] = 0
        g.attrs["theta"] = 0.25
        g["time"] = np.arange(3) * 0.2
        f.create_group("_partial_" + trial_name(1)).create_dataset("time", data=[0.0])  # a kill's leftover
    assert PushDataset.open(path).indices() == [0]
    assert PushDataset.open(path).trial_attrs()[0]["theta"] == 0.25
    ds = PushDataset.open(path, create=ATTRS)
    ds.write_trial(_record(1))
    assert sorted(p.name for p in parts_dir(path).iterdir()) == ["trial_00000.h5", "trial_00001.h5"]
    assert ds.indices() == [0, 1]
    np.testing.assert_array_equal(ds.read_trial(0)["time"], np.arange(3) * 0.2)
    with h5py.File(path, "r") as f:
        assert sorted(f) == ["trial_00000", "trial_00001"]


def test_corrupt_and_foreign_files_are_reported(tmp_path):
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"not an hdf5 file at all" * 10)
    with pytest.raises(DataFileError, match="corrupt or truncated"):
        PushDataset.open(bad, create=ATTRS)
    other = tmp_path / "other.h5"
    PushDataset.open(other, create=ATTRS)
    with pytest.raises(DataFileError, match="object='brick'"):
        PushDataset.open(other, create={**ATTRS, "object": "ball"})
    with pytest.raises(DataFileError, match="not found"):
        PushDataset.open(tmp_path / "missing.h5")


def test_cli_reports_a_corrupt_file_with_exit_2(tmp_path):
    from lfd.cli import app

    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"\x00garbage" * 100)
    res = CliRunner().invoke(app, ["collect", "pushes", "--object", "ball", "--surface", "wood", "--n", "1",
                                   "--out", str(bad)])
    assert res.exit_code == 2
    assert "corrupt or truncated" in res.output
    res = CliRunner().invoke(app, ["collect", "pushes", "--object", "cat", "--surface", "wood"])
    assert res.exit_code == 2 and "Available objects" in res.output


def test_pending_tasks_resume_episodes_from_the_stored_end_pose():
    done = {0: {"end_pose": "[1, 2, 0, 1, 0, 0, 0]"}, 1: {"end_pose": "[3, 4, 0, 1, 0, 0, 0]"},
            5: {"end_pose": "[5, 6, 0, 1, 0, 0, 0]"}}
    tasks = pending_tasks(7, 3, done)
    assert [(t.episode, t.indices, t.start) for t in tasks] == [
        (0, (2,), [3, 4, 0, 1, 0, 0, 0]),
        (1, (3, 4), None),
        (2, (6,), None),
    ]
    assert pending_tasks(2, 3, done) == []


def test_trial_seeds_are_independent_of_order():
    a = trial_rng(7, 3).uniform(size=3)
    trial_rng(7, 2).uniform(size=100)
    np.testing.assert_array_equal(a, trial_rng(7, 3).uniform(size=3))
    assert not np.allclose(a, trial_rng(7, 4).uniform(size=3))


def test_direction_choices():
    rng = np.random.default_rng(0)
    ths = [choose_direction(rng, "32", np.zeros(3), False, lambda xy: True) for _ in range(200)]
    steps = (np.array(ths) + np.pi) / (2 * np.pi / 32)
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-9)
    assert len(set(np.round(steps))) > 20

    def inside(xy):
        return bool(np.hypot(*xy) <= 0.6)

    pos = np.array([0.55, 0.0, 0.03])
    for _ in range(50):
        th = choose_direction(rng, "uniform", pos, True, inside)
        assert inside(pos[:2] + 0.15 * np.array([np.cos(th), np.sin(th)]))


def test_config_validation_lists_choices():
    from lfd.errors import InvalidInputError

    with pytest.raises(InvalidInputError, match="Available surfaces"):
        CollectionConfig("ball", "ice", 1, "x.h5").validate()
    with pytest.raises(InvalidInputError, match="Available modes"):
        CollectionConfig("ball", "wood", 1, "x.h5", directions="8").validate()
