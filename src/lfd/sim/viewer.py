"""Watching a run live: MuJoCo's passive viewer as an observer of the motions, paced to real time.

The viewer is a window, so it needs a display (``DISPLAY`` or ``WAYLAND_DISPLAY``) and MuJoCo's GLFW backend:
with ``MUJOCO_GL=egl`` or ``osmesa`` (lfd's default on a headless machine) a window cannot open.
:func:`viewer_unavailable` says why before any work starts; :class:`LiveViewer` is called with the cell after
every control step, like the video observers, and keeps the simulation no faster than the wall clock.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from typing import Any

from lfd.errors import InvalidInputError
from lfd.sim.cell import Cell

#: What observers of a motion are: called with the cell after every control step.
Observer = Callable[[Cell], None]


def viewer_unavailable() -> str | None:
    """Why the viewer cannot open here (None when it can)."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return "no display is configured (DISPLAY is not set): run on a desktop, or under Xvfb"
    backend = os.environ.get("MUJOCO_GL", "glfw").lower()
    if backend in ("egl", "osmesa"):
        return f"MUJOCO_GL={backend} renders off screen only; unset it (or set MUJOCO_GL=glfw) to open a window"
    return None


def check_viewer(option: str = "--viewer") -> None:
    """Refuse the viewer option before any work, saying why it cannot open."""
    reason = viewer_unavailable()
    if reason:
        raise InvalidInputError(f"{option}: the MuJoCo viewer needs a display; {reason}")


class LiveViewer:
    """MuJoCo's passive viewer on a cell, synced every ``every`` control steps and paced to real time (``speed``
    simulated seconds per wall second). Closing the window stops the syncing, not the run."""

    def __init__(self, cell: Cell, *, every: int = 4, speed: float = 1.0) -> None:
        import threading

        import mujoco.viewer

        check_viewer()
        self.cell, self.every, self.speed = cell, max(1, int(every)), float(speed)
        before = set(threading.enumerate())
        self._handle: Any = mujoco.viewer.launch_passive(cell.model, cell.data, show_left_ui=False,
                                                         show_right_ui=False)
        # the viewer's own (daemon) thread: joined on close, for a thread still tearing its window down when the
        # interpreter exits crashes the process (a segmentation fault after the run succeeded)
        self._threads = [t for t in threading.enumerate() if t not in before]
        self._count = 0
        self._t0 = (time.perf_counter(), cell.time)

    @property
    def running(self) -> bool:
        return self._handle is not None and bool(self._handle.is_running())

    def __call__(self, cell: Cell) -> None:
        self._count += 1
        if self._count % self.every or not self.running:
            return
        ahead = (cell.time - self._t0[1]) / self.speed - (time.perf_counter() - self._t0[0])
        if ahead > 0:
            time.sleep(min(ahead, 0.5))
        self._handle.sync()

    def close(self) -> None:
        """Close the window and wait (up to 5 s) until the viewer's thread has let go of the model: the cell may
        be freed right after (freeing it under a still-rendering viewer crashes the process)."""
        if self._handle is not None:
            handle, self._handle = self._handle, None
            handle.close()
            deadline = time.perf_counter() + 5.0
            while handle.is_running() and time.perf_counter() < deadline:
                time.sleep(0.02)
            for thread in self._threads:
                thread.join(timeout=max(0.1, deadline + 5.0 - time.perf_counter()))
            time.sleep(0.2)  # the render thread's last frame


def chain(*observers: Observer | None) -> Observer | None:
    """One observer calling each given one in turn (None entries skipped; None when none is left)."""
    live = [o for o in observers if o is not None]
    if not live:
        return None
    if len(live) == 1:
        return live[0]

    def call_all(cell: Cell) -> None:
        for o in live:
            o(cell)

    return call_all


__all__ = ["LiveViewer", "Observer", "chain", "check_viewer", "viewer_unavailable"]
