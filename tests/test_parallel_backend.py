"""lfd.parallel: the Ray backend collects the same trials as the local one; lost workers are rerun;
without Ray, ``--backend ray`` says how to install it."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from lfd.errors import InvalidInputError
from lfd.parallel import BackendError, BackendOptions, WorkerPool, WorkerSpec, run_tasks

try:
    import ray
except ImportError:  # pragma: no cover - CI installs the test extra, which has ray
    ray = None

needs_ray = pytest.mark.skipif(ray is None, reason='ray not installed (pip install -e ".[cluster]")')
# Under pytest-xdist every test of this module runs in the same test process: one local Ray at a time.
pytestmark = pytest.mark.xdist_group("ray")


# ---------------------------------------------------------------------------------------------- toy workers
def _toy_setup(arg: dict) -> dict:
    return {"offset": arg["offset"], "pid": os.getpid(), "marker": arg.get("marker")}


def _toy_work(state: dict, task: tuple[int, int]):
    """Task (a, k): yields a*10+j+offset for j < k; with a marker file, the first worker to reach the
    second result of task 1 kills its own process (a lost worker), once."""
    a, k = task
    for j in range(k):
        if state["marker"] and a == 1 and j == 1 and not Path(state["marker"]).exists():
            Path(state["marker"]).write_text(str(os.getpid()))
            os._exit(1)
        yield a * 10 + j + state["offset"]


def _toy_fail(state: dict, task: int):
    if task == 2:
        raise ValueError("task two is bad")
    yield task


def _toy_expected(tasks, offset=100):
    return {i: [a * 10 + j + offset for j in range(k)] for i, (a, k) in enumerate(tasks)}


def _grouped(pairs):
    out: dict[int, list] = {}
    for i, r in pairs:
        out.setdefault(i, []).append(r)
    return out


TOY_TASKS = [(0, 3), (1, 4), (2, 2), (3, 3)]


@pytest.fixture(scope="module")
def local_ray():
    """One local Ray with 2 CPUs for the module (WorkerPool reuses an initialised Ray and leaves it running)."""
    if ray is None:
        pytest.skip('ray not installed (pip install -e ".[cluster]")')
    ray.init(address="local", num_cpus=2, include_dashboard=False, logging_level="warning",
             object_store_memory=128 * 1024**2)
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the toy workers above, by value
    yield ray
    ray.shutdown()


def test_local_processes_rerun_a_lost_worker_from_where_it_stopped(tmp_path):
    spec = WorkerSpec(_toy_setup, _toy_work, {"offset": 100, "marker": str(tmp_path / "killed")})
    got = _grouped(run_tasks(spec, TOY_TASKS, BackendOptions("local", workers=2)))
    assert (tmp_path / "killed").exists()  # a worker really died mid-task
    assert got == _toy_expected(TOY_TASKS)  # every result exactly once, in order within its task


def test_in_process_and_errors_are_reported_after_the_other_tasks():
    spec = WorkerSpec(_toy_setup, _toy_work, {"offset": 100})
    assert _grouped(run_tasks(spec, TOY_TASKS, BackendOptions())) == _toy_expected(TOY_TASKS)
    seen = []
    with pytest.raises(BackendError, match="task two is bad"), \
            WorkerPool(WorkerSpec(_toy_setup, _toy_fail, {"offset": 0}), BackendOptions(workers=2)) as pool:
        for _, r in pool.imap([0, 1, 2, 3, 4]):
            seen.append(r)
    assert sorted(seen) == [0, 1, 3, 4]


@needs_ray
def test_ray_actors_rerun_a_lost_actor_and_keep_their_state(local_ray, tmp_path):
    spec = WorkerSpec(_toy_setup, _toy_work, {"offset": 100, "marker": str(tmp_path / "killed")})
    with WorkerPool(spec, BackendOptions("ray", workers=2)) as pool:
        got = _grouped(pool.imap(TOY_TASKS))
        assert (tmp_path / "killed").exists()
        assert got == _toy_expected(TOY_TASKS)
        pids = {pid for _, pid in pool._impl.where()}
        assert len(pids) == 2 and os.getpid() not in pids  # two actors, neither is the driver
        again = _grouped(pool.imap(TOY_TASKS[:2]))  # the same actors (state kept) take a second batch
        assert again == _toy_expected(TOY_TASKS[:2]) and {pid for _, pid in pool._impl.where()} == pids
    with pytest.raises(BackendError, match="ValueError: task two is bad"):
        run_tasks(WorkerSpec(_toy_setup, _toy_fail, {"offset": 0}), [0, 1, 2, 3], BackendOptions("ray", workers=2))


# ---------------------------------------------------------------------------------------------- collection
COMPARED = ("theta", "distance", "push_x", "push_y", "executed", "success", "slipped", "toppled", "stuck",
            "skip_reason", "start_pose", "end_pose", "next_pose", "start_pos_vision", "end_pos_vision",
            "travelled_m", "vision_err_start_mm")


@needs_ray
def test_ray_collection_equals_the_local_one_trial_for_trial(local_ray, tmp_path):
    from lfd.io.push_dataset import PushDataset
    from lfd.tasks.ur10.collection import CollectionConfig, collect_pushes

    base = dict(object="brick", surface="wood", n=4, seed=5, episode_len=2, image_hz=0.0, depth_width=160,
                depth_height=120, track_width=80, track_height=60)
    collect_pushes(CollectionConfig(out=str(tmp_path / "local.h5"), workers=1, **base))
    summary = collect_pushes(CollectionConfig(out=str(tmp_path / "ray.h5"), workers=2, **base), backend="ray")
    assert summary.new_trials == 4 and summary.trials == 4
    a, b = PushDataset.open(tmp_path / "local.h5"), PushDataset.open(tmp_path / "ray.h5")
    ta, tb = a.trial_attrs(), b.trial_attrs()
    assert sorted(ta) == sorted(tb) == [0, 1, 2, 3]
    assert sum(bool(t["executed"]) for t in ta.values()) >= 2  # real pushes were compared, not just skips
    for i in ta:
        for key in COMPARED:
            assert np.array_equal(ta[i][key], tb[i][key]), (i, key)
        ra, rb = a.read_trial(i), b.read_trial(i)
        for key in ("vision_pos", "true_pos", "joints/q", "object_end/points"):
            np.testing.assert_array_equal(ra[key], rb[key], err_msg=f"trial {i} {key}")


def test_backend_ray_without_ray_says_how_to_install_it(monkeypatch, tmp_path):
    from lfd.cli import app

    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` now raises ImportError
    with pytest.raises(BackendError, match=r'pip install -e "\.\[cluster\]"'):
        BackendOptions("ray", workers=2).validate()
    out = tmp_path / "p.h5"
    res = CliRunner().invoke(app, ["collect", "pushes", "--object", "ball", "--surface", "wood", "--n", "1",
                                   "--backend", "ray", "--out", str(out)])
    assert res.exit_code == 2, res.output
    assert 'pip install -e ".[cluster]"' in res.output and "Traceback" not in res.output
    assert not out.exists()  # refused before any work


def test_backend_options_are_validated():
    with pytest.raises(InvalidInputError, match="Available backends"):
        BackendOptions("dask").validate()
    with pytest.raises(InvalidInputError, match="needs --backend ray"):
        BackendOptions("local", ray_address="auto").validate()
    with pytest.raises(InvalidInputError, match="workers"):
        BackendOptions("local", workers=0).validate()


def test_a_lost_episode_resumes_exactly_as_a_resumed_file_would():
    """The collection's rerun hook gives the task pending_tasks makes from a file holding the same trials."""
    from lfd.io.push_dataset import TrialRecord
    from lfd.tasks.ur10.collection import EpisodeTask, collection_worker, pending_tasks

    spec = collection_worker(None)  # type: ignore[arg-type]
    task = pending_tasks(30, 10, {})[1]
    assert task == EpisodeTask(1, tuple(range(10, 20)), None)
    pose = [0.1, -0.2, 0.03, 1.0, 0.0, 0.0, 0.0]
    last = TrialRecord(12, {"next_pose": json.dumps(pose), "end_pose": "[]"}, {}, {})
    rest = spec.resume(task, 3, last)
    done = {i: {"next_pose": json.dumps(pose), "end_pose": "[]"} for i in range(13)}
    assert rest == pending_tasks(30, 10, done)[0] == EpisodeTask(1, tuple(range(13, 20)), pose)
    assert spec.resume(task, 10, last) is None  # nothing left


@pytest.mark.slow  # about 15 s on a free machine, 40 s under load: the collection test above covers CI
@needs_ray
def test_reachability_map_is_the_same_on_ray(local_ray):
    from lfd.tasks.ur10.reachability import ReachabilityConfig, compute_reachability

    config = ReachabilityConfig("brick", step=0.45, n_directions=2, workers=2)
    local = compute_reachability(ReachabilityConfig("brick", step=0.45, n_directions=2))
    on_ray = compute_reachability(config, backend="ray")
    assert local.computed.sum() == 5
    np.testing.assert_array_equal(local.code, on_ray.code)


@needs_ray
def test_an_unreachable_ray_address_is_refused_before_any_work(monkeypatch, tmp_path):
    from lfd.cli import app

    with pytest.raises(BackendError, match="no Ray cluster answers at 127.0.0.1:1"):
        BackendOptions("ray", workers=1, ray_address="127.0.0.1:1").validate()
    monkeypatch.setenv("RAY_ADDRESS", "no-port")
    with pytest.raises(InvalidInputError, match="expected HOST:PORT"):
        BackendOptions("ray").validate()
    out = tmp_path / "p.h5"
    res = CliRunner().invoke(app, ["collect", "pushes", "--object", "ball", "--surface", "wood", "--n", "1",
                                   "--backend", "ray", "--ray-address", "127.0.0.1:1", "--out", str(out)])
    assert res.exit_code == 2 and "no Ray cluster answers" in res.output and not out.exists()
