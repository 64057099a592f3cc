"""The local backend: one worker in this process, or spawned processes on this machine.

Each process builds its state once (``spec.setup``), takes tasks from a queue of its own, and sends
every result back as soon as it exists through a pipe of its own; the driver yields them. (A pipe per
worker, not one shared result queue: a worker killed while sending holds the shared queue's writer
lock forever and blocks every other worker; a broken pipe only loses that worker's message.) A process
that dies (killed, crashed) without reporting is replaced and its task rerun from where it stopped
(:meth:`TaskRun.rerun`); a Python exception in a task is reported, the other workers finish their
tasks, and the driver then raises :class:`BackendError`. A worker whose driver is gone stops by itself.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import queue as queue_mod
from collections.abc import Iterator, Sequence
from multiprocessing.connection import Connection, wait
from typing import Any

from lfd.parallel.backend import BackendError, BackendOptions, TaskRun, WorkerSpec


class InProcessWorker:
    """One worker in the driver process (no pickling; the state is built at the first task)."""

    def __init__(self, spec: WorkerSpec) -> None:
        self.spec = spec
        self.state: Any = None

    def imap(self, tasks: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        if self.state is None:
            self.state = self.spec.setup(self.spec.arg)
        for i, task in enumerate(tasks):
            for result in self.spec.work(self.state, task):
                yield i, result

    def close(self) -> None:
        if self.state is not None and self.spec.teardown is not None:
            self.spec.teardown(self.state)
        self.state = None


def _process_main(spec: WorkerSpec, slot: int, inbox: Any, results: Connection, parent: int) -> None:
    """Worker process ``slot``: build the state, run tasks ``(key, task)`` from its ``inbox`` until
    ``None``, sending ``(kind, slot, key, payload)`` messages through ``results``: result, done, error, exit."""
    import lfd  # noqa: F401  (MUJOCO_GL default before MuJoCo loads)

    def send(message: tuple) -> None:
        try:
            results.send(message)
        except (BrokenPipeError, EOFError, OSError):  # the driver is gone: nobody to tell
            raise SystemExit(0) from None

    state = None
    try:
        state = spec.setup(spec.arg)
        while True:
            if os.getppid() != parent:
                return  # the driver was killed: stop instead of computing into the void
            try:
                item = inbox.get(timeout=1.0)
            except queue_mod.Empty:
                continue
            if item is None:
                break
            key, task = item
            for result in spec.work(state, task):
                send(("result", slot, key, result))
            send(("done", slot, key, None))
    except SystemExit:
        raise
    except BaseException as exc:  # report and stop
        send(("error", slot, None, f"{type(exc).__name__}: {exc}"))
        raise
    finally:
        with contextlib.suppress(BrokenPipeError, EOFError, OSError):
            results.send(("exit", slot, None, None))
        results.close()
        if state is not None and spec.teardown is not None:
            spec.teardown(state)


class _Slot:
    """One worker process, its own task queue and result pipe, and the task it runs (the driver assigns
    tasks)."""

    def __init__(self, ctx: Any, spec: WorkerSpec, slot: int) -> None:
        self.inbox = ctx.Queue()
        self.results, sender = ctx.Pipe(duplex=False)
        self.proc = ctx.Process(target=_process_main, args=(spec, slot, self.inbox, sender, os.getpid()),
                                daemon=True)
        self.proc.start()
        sender.close()  # the worker holds the only write end: its death closes the pipe
        self.current: int | None = None
        self.exited = False  # reported its exit (after an error, or at the end)
        self.broken = False  # its pipe closed or broke: nothing more will come from it

    def close(self) -> None:
        self.inbox.close()
        self.results.close()


def _receive(slots: list[_Slot], timeout: float) -> list[tuple]:
    """The messages waiting on the slots' pipes (at most ``timeout`` s of waiting). A pipe whose worker
    died (possibly mid-message) is marked broken; the dead process is replaced by the caller."""
    readers = {id(s.results): s for s in slots if not s.broken}
    messages: list[tuple] = []
    for ready in wait([s.results for s in readers.values()], timeout=timeout):
        s = readers[id(ready)]
        try:
            messages.append(s.results.recv())
        except (EOFError, OSError, ValueError, TypeError, AttributeError, ImportError):
            s.broken = True  # closed, or a message cut short by the worker's death
    return messages


class ProcessWorkers:
    """``n`` spawned worker processes (spawn context: a clean interpreter, no forked MuJoCo/GL state).
    The driver hands each idle worker the next task, so it always knows what a lost worker was running."""

    def __init__(self, spec: WorkerSpec, options: BackendOptions, n: int) -> None:
        self.spec, self.options = spec, options
        self._mp = mp.get_context("spawn")
        self.slots = [_Slot(self._mp, spec, k) for k in range(n)]
        self.restarts = 0
        self.batch = 0
        self.clean = True

    def imap(self, tasks: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        self.batch += 1
        self.clean = False
        runs = {i: TaskRun(i, t) for i, t in enumerate(tasks)}
        attempt = dict.fromkeys(runs, 0)
        todo: list[tuple[int, Any]] = list(enumerate(tasks))  # (index, task to submit)

        def assign(k: int) -> None:
            s = self.slots[k]
            s.current = None
            if todo and not s.exited:
                i, t = todo.pop(0)
                s.current = i
                s.inbox.put(((self.batch, i, attempt[i]), t))

        for k in range(len(self.slots)):
            assign(k)
        error: str | None = None
        pending: list[tuple] = []
        while runs:
            if not pending:
                pending = _receive(self.slots, timeout=1.0)
            if not pending:
                for k in self._replace_lost(runs, attempt, todo):
                    assign(k)
                if all(s.exited for s in self.slots):
                    break  # every worker failed: nothing can finish the remaining tasks
                continue
            kind, k, key, payload = pending.pop(0)
            slot = self.slots[k]
            if kind == "error":
                error = payload
                if slot.current is not None:
                    runs.pop(slot.current, None)  # failed, not rerun: a Python error would fail again
                slot.current, slot.exited = None, True
                continue
            if kind == "exit":
                slot.exited = True
                continue
            batch, i, a = key
            current = batch == self.batch and i in runs and a == attempt[i]
            if kind == "result" and current and runs[i].accept(payload):
                yield i, payload
            elif kind == "done":
                if current:
                    runs.pop(i)
                assign(k)
        self.clean = not runs
        if error is not None:
            raise BackendError(f"a worker failed: {error}")
        if runs:
            raise BackendError(f"{len(runs)} task(s) not finished: every worker process stopped")

    def _replace_lost(self, runs: dict[int, TaskRun], attempt: dict[int, int],
                      todo: list[tuple[int, Any]]) -> list[int]:
        """Restart every worker that died without reporting; its task's rest goes first in ``todo``.
        Returns the restarted slots (idle, to be assigned)."""
        restarted = []
        for k, s in enumerate(self.slots):
            if s.broken and not s.exited and s.proc.is_alive():  # its messages can no longer be read
                s.proc.terminate()
                s.proc.join(timeout=5)
            if s.exited or s.proc.is_alive():
                continue
            why = f"worker process {s.proc.pid} died (exit code {s.proc.exitcode})"
            self.restarts += 1
            if self.restarts > self.options.max_retries * len(self.slots):
                raise BackendError(f"{why}; {self.restarts} worker processes lost, giving up")
            i = s.current
            s.close()
            self.slots[k] = _Slot(self._mp, self.spec, k)
            restarted.append(k)
            if i is None or i not in runs:
                continue
            rest = runs[i].rerun(self.spec, self.options.max_retries, why)
            if rest is None:
                runs.pop(i)
                continue
            attempt[i] += 1
            todo.insert(0, (i, rest))
        return restarted

    def close(self) -> None:
        alive = [s for s in self.slots if s.proc.is_alive()]
        if self.clean:
            for s in alive:
                s.inbox.put(None)
        for s in alive:
            s.proc.join(timeout=10 if self.clean else 0.1)
            if s.proc.is_alive():
                s.proc.terminate()
                s.proc.join(timeout=5)
        for s in self.slots:
            s.close()


__all__ = ["InProcessWorker", "ProcessWorkers"]
