"""Progress and the closing summary of every command, in a terminal and in a log alike.

In a terminal a command shows a rich progress bar that disappears when it ends. When the output goes to a file
or a pipe (``> run.log``, ``nohup``, CI) a bar would print nothing until its last line, so each finished item
is one plain line instead: ``[12/150] brick on wood: 8.1 s elapsed, about 93 s left``. Every command ends with
one ``wrote:`` line naming its outputs.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from rich.console import Console


def is_terminal(console: Console | None = None) -> bool:
    """Whether the output is an interactive terminal (a bar can redraw itself)."""
    return (console or Console()).is_terminal


class ProgressReport:
    """Callable ``report(done, total=None, text=None)``: ``done`` items of ``total`` finished, ``text`` the
    current item's description (kept until the next one)."""

    def __init__(self, description: str, total: int | None, console: Console, bar: Any = None) -> None:
        self.description, self.total, self.console, self._bar = description, total, console, bar
        self._task = bar.add_task(description, total=total) if bar is not None else None
        self._done = -1
        self._t0 = time.perf_counter()

    def __call__(self, done: int, total: int | None = None, text: str | None = None) -> None:
        if total is not None:
            self.total = total
        if text is not None:
            self.description = text
        if self._bar is not None:
            self._bar.update(self._task, completed=done, total=self.total, description=self.description)
            return
        if done == self._done:
            return
        self._done = done
        self.console.print(self.line(done), highlight=False, soft_wrap=True)

    def line(self, done: int) -> str:
        """The log line for ``done`` finished items: count, description, elapsed and remaining time."""
        elapsed = time.perf_counter() - self._t0
        count = f"[{done}/{self.total}]" if self.total else f"[{done}]"
        eta = ""
        if self.total and 0 < done < self.total:
            eta = f", about {elapsed / done * (self.total - done):.0f} s left"
        return f"{count} {self.description}: {elapsed:.1f} s elapsed{eta}"

    def print(self, message: str) -> None:
        """A message above the bar (or a plain line in a log)."""
        self.console.print(message, highlight=False, soft_wrap=True)


@contextmanager
def progress(description: str, total: int | None = None, *, console: Console | None = None
             ) -> Iterator[ProgressReport]:
    """A progress reporter for ``total`` items (None: unknown): a transient bar in a terminal, else a line per
    finished item."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    console = console or Console()
    if not console.is_terminal:
        yield ProgressReport(description, total, console)
        return
    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                  console=console, transient=True) as bar:
        yield ProgressReport(description, total, console, bar)


def print_wrote(paths: Iterable[str | Path | None], *, console: Console | None = None) -> str:
    """Print the one closing ``wrote: a, b, c`` line of a command (None entries are skipped) and return it."""
    names = [str(p) for p in paths if p is not None]
    line = "wrote: " + (", ".join(names) if names else "nothing")
    if console is None:
        print(line, file=sys.stdout, flush=True)
    else:
        console.print(line, highlight=False, soft_wrap=True)
    return line


__all__ = ["ProgressReport", "is_terminal", "print_wrote", "progress"]
