"""Figures and videos."""

from lfd.viz.video import VideoRecorder, save_png, write_mp4

__all__ = [
    "VideoRecorder",
    "save_png",
    "write_mp4",
]
