"""Videos and pictures of episodes: an observer that streams a camera's frames into an H.264 MP4 during a
motion (:class:`StreamingVideo`, through :class:`lfd.viz.mp4.H264Writer`), and PNG snapshots."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from lfd.errors import DataFileError
from lfd.sim.cell import Cell
from lfd.viz.mp4 import H264Writer


class StreamingVideo:
    """An observer that streams one camera's view into an H.264 MP4 while a motion runs (the one video writer
    of every stage): every ``1 / (fps * control_dt)``-th control step's frame goes straight into the file, so a
    build of minutes of simulated time needs no memory for frames. ``speed`` > 1 makes a time-lapse (a frame every
    ``speed / fps`` simulated seconds, played at ``fps``): rendering is the costly part (software OpenGL renders a
    480x360 frame in tens of milliseconds). Use as the ``observer`` of a motion::

        video = StreamingVideo(cell, "run/video.mp4", camera="front")
        video.snapshot()                         # the first frame now
        move_to_joints(arm, q, observer=video)
        video.close()                            # -> Path (None when no frame was grabbed)
    """

    def __init__(self, cell: Cell, path: str | Path, camera: str = "front", width: int = 480, height: int = 360,
                 fps: float = 20.0, control_dt: float = 0.01, speed: float = 1.0) -> None:
        cell.camera_id(camera)
        self.cell, self.camera, self.width, self.height, self.path = cell, camera, width, height, Path(path)
        self.every = max(1, int(round(speed / (fps * control_dt))))
        self._count = 0
        self._writer: H264Writer | None = H264Writer(self.path, fps=fps)

    def __call__(self, cell: Cell) -> None:
        if self._count % self.every == 0:
            self.snapshot()
        self._count += 1

    def snapshot(self) -> None:
        """Grab one frame now (e.g. the first and last frame of an episode)."""
        if self._writer is not None:
            self._writer.write(self.cell.render_rgb(self.camera, self.width, self.height))

    def close(self) -> Path | None:
        """Finish the file and return its path (None when no frame was grabbed)."""
        writer, self._writer = self._writer, None
        return writer.close() if writer is not None else None


def write_mp4(path: str | Path, frames: Sequence[np.ndarray], fps: float) -> Path:
    """Write RGB frames (H, W, 3) uint8 to an H.264 MP4 file."""
    path = Path(path)
    if len(frames) == 0:
        raise DataFileError(f"no frames to write to {path}")
    with H264Writer(path, fps=fps) as writer:
        for frame in frames:
            writer.write(frame)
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
    "save_png",
    "write_mp4",
]
