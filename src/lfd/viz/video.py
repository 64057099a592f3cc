"""MP4 videos of episodes: observers that grab camera frames during a motion (kept in memory, or
streamed straight into the file for long episodes)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import cv2
import numpy as np

from lfd.errors import DataFileError
from lfd.sim.cell import Cell


class VideoRecorder:
    """Collects RGB frames from one camera every ``every`` control steps; :meth:`save` writes MP4.

    Use as the ``observer`` of a motion primitive (it is callable with the cell)::

        rec = VideoRecorder(cell, "front", fps=25, control_dt=0.01)
        move_to_joints(arm, q, observer=rec)
        rec.save("episode.mp4")
    """

    def __init__(self, cell: Cell, camera: str, *, width: int = 640, height: int = 480, fps: float = 25.0,
                 control_dt: float = 0.01) -> None:
        cell.camera_id(camera)
        self.cell, self.camera, self.width, self.height, self.fps = cell, camera, width, height, fps
        self.every = max(1, int(round(1.0 / (fps * control_dt))))
        self.frames: list[np.ndarray] = []
        self._count = 0

    def __call__(self, cell: Cell) -> None:
        if self._count % self.every == 0:
            self.frames.append(cell.render_rgb(self.camera, self.width, self.height))
        self._count += 1

    def snapshot(self) -> None:
        """Grab one frame now (e.g. the first and last frame of an episode)."""
        self.frames.append(self.cell.render_rgb(self.camera, self.width, self.height))

    def save(self, path: str | Path) -> Path:
        """Write the frames as an MP4 (mp4v codec) and return the path."""
        return write_mp4(path, self.frames, self.fps)


class StreamingVideo:
    """An observer that writes every ``1 / (fps * control_dt)``-th control step's front-camera frame straight
    into an MP4 (a build is minutes of simulated time: keeping the frames in memory would take gigabytes)."""

    def __init__(self, cell: Cell, path: str | Path, camera: str = "front", width: int = 480, height: int = 360,
                 fps: float = 20.0, control_dt: float = 0.01) -> None:
        self.cell, self.camera, self.width, self.height, self.path = cell, camera, width, height, Path(path)
        self.every = max(1, int(round(1.0 / (fps * control_dt))))
        self._count = 0
        fourcc = cv2.VideoWriter.fourcc(*"mp4v")
        self._writer: Any = cv2.VideoWriter(str(self.path), fourcc, fps, (width, height))

    def __call__(self, cell: Cell) -> None:
        if self._count % self.every == 0 and self._writer is not None:
            frame = cell.render_rgb(self.camera, self.width, self.height)
            self._writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
        self._count += 1

    def close(self) -> Path:
        """Finish the file and return its path."""
        if self._writer is not None:
            self._writer.release()
            self._writer = None
        return self.path


def write_mp4(path: str | Path, frames: list[np.ndarray], fps: float) -> Path:
    """Write RGB frames (H, W, 3) uint8 to an MP4 file."""
    path = Path(path)
    if not frames:
        raise DataFileError(f"no frames to write to {path}")
    path.parent.mkdir(parents=True, exist_ok=True)
    h, w = frames[0].shape[:2]
    fourcc = cv2.VideoWriter_fourcc(*"mp4v")  # type: ignore[attr-defined]
    writer = cv2.VideoWriter(str(path), fourcc, float(fps), (w, h))
    if not writer.isOpened():
        raise DataFileError(f"cannot open a video writer for {path}")
    for frame in frames:
        writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    writer.release()
    return path


def save_png(path: str | Path, image: np.ndarray) -> Path:
    """Write an RGB (H, W, 3) or grey (H, W) uint8 image as PNG."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    img = cv2.cvtColor(image, cv2.COLOR_RGB2BGR) if image.ndim == 3 else image
    if not cv2.imwrite(str(path), img):
        raise DataFileError(f"cannot write image {path}")
    return path


__all__ = [
    "StreamingVideo",
    "VideoRecorder",
    "save_png",
    "write_mp4",
]
