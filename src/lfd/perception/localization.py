"""Blob localisation from the fixed overhead camera (the practical's ``MObjLocalization``).

Pipeline (section 4.2.1, figure 10b): subtract the background image (the empty table), reduce to one
channel, binarise with ``threshold``, keep connected components of at least ``min_area`` pixels, and
return the centroid pixels of up to ``max_obj`` of them (largest first), then map them to the robot
frame with a :class:`~lfd.learn.calibration.Calibration`.

Shadows. The practical subtracts grey images, so the shadow the arm (or a block) casts on the table
shows up as an object. The default ``mode="chroma"`` instead measures, per pixel, how far the current
colour is from the *line* through the background colour: ``D = || I - (I . b) b ||`` with ``b`` the
unit background colour. A shadow only scales the colour (``I = s B``), so ``D ~ 0`` there, while the
saturated toy blocks give ``D`` of 100+ (0-255 units). The achromatic arm (white/grey links, dark
joints) also gives ``D ~ 0`` over the grey table; its coloured parts, if it moved since the background
was taken, can be excluded with ``exclude_mask`` (e.g. the arm's known silhouette), and are otherwise
rejected only if smaller than ``min_area``. ``mode="grey"`` is the practical's plain grey difference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError
from lfd.learn.calibration import Calibration
from lfd.validation import check_choice

#: The practical's defaults: ``MAX_OBJ`` and ``LOCALIZATION_THRESHOLD``.
MAX_OBJ = 10
LOCALIZATION_THRESHOLD = 20.0
MODES = ("chroma", "grey")


@dataclass(frozen=True)
class Blob:
    """One connected component of the foreground mask.

    Attributes:
        centroid_px: (u, v) [px], sub-pixel (mean of the component's pixel centres).
        area_px: number of pixels.
        bbox: (u_min, v_min, width, height) [px].
    """

    centroid_px: np.ndarray
    area_px: int
    bbox: tuple[int, int, int, int]


@dataclass(frozen=True)
class Localization:
    """Result of :func:`localize_blobs`.

    Attributes:
        blobs: kept blobs, largest first (at most ``max_obj``).
        mask: the binarised foreground (H, W) bool after the morphological clean-up.
        difference: the difference image (H, W) float32 [0-255 units] that was thresholded.
        n_components: components at or above ``min_area`` before the ``max_obj`` cut.
        positions_robot: (len(blobs), 2) [m] robot-frame table positions if a calibration was given,
            else None.
    """

    blobs: tuple[Blob, ...]
    mask: np.ndarray
    difference: np.ndarray
    n_components: int
    positions_robot: np.ndarray | None = None

    @property
    def centroids_px(self) -> np.ndarray:
        """(n, 2) centroid pixels (u, v)."""
        return np.array([b.centroid_px for b in self.blobs]).reshape(-1, 2)


def _check_image(img: npt.ArrayLike, name: str) -> np.ndarray:
    a = np.asarray(img)
    if a.ndim != 3 or a.shape[2] != 3:
        raise InvalidInputError(f"{name}: expected an RGB image of shape (H, W, 3), got {a.shape}")
    return a


def difference_image(image: npt.ArrayLike, background: npt.ArrayLike, mode: str = "chroma") -> np.ndarray:
    """Per-pixel foreground evidence (H, W) float32 in 0-255 units (see the module docstring)."""
    img = _check_image(image, "image").astype(np.float32)
    bg = _check_image(background, "background").astype(np.float32)
    if img.shape != bg.shape:
        raise InvalidInputError(f"image {img.shape} and background {bg.shape} differ in size")
    if check_choice(mode, MODES, "localisation mode", plural="modes") == "grey":
        w = np.array([0.299, 0.587, 0.114], dtype=np.float32)
        return np.abs(img @ w - bg @ w)
    norm = np.linalg.norm(bg, axis=2, keepdims=True)  # chroma
    b = np.where(norm > 1e-3, bg / np.maximum(norm, 1e-3), np.float32(1.0 / np.sqrt(3.0)))
    along = np.sum(img * b, axis=2, keepdims=True)
    return np.linalg.norm(img - along * b, axis=2)


def localize_blobs(
    image: npt.ArrayLike,
    background: npt.ArrayLike,
    *,
    max_obj: int = MAX_OBJ,
    threshold: float = LOCALIZATION_THRESHOLD,
    min_area: int = 40,
    mode: str = "chroma",
    exclude_mask: npt.ArrayLike | None = None,
    calibration: Calibration | None = None,
    open_radius: int = 1,
) -> Localization:
    """Find up to ``max_obj`` objects in an overhead RGB image against its empty-table background.

    Args:
        image, background: RGB (H, W, 3) uint8 images from the same fixed camera.
        max_obj: most objects to return (the practical's ``MAX_OBJ``, default 10).
        threshold: binarisation threshold on the difference image [0-255 units] (default 20).
        min_area: smallest component kept [px].
        mode: ``"chroma"`` (shadow-invariant, default) or ``"grey"`` (the practical's).
        exclude_mask: optional (H, W) bool of pixels to ignore (e.g. where the arm is).
        calibration: if given, centroids are also mapped to the robot frame.
        open_radius: radius [px] of the morphological opening that removes speckle (0: none).
    """
    import cv2

    if max_obj < 1:
        raise InvalidInputError(f"max_obj: expected >= 1, got {max_obj}")
    diff = difference_image(image, background, mode).astype(np.float32)
    mask = diff > float(threshold)
    if exclude_mask is not None:
        ex = np.asarray(exclude_mask, dtype=bool)
        if ex.shape != mask.shape:
            raise InvalidInputError(f"exclude_mask: expected shape {mask.shape}, got {ex.shape}")
        mask &= ~ex
    m8 = mask.astype(np.uint8)
    if open_radius > 0:
        k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * open_radius + 1, 2 * open_radius + 1))
        m8 = np.asarray(cv2.morphologyEx(m8, cv2.MORPH_OPEN, k), dtype=np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(m8, connectivity=8)
    comps = [i for i in range(1, n) if stats[i, cv2.CC_STAT_AREA] >= min_area]
    comps.sort(key=lambda i: -int(stats[i, cv2.CC_STAT_AREA]))
    blobs = []
    for i in comps[:max_obj]:
        vs, us = np.nonzero(labels == i)
        blobs.append(Blob(np.array([us.mean(), vs.mean()]), int(stats[i, cv2.CC_STAT_AREA]),
                          tuple(int(x) for x in stats[i, :4])))  # type: ignore[arg-type]
    loc = Localization(tuple(blobs), m8.astype(bool), diff, len(comps))
    if calibration is not None:
        pos = calibration.pixel_to_robot(loc.centroids_px) if blobs else np.zeros((0, 2))
        loc = Localization(loc.blobs, loc.mask, loc.difference, loc.n_components, pos)
    return loc


def match_to_truth(found_xy: npt.ArrayLike, true_xy: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Pair found positions with true ones (scoring only) by minimum total distance.

    Returns (index of the found point for each true point, or -1; distance [same unit], NaN if none).
    """
    from scipy.optimize import linear_sum_assignment

    f = np.asarray(found_xy, dtype=float).reshape(-1, 2)
    t = np.asarray(true_xy, dtype=float).reshape(-1, 2)
    idx = -np.ones(t.shape[0], dtype=int)
    dist = np.full(t.shape[0], np.nan)
    if f.size == 0 or t.size == 0:
        return idx, dist
    cost = np.linalg.norm(t[:, None, :] - f[None, :, :], axis=2)
    rows, cols = linear_sum_assignment(cost)
    idx[rows] = cols
    dist[rows] = cost[rows, cols]
    return idx, dist


def draw_overlay(image: npt.ArrayLike, loc: Localization, labels: list[str] | None = None) -> np.ndarray:
    """RGB copy of ``image`` with the blob outlines, centroids and (if known) robot positions drawn."""
    import cv2

    out = np.ascontiguousarray(_check_image(image, "image").astype(np.uint8).copy())
    contours, _ = cv2.findContours(loc.mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    cv2.drawContours(out, contours, -1, (0, 255, 255), 1)
    for k, b in enumerate(loc.blobs):
        u, v = (int(round(c)) for c in b.centroid_px)
        cv2.drawMarker(out, (u, v), (255, 0, 255), cv2.MARKER_CROSS, 12, 2)
        text = labels[k] if labels is not None and k < len(labels) else str(k)
        if loc.positions_robot is not None:
            x, y = loc.positions_robot[k]
            text += f" ({x * 1000:.0f}, {y * 1000:.0f}) mm"
        cv2.putText(out, text, (u + 8, v - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1, cv2.LINE_AA)
    return out


__all__ = [
    "LOCALIZATION_THRESHOLD",
    "MAX_OBJ",
    "MODES",
    "Blob",
    "Localization",
    "difference_image",
    "draw_overlay",
    "localize_blobs",
    "match_to_truth",
]
