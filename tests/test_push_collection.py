"""Push collection end to end: SIGKILL mid-collection then resume; a short CLI collection."""

import json
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from lfd.io.push_dataset import PushDataset

ARGS = ["collect", "pushes", "--object", "ball", "--surface", "wood", "--episode-len", "3", "--image-hz", "1",
        "--seed", "1"]


def _trials(path):
    try:
        with h5py.File(path, "r", locking=False) as f:
            return sorted(n for n in f if n.startswith("trial_"))
    except (OSError, FileNotFoundError):
        return []


def _run_until_first_trial_then_kill(path, n):
    cmd = [sys.executable, "-c", "from lfd.cli import main; main()", *ARGS, "--n", str(n), "--out", str(path)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env={**os.environ})
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None and not _trials(path):
        time.sleep(0.2)
    assert proc.poll() is None, proc.stderr.read().decode()
    os.kill(proc.pid, signal.SIGKILL)  # in the middle of the next trial
    proc.wait()
    return proc


def test_sigkill_then_rerun_leaves_a_complete_file_without_duplicates(tmp_path):
    from lfd.cli import app

    path = tmp_path / "ball.h5"
    _run_until_first_trial_then_kill(path, 2)
    killed = _trials(path)
    assert 1 <= len(killed) < 2
    first = PushDataset.open(path).read_trial(0)["attrs"]

    res = CliRunner().invoke(app, [*ARGS, "--n", "2", "--out", str(path)])
    assert res.exit_code == 0, res.output
    assert "2 trials" in res.output and "trials/min" in res.output
    with h5py.File(path, "r") as f:
        assert sorted(f) == ["trial_00000", "trial_00001"]  # no partial group, no duplicate
        for name in f:
            g = f[name]
            for key in ("time", "vision_pos", "true_pos", "joints/q", "cloud_start/points", "cloud_end/points"):
                assert key in g, (name, key)
            if g.attrs["executed"]:
                assert len(g["time"]) >= 5 and np.all(np.diff(g["time"][()]) <= 0.2 + 1e-9)
                assert len(g["images/side/jpeg"]) >= 1
        assert f.attrs["object"] == "ball" and f.attrs["lfd_version"]
    again = PushDataset.open(path).read_trial(0)["attrs"]
    assert again["theta"] == first["theta"] and np.array_equal(again["end_pose"], first["end_pose"])  # untouched
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["trials"] == 2 and metrics["new_trials"] == 1
    for key in ("skipped", "trials_per_min", "vision_median_err_mm"):
        assert key in metrics
    # nothing left to do: a rerun adds nothing
    res = CliRunner().invoke(app, [*ARGS, "--n", "2", "--out", str(path)])
    assert res.exit_code == 0 and "0 new" in res.output


@pytest.mark.slow
def test_resumed_and_parallel_runs_equal_an_uninterrupted_one(tmp_path):
    from lfd.tasks.ur10.collection import CollectionConfig, collect_pushes

    base = dict(object="ball", surface="wood", n=4, seed=2, episode_len=2, image_hz=0.0)
    straight = collect_pushes(CollectionConfig(out=str(tmp_path / "a.h5"), **base))
    part = CollectionConfig(out=str(tmp_path / "b.h5"), **{**base, "n": 1})
    collect_pushes(part)
    collect_pushes(CollectionConfig(out=str(tmp_path / "b.h5"), workers=2, **base))
    a, b = PushDataset.open(tmp_path / "a.h5").trial_attrs(), PushDataset.open(tmp_path / "b.h5").trial_attrs()
    assert straight.trials == 4 and sorted(a) == sorted(b) == [0, 1, 2, 3]
    for i in a:
        for key in ("theta", "end_pose", "travelled_m", "vision_err_start_mm"):
            assert np.array_equal(a[i][key], b[i][key]), (i, key)
