"""The local backend survives a worker killed in the middle of sending a result: the other workers
keep delivering (no shared lock or stream left half-written) and the lost task is rerun."""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import pytest

from lfd.parallel import BackendOptions, WorkerSpec, run_tasks

BIG = 4_000_000  # bytes per result: sending one takes long enough to be killed in the middle


def _setup(arg: dict) -> dict:
    return dict(arg)


def _work(state: dict, task: int):
    """Yields two big results per task; the first worker to start task 1's second result kills its
    own process 2 ms later, from another thread, while the result is being sent (once)."""
    for j in range(2):
        marker = Path(state["marker"])
        if task == 1 and j == 1 and not marker.exists():
            marker.write_text(str(os.getpid()))
            threading.Timer(0.002, os._exit, args=(1,)).start()
        yield task, j, bytes([task % 256]) * BIG


@pytest.fixture
def alarm():
    def fail(*_):
        raise TimeoutError("the driver waited forever on its workers")
    old = signal.signal(signal.SIGALRM, fail)
    signal.alarm(90)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


def test_a_worker_killed_while_sending_does_not_block_the_others(tmp_path, alarm):
    spec = WorkerSpec(_setup, _work, {"marker": str(tmp_path / "killed")})
    t0 = time.perf_counter()
    got = [(i, t, j, len(b), b[:1]) for i, (t, j, b) in run_tasks(spec, list(range(6)),
                                                                    BackendOptions("local", workers=2))]
    assert (tmp_path / "killed").exists()  # a worker really died while sending
    assert sorted((i, j) for i, _, j, _, _ in got) == [(i, j) for i in range(6) for j in range(2)]
    assert all(n == BIG and b == bytes([t % 256]) for _, t, _, n, b in got)  # no message cut or mixed
    assert time.perf_counter() - t0 < 80
