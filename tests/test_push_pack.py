"""Push datasets a person can share: numeric vectors stored as numbers (schema 2), old files still read, and
``lfd pack`` writing one self-contained file that every reader accepts."""

from __future__ import annotations

import json
import shutil

import h5py
import numpy as np
from typer.testing import CliRunner

from lfd.cli import app
from lfd.io.push_dataset import SCHEMA_VERSION, PushDataset, TrialRecord, stack_pushes, vector_attr
from test_push_models import write_dataset

runner = CliRunner()


def _with_vectors(path, n=4, schema=None):
    ds = PushDataset.open(path, create={"object": "brick", "surface": "wood", "seed": 0})
    if schema is not None:  # an older file: its header says schema 1
        ds.attrs["schema_version"] = schema
    for i in range(n):
        ds.write_trial(TrialRecord(i, attrs={"start_pose": [0.1 * i, 0.2, 0.0, 1.0, 0.0, 0.0, 0.0],
                                             "skipped_attempts": ["push_line"], "theta": 0.5},
                                   arrays={"time": np.arange(3.0)}))
    return ds


def test_schema_2_stores_numeric_vectors_as_arrays_and_lists_of_names_as_json(tmp_path):
    assert SCHEMA_VERSION == 2
    _with_vectors(tmp_path / "p.h5")
    with h5py.File(tmp_path / "p.h5") as f:  # a plain h5py reader
        pose = f["trial_00001"].attrs["start_pose"]
        assert isinstance(pose, np.ndarray) and pose.dtype == np.float64 and pose[0] == 0.1
        assert json.loads(f["trial_00001"].attrs["skipped_attempts"]) == ["push_line"]


def test_a_schema_1_file_keeps_json_vectors_and_reads_the_same(tmp_path):
    ds = _with_vectors(tmp_path / "old.h5", schema=1)
    a = ds.trial_attrs()[2]
    assert isinstance(a["start_pose"], str)
    assert np.allclose(vector_attr(a["start_pose"]), [0.2, 0.2, 0.0, 1.0, 0.0, 0.0, 0.0])
    assert vector_attr("").size == 0


def test_pack_writes_one_file_that_opens_without_its_parts(tmp_path):
    src = write_dataset(tmp_path / "src" / "pushes.h5", 12).path
    out = tmp_path / "send" / "brick_wood.h5"
    r = runner.invoke(app, ["pack", str(src), "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "12 trials" in r.output and r.output.strip().splitlines()[-1] == f"wrote: {out}"
    moved = tmp_path / "elsewhere.h5"
    shutil.move(out, moved)  # alone, without any folder beside it
    assert not (tmp_path / "elsewhere.h5.parts").exists()
    a, b = stack_pushes(src), stack_pushes(moved)
    assert np.array_equal(a.start_xy, b.start_xy) and np.array_equal(a.end_true, b.end_true)
    with h5py.File(moved) as f:
        assert sorted(f)[:2] == ["trial_00000", "trial_00001"] and not isinstance(f.get("trial_00000", getlink=True),
                                                                                  h5py.ExternalLink)
    r = runner.invoke(app, ["pack", str(src), "--out", str(moved)])
    assert r.exit_code == 2 and "exists" in r.output
