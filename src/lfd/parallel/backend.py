"""The backend-neutral part: which backend, how a worker is built and what it runs.

A :class:`WorkerSpec` says how one worker builds its expensive state once (``setup(arg)``, e.g. a
MuJoCo cell) and runs a task on it (``work(state, task)`` yields the task's results in order). A
:class:`WorkerPool` runs a list of tasks over ``workers`` such workers on the chosen backend and
yields ``(task index, result)`` as results finish, so that the driver process alone writes outputs.

The callables must be module-level functions (the local backend pickles them by name into spawned
processes; Ray pickles them with cloudpickle). Results must be picklable.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from lfd.errors import InvalidInputError, LfdError
from lfd.validation import check_choice

#: The backends every ``--backend`` option accepts.
BACKENDS = ("local", "ray")
#: What ``--backend ray`` without Ray installed tells the user.
RAY_INSTALL_HINT = 'pip install -e ".[cluster]"  (or: pip install "ray>=2.40")'


class BackendError(LfdError):
    """A backend is unavailable (Ray not installed, cluster unreachable) or a worker failed."""


@dataclass(frozen=True)
class BackendOptions:
    """Where tasks run: ``backend`` local (this machine's processes) or ray (actors on a Ray cluster),
    ``workers`` workers (local: 1 = in this process; ray: actors of 1 CPU each), and for Ray the
    cluster ``ray_address`` (default: ``$RAY_ADDRESS``, else a local Ray with ``workers`` CPUs).
    ``max_retries``: how often one task is rerun after its worker was lost before giving up."""

    backend: str = "local"
    workers: int = 1
    ray_address: str | None = None
    max_retries: int = 3

    def validate(self) -> BackendOptions:
        """Check the options before any work (and that Ray can be imported, for ``ray``)."""
        check_choice(self.backend, BACKENDS, "backend")
        if self.workers < 1:
            raise InvalidInputError(f"workers must be >= 1, got {self.workers}")
        if self.max_retries < 0:
            raise InvalidInputError(f"max_retries must be >= 0, got {self.max_retries}")
        if self.ray_address is not None and self.backend != "ray":
            raise InvalidInputError("--ray-address needs --backend ray")
        if self.backend == "ray":
            require_ray()
            address = self.address()
            if address:
                check_reachable(address)
        return self

    def address(self) -> str | None:
        """The Ray cluster to join: ``ray_address``, else ``$RAY_ADDRESS``, else None (start a local Ray)."""
        return self.ray_address or os.environ.get("RAY_ADDRESS") or None

    def describe(self) -> dict[str, Any]:
        """The options as recorded in a ``metrics.json``."""
        return {"backend": self.backend, "workers": self.workers,
                "ray_address": self.address() if self.backend == "ray" else None}


def check_reachable(address: str, timeout_s: float = 5.0) -> None:
    """Refuse a Ray address ``host:port`` (or ``ray://host:port``) nothing answers on within ``timeout_s``
    (``ray.init`` would wait for minutes); ``auto`` / ``local`` are left to Ray."""
    import socket

    if address in ("auto", "local"):
        return
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not port.isdigit():
        raise InvalidInputError(f"Ray address '{address}': expected HOST:PORT (e.g. 10.0.0.1:6379), auto or local")
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as exc:
        raise BackendError(f"no Ray cluster answers at {address} ({exc}); start one with `ray start --head` "
                           "or check --ray-address / $RAY_ADDRESS") from None


def require_ray() -> Any:
    """The ``ray`` module, or :class:`BackendError` saying how to install it."""
    try:
        import ray
    except ImportError:
        raise BackendError(f"--backend ray needs Ray, which is not installed: {RAY_INSTALL_HINT}") from None
    return ray


@dataclass(frozen=True)
class WorkerSpec:
    """How a worker is built and what it runs (module-level callables, see the module doc).

    - ``setup(arg) -> state``: once per worker (e.g. load a cell);
    - ``work(state, task) -> iterable of results``: one task, its results in order;
    - ``teardown(state)``: when the worker stops (optional);
    - ``resume(task, n_received, last_result) -> task | None``: the rest of a task whose worker was lost
      after the driver received ``n_received`` results, the last being ``last_result`` (None: nothing
      left). Without it the whole task is rerun and the results already received are skipped (tasks
      must then be deterministic).
    """

    setup: Callable[[Any], Any]
    work: Callable[[Any, Any], Iterable[Any]]
    arg: Any = None
    teardown: Callable[[Any], None] | None = None
    resume: Callable[[Any, int, Any], Any] | None = None


@dataclass
class TaskRun:
    """Driver-side book-keeping of one task: how many results were received (and the last one), how
    many of a rerun's results to skip, and how often it was rerun after a lost worker."""

    index: int
    task: Any
    received: int = 0
    last: Any = None
    skip: int = 0
    retries: int = 0

    def accept(self, result: Any) -> bool:
        """Count a result from the worker; False if it repeats one already received (a rerun's skip)."""
        if self.skip > 0:
            self.skip -= 1
            return False
        self.received += 1
        self.last = result
        return True

    def rerun(self, spec: WorkerSpec, max_retries: int, why: str) -> Any:
        """The task to submit after its worker was lost (None: nothing is left to do); sets how many of
        its results to skip. Raises :class:`BackendError` after ``max_retries`` reruns."""
        self.retries += 1
        if self.retries > max_retries:
            raise BackendError(f"task {self.index} lost its worker {self.retries} times (last: {why}); giving up")
        if spec.resume is None or self.received == 0:
            self.skip = self.received
            return self.task
        self.task = spec.resume(self.task, self.received, self.last)
        self.received, self.last, self.skip = 0, None, 0  # counted from the rest on
        return self.task


class Workers(Protocol):
    """The interface every backend implements (:class:`~lfd.parallel.local.InProcessWorker`,
    :class:`~lfd.parallel.local.ProcessWorkers`, :class:`~lfd.parallel.ray_backend.RayWorkers`).

    A backend is built with ``(spec, options, n)``: ``n`` workers of one :class:`WorkerSpec`, each running
    ``spec.setup(spec.arg)`` once. It must keep these promises, which :class:`WorkerPool` relies on:

    - :meth:`imap` runs every task once and yields ``(index into tasks, result)`` as results arrive, a task's
      results in their order; several calls may follow on the same workers (their state kept).
    - A task whose worker is lost is rerun through :meth:`TaskRun.rerun` (resumed, or rerun with the results
      already yielded skipped), at most ``options.max_retries`` times, then :class:`BackendError`.
    - An exception raised by ``spec.work`` ends :meth:`imap`: in the driver's process as itself, from another
      process or node as :class:`BackendError` carrying its type and message.
    - :meth:`close` stops the workers (running ``spec.teardown``) and may be called more than once.
    """

    def imap(self, tasks: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Run ``tasks``; yield ``(task index, result)`` as results arrive."""
        ...

    def close(self) -> None:
        """Stop the workers."""
        ...


def make_workers(spec: WorkerSpec, options: BackendOptions, n: int) -> Workers:
    """``n`` workers of ``spec`` on ``options.backend``: ``local`` runs one worker in this process and more as
    spawned processes; ``ray`` runs Ray actors (a local Ray, or the cluster at ``options.address()``)."""
    if options.backend == "ray":
        from lfd.parallel.ray_backend import RayWorkers

        return RayWorkers(spec, options, n)
    from lfd.parallel.local import InProcessWorker, ProcessWorkers

    return InProcessWorker(spec) if n == 1 else ProcessWorkers(spec, options, n)


class WorkerPool:
    """Workers of one :class:`WorkerSpec` on one backend; use as a context manager::

        with WorkerPool(spec, BackendOptions("ray", workers=2)) as pool:
            for index, result in pool.imap(tasks):
                write(result)          # the driver alone writes

    Workers start at the first :meth:`imap` with tasks (at most one per task) and stay alive, with
    their state, until the pool closes.
    """

    def __init__(self, spec: WorkerSpec, options: BackendOptions) -> None:
        self.spec = spec
        self.options = options.validate()
        self._impl: Workers | None = None

    def imap(self, tasks: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Run ``tasks``; yield ``(index into tasks, result)`` as results arrive (in order within a task).
        A task whose worker is lost (process killed, node gone) is rerun from where it stopped."""
        if not tasks:
            return
        if self._impl is None:
            self._impl = make_workers(self.spec, self.options, min(self.options.workers, len(tasks)))
        yield from self._impl.imap(tasks)

    def close(self) -> None:
        """Stop the workers (and a local Ray this pool started)."""
        if self._impl is not None:
            impl, self._impl = self._impl, None
            impl.close()

    def __enter__(self) -> WorkerPool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def run_tasks(spec: WorkerSpec, tasks: Sequence[Any], options: BackendOptions) -> list[tuple[int, Any]]:
    """All ``(task index, result)`` pairs of ``tasks``, in arrival order (a pool for one batch)."""
    with WorkerPool(spec, options) as pool:
        return list(pool.imap(tasks))


__all__ = [
    "BACKENDS",
    "RAY_INSTALL_HINT",
    "BackendError",
    "BackendOptions",
    "TaskRun",
    "WorkerPool",
    "WorkerSpec",
    "Workers",
    "check_reachable",
    "make_workers",
    "require_ray",
    "run_tasks",
]
