"""A run's report page: one static ``report.html`` in the output folder, opened from disk (no server).

It shows the headline figures as a table, every picture inline and every video playable, each with the
command line that made it. Media are linked by paths relative to the page, so the folder can be moved or
copied whole. A small script in the page counts the pictures and videos that loaded and writes the count
into the element ``#media-status`` (the browser test reads it; a person sees which file is broken).
"""

from __future__ import annotations

import html
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lfd.atomic import atomic_write

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".gif", ".svg")
VIDEO_SUFFIXES = (".mp4", ".webm")


@dataclass(frozen=True)
class ReportMedia:
    """One picture or video of the page: ``path`` (absolute or relative to the page's folder), a caption,
    and the command line that wrote it ("" when it is the page's own command)."""

    path: Path
    caption: str = ""
    command: str = ""

    @property
    def is_video(self) -> bool:
        return self.path.suffix.lower() in VIDEO_SUFFIXES


def find_media(folder: str | Path) -> list[ReportMedia]:
    """Every picture and video below ``folder`` (sorted by path), captioned by its relative path."""
    root = Path(folder)
    found = sorted(p for p in root.rglob("*") if p.suffix.lower() in IMAGE_SUFFIXES + VIDEO_SUFFIXES
                   and p.is_file())
    return [ReportMedia(p, caption=str(p.relative_to(root))) for p in found]


_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2rem auto; max-width: 1100px; color: #222; }
h1 { font-size: 1.5rem; } h2 { font-size: 1.15rem; margin-top: 2rem; }
table { border-collapse: collapse; } td, th { border: 1px solid #ccc; padding: 0.3rem 0.6rem; text-align: left; }
figure { margin: 1.5rem 0; } img, video { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9rem; color: #555; } code, pre { background: #f4f4f4; padding: 0.1rem 0.3rem; }
pre { padding: 0.6rem; overflow-x: auto; } #media-status { color: #777; font-size: 0.85rem; }
"""

# Counts loaded / failed media once each has settled and writes "images a/b, videos c/d" (+ failures).
_SCRIPT = """
(function () {
  const imgs = Array.from(document.images), vids = Array.from(document.querySelectorAll('video'));
  const failed = [];
  const one = (el, ok, bad) => new Promise(res => {
    if (ok()) return res(true);
    el.addEventListener(el.tagName === 'VIDEO' ? 'loadeddata' : 'load', () => res(true), { once: true });
    el.addEventListener('error', () => { failed.push(el.currentSrc || el.src); res(false); }, { once: true });
    if (bad()) { failed.push(el.currentSrc || el.src); res(false); }
  });
  const img = i => one(i, () => i.complete && i.naturalWidth > 0, () => i.complete && i.naturalWidth === 0);
  const vid = v => one(v, () => v.readyState >= 2, () => v.error !== null);
  Promise.all([Promise.all(imgs.map(img)), Promise.all(vids.map(vid))]).then(([a, b]) => {
    const n = xs => xs.filter(Boolean).length;
    document.getElementById('media-status').textContent =
      `images ${n(a)}/${imgs.length}, videos ${n(b)}/${vids.length}` +
      (failed.length ? ` failed: ${failed.join(' ')}` : '');
  });
})();
"""


def _value(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _media_html(item: ReportMedia, page_dir: Path) -> str:
    path = item.path if not item.path.is_absolute() else Path(_relative(item.path, page_dir))
    src = html.escape(path.as_posix(), quote=True)
    tag = (f'<video controls preload="auto" muted src="{src}"></video>' if item.is_video
           else f'<img src="{src}" alt="{html.escape(item.caption or path.name, quote=True)}">')
    cmd = f"<br><code>{html.escape(item.command)}</code>" if item.command else ""
    return f"<figure>{tag}<figcaption>{html.escape(item.caption or path.name)}{cmd}</figcaption></figure>"


def _relative(path: Path, start: Path) -> str:
    import os

    return os.path.relpath(path.resolve(), start.resolve())


def write_report(out_dir: str | Path, title: str, headline: Mapping[str, Any], *,
                 media: Sequence[ReportMedia] | None = None, command: str = "",
                 commands: Sequence[str] = (), name: str = "report.html") -> Path:
    """Write ``<out_dir>/report.html`` and return its path.

    Args:
        out_dir: the run's output folder (the page links media relative to it).
        title: the page heading.
        headline: figure name -> value, shown as a table in the given order.
        media: the pictures and videos to show; None: every one found below ``out_dir`` (:func:`find_media`).
        command: the command line that made the run (shown at the top).
        commands: further command lines the run executed, in order (e.g. a demo's stages).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    items = find_media(out) if media is None else list(media)
    rows = "".join(f"<tr><th>{html.escape(str(k))}</th><td>{html.escape(_value(v))}</td></tr>"
                   for k, v in headline.items())
    parts = [f"<!doctype html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
             f"<style>{_STYLE}</style></head><body><h1>{html.escape(title)}</h1>"]
    if command:
        parts.append(f"<p>Made by <code>{html.escape(command)}</code></p>")
    parts.append(f"<h2>Headline figures</h2><table>{rows}</table>")
    if commands:
        parts.append("<h2>Commands</h2><pre>" + html.escape("\n".join(commands)) + "</pre>")
    if items:
        parts.append("<h2>Pictures and videos</h2>")
        parts.extend(_media_html(item, out) for item in items)
    parts.append(f"<p id='media-status'>loading media...</p><script>{_SCRIPT}</script></body></html>")
    path = out / name
    with atomic_write(path) as tmp:
        tmp.write_text("\n".join(parts), encoding="utf-8")
    return path


__all__ = ["IMAGE_SUFFIXES", "VIDEO_SUFFIXES", "ReportMedia", "find_media", "write_report"]
