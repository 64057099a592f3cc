"""Figures, videos (H.264 MP4) and report pages."""

from lfd.viz.video import StreamingVideo, save_png, write_mp4

__all__ = [
    "StreamingVideo",
    "save_png",
    "write_mp4",
]
