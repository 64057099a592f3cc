"""The Ray backend: one Ray actor per worker, each holding its state (e.g. a MuJoCo cell) for its life.

The driver joins the cluster at ``--ray-address`` / ``$RAY_ADDRESS``, or starts a local Ray with
``workers`` CPUs (and stops it again at the end). Each actor (1 CPU) is handed one task at a time and
returns its results one by one (``step``), so the driver receives every result as soon as it exists
and alone writes the output. An actor that is lost (process killed, node gone:
``ray.exceptions.RayActorError``) is replaced by a new one and its task resubmitted from where it
stopped; a Python exception in a task retires that actor and is raised (as :class:`BackendError`)
once the other actors have finished their tasks.
"""

from __future__ import annotations

import contextlib
import logging
import os
import socket
from collections.abc import Iterator, Sequence
from typing import Any

from lfd.parallel.backend import BackendError, BackendOptions, TaskRun, WorkerSpec, require_ray

#: Object store of a local Ray started here [bytes] (results are small; the machine is shared).
LOCAL_OBJECT_STORE_BYTES = 256 * 1024**2


class _ActorBody:
    """What each Ray actor runs: the worker state, and the task it is working through."""

    def __init__(self, spec: WorkerSpec) -> None:
        import lfd  # noqa: F401  (MUJOCO_GL default before MuJoCo loads)

        self.spec = spec
        self.state = spec.setup(spec.arg)
        self.results: Iterator[Any] | None = None

    def step(self, new_task: bool, task: Any) -> tuple[bool, Any]:
        """Start ``task`` (if ``new_task``) and return ``(False, its next result)``, or ``(True, None)``
        when the task has no more results."""
        if new_task:
            self.results = iter(self.spec.work(self.state, task))
        if self.results is None:
            return True, None
        try:
            return False, next(self.results)
        except StopIteration:
            self.results = None
            return True, None

    def where(self) -> tuple[str, int]:
        """Host name and process id of this actor."""
        return socket.gethostname(), os.getpid()

    def close(self) -> None:
        if self.spec.teardown is not None:
            self.spec.teardown(self.state)


def _short(exc: BaseException) -> str:
    """A one-line description of a Ray error (the remote exception, not its whole traceback)."""
    cause = getattr(exc, "cause", None)
    if isinstance(cause, BaseException):
        return f"{type(cause).__name__}: {cause}"
    lines = [ln for ln in str(exc).strip().splitlines() if ln.strip()]
    return f"{type(exc).__name__}: {lines[-1] if lines else ''}"[:500]


class RayWorkers:
    """``n`` actors of one :class:`WorkerSpec` on a Ray cluster (joined or started here)."""

    def __init__(self, spec: WorkerSpec, options: BackendOptions, n: int) -> None:
        self.ray = ray = require_ray()
        self.spec, self.options = spec, options
        self.started_ray = False
        if not ray.is_initialized():
            address = options.address()
            try:
                if address:
                    ray.init(address=address, logging_level=logging.WARNING)
                else:
                    # "local": a new Ray of our own, never a cluster left running on this machine by `ray start`
                    ray.init(address="local", num_cpus=options.workers, include_dashboard=False,
                             logging_level=logging.WARNING, object_store_memory=LOCAL_OBJECT_STORE_BYTES)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                where = f"the Ray cluster at {address}" if address else "a local Ray"
                raise BackendError(f"could not start or join {where}: {exc}") from None
            self.started_ray = True
        self.actor_class = ray.remote(num_cpus=1, max_restarts=0)(_ActorBody)
        self.actors: list[Any] = [self.actor_class.remote(spec) for _ in range(n)]
        self.restarts = 0

    def _kill(self, actor: Any) -> None:
        with contextlib.suppress(Exception):  # already gone
            self.ray.kill(actor, no_restart=True)

    def imap(self, tasks: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        ray = self.ray
        lost_errors = (ray.exceptions.RayActorError,)
        runs = {i: TaskRun(i, t) for i, t in enumerate(tasks)}
        todo: list[tuple[int, Any]] = list(enumerate(tasks))
        current: list[int | None] = [None] * len(self.actors)
        pending: dict[Any, int] = {}  # object ref -> actor slot
        error: str | None = None

        def submit(k: int, new_task: bool, task: Any = None) -> None:
            pending[self.actors[k].step.remote(new_task, task)] = k

        def assign(k: int) -> None:
            current[k] = None
            if todo and self.actors[k] is not None:
                i, t = todo.pop(0)
                current[k] = i
                submit(k, True, t)

        for k in range(len(self.actors)):
            assign(k)
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            ref = ready[0]
            k = pending.pop(ref)
            i = current[k]
            assert i is not None
            try:
                finished, result = ray.get(ref)
            except lost_errors as exc:  # the actor (its process or node) is gone: a new one reruns the rest
                why = _short(exc)
                self.restarts += 1
                if self.restarts > self.options.max_retries * len(self.actors):
                    raise BackendError(f"{self.restarts} Ray actors lost, giving up (last: {why})") from None
                self._kill(self.actors[k])
                self.actors[k] = self.actor_class.remote(self.spec)
                rest = runs[i].rerun(self.spec, self.options.max_retries, why)
                if rest is None:
                    runs.pop(i)
                    assign(k)
                else:
                    submit(k, True, rest)
                continue
            except ray.exceptions.RayTaskError as exc:  # a Python error in the task: retire this actor
                error = error or _short(exc)
                runs.pop(i, None)
                self._kill(self.actors[k])
                self.actors[k] = None
                current[k] = None
                continue
            if finished:
                runs.pop(i)
                assign(k)
                continue
            submit(k, False)  # the actor works on the next result while the driver handles this one
            if runs[i].accept(result):
                yield i, result
        if error is not None:
            raise BackendError(f"a worker failed: {error}")
        if runs:
            raise BackendError(f"{len(runs)} task(s) not finished: every Ray actor failed")

    def where(self) -> list[tuple[str, int]]:
        """(host, pid) of every live actor (for logs and tests)."""
        return self.ray.get([a.where.remote() for a in self.actors if a is not None])

    def close(self) -> None:
        ray = self.ray
        live = [a for a in self.actors if a is not None]
        with contextlib.suppress(Exception):  # a lost or stuck actor: it is killed below anyway
            ray.get([a.close.remote() for a in live], timeout=30)
        for a in live:
            self._kill(a)
        self.actors = []
        if self.started_ray:
            ray.shutdown()


__all__ = ["LOCAL_OBJECT_STORE_BYTES", "RayWorkers"]
