"""H.264 MP4 files that browsers, GitHub and editors play: a streaming writer and a probe.

Frames go straight to an ``ffmpeg`` process (the binary the ``imageio-ffmpeg`` package ships), encoded with
libx264 in ``yuv420p`` and ``+faststart`` (the index first, so a page can play the file while it loads).
Nothing is held in memory, so a long build can be recorded frame by frame. Sizes are rounded down to even
numbers (yuv420p needs them): a frame of another size is refused rather than silently rescaled.
"""

from __future__ import annotations

import re
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import DataFileError, InvalidInputError


def ffmpeg_exe() -> str:
    """Path of the ffmpeg binary shipped by ``imageio-ffmpeg``."""
    import imageio_ffmpeg

    return str(imageio_ffmpeg.get_ffmpeg_exe())


class H264Writer:
    """Stream RGB frames (H, W, 3) uint8 into an H.264 MP4 at ``path``; use as a context manager::

        with H264Writer("build.mp4", fps=25) as video:
            for frame in frames:
                video.write(frame)

    The size is taken from the first frame (cropped to even width and height). The file is written to a
    temporary name and renamed on :meth:`close`, so a crash leaves no half-written video under ``path``.
    """

    def __init__(self, path: str | Path, *, fps: float = 25.0, crf: int = 23) -> None:
        if not fps > 0:
            raise InvalidInputError(f"fps: expected a positive frame rate, got {fps}")
        self.path, self.fps, self.crf = Path(path), float(fps), int(crf)
        self.frames = 0
        self._size: tuple[int, int] | None = None
        self._gen: Any = None
        self._tmp = self.path.with_name(f".{self.path.stem}.partial{self.path.suffix}")

    def _open(self, width: int, height: int) -> None:
        import imageio_ffmpeg

        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._size = (width, height)
        self._gen = imageio_ffmpeg.write_frames(
            str(self._tmp), (width, height), fps=self.fps, codec="libx264", pix_fmt_in="rgb24",
            pix_fmt_out="yuv420p", macro_block_size=2, ffmpeg_log_level="error",
            output_params=["-crf", str(self.crf), "-movflags", "+faststart"])
        self._gen.send(None)

    def write(self, frame: np.ndarray) -> None:
        """Append one RGB frame (H, W, 3) uint8."""
        f = np.asarray(frame)
        if f.ndim != 3 or f.shape[2] != 3:
            raise InvalidInputError(f"video frame: expected an RGB image (H, W, 3), got shape {f.shape}")
        h, w = f.shape[0] - f.shape[0] % 2, f.shape[1] - f.shape[1] % 2
        if self._size is None:
            self._open(w, h)
        elif (w, h) != self._size:
            raise InvalidInputError(f"video frame: expected {self._size[0]}x{self._size[1]} like the first frame, "
                                    f"got {w}x{h}")
        self._gen.send(np.ascontiguousarray(f[:h, :w], dtype=np.uint8))
        self.frames += 1

    def close(self) -> Path | None:
        """Finish the file; returns its path (None when no frame was written: no file is made)."""
        if self._gen is None:
            return None
        gen, self._gen = self._gen, None
        gen.close()
        self._tmp.replace(self.path)
        return self.path

    def abort(self) -> None:
        """Stop without keeping the partial video."""
        if self._gen is not None:
            gen, self._gen = self._gen, None
            gen.close()
        self._tmp.unlink(missing_ok=True)

    def __enter__(self) -> H264Writer:
        return self

    def __exit__(self, exc_type: object, *rest: object) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


@dataclass(frozen=True)
class VideoInfo:
    """What a video file holds: ``codec`` (e.g. ``h264``), ``frames``, ``width`` x ``height`` [px], ``fps``."""

    codec: str
    frames: int
    width: int
    height: int
    fps: float


def probe_video(path: str | Path) -> VideoInfo:
    """Codec, size, rate and decoded frame count of the first video stream of ``path`` (decodes the file).

    Raises:
        DataFileError: the file is missing or holds no readable video stream.
    """
    p = Path(path)
    if not p.is_file():
        raise DataFileError(f"{p}: video not found")
    res = subprocess.run([ffmpeg_exe(), "-hide_banner", "-i", str(p), "-map", "0:v:0", "-f", "null", "-"],
                         capture_output=True, text=True, check=False)
    stream = re.search(r"Stream #\S+.*?Video: (\w+).*?, (\d+)x(\d+).*?, ([\d.]+) fps", res.stderr)
    counts = re.findall(r"frame=\s*(\d+)", res.stderr)
    if res.returncode != 0 or stream is None or not counts:
        raise DataFileError(f"{p}: no readable video stream ({res.stderr.strip().splitlines()[-1:]})")
    return VideoInfo(codec=stream.group(1), frames=int(counts[-1]), width=int(stream.group(2)),
                     height=int(stream.group(3)), fps=float(stream.group(4)))


__all__ = ["H264Writer", "VideoInfo", "ffmpeg_exe", "probe_video"]
