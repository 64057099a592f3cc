"""Wrist-image preprocessing for PCA recognition and the glue to :class:`lfd.learn.pca.PCARecognizer`.

Preprocessing (practical 2.2.2, figure 4): RGB -> grey [0, 1] -> resize to ``size`` (default 128 x 96,
area interpolation) -> optionally subtract the empty-cross background (absolute difference, so the
cross, the fingers and the table drop out and only the object and its shadow remain) -> optionally
normalise each image (``"unit"``: divide by its L2 norm, which removes a global brightness change of
the lighting; ``"none"``: as the practical).

With ``align`` (default) the object is first segmented with the shadow-invariant colour difference
used by the overhead localisation, its grey pixels are divided by the table brightness of the same
image (``normalize="table"``), and the image is turned so that the object's major axis is horizontal and
its centroid central. PCA then models shape and grey level, not yaw, offset, shadows or lamp power.

Rejection. An image is "unknown" when its PCA coordinates are farther from every object centre than
``reject_factor`` times the largest such distance of a training image (the recogniser's own test), or
when no object is segmented at all (the empty cross). An optional third test rejects on the
reconstruction residual (distance from the eigen-image subspace). Thresholds come from the training
images only.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from lfd.errors import DataFileError, InvalidInputError, TrainingError
from lfd.validation import check_choice

UNKNOWN_NAME = "unknown"
NORMALIZE = ("none", "unit", "table")
#: What the aligned object image holds (``align`` only): ``"grey"`` (one grey image) or ``"chroma"``
#: (silhouette, red and green chromaticity ``R / (R + G + B)``, ``G / (R + G + B)``, stacked vertically).
CHANNELS = ("grey", "chroma")


@dataclass(frozen=True)
class Preprocessing:
    """How wrist images become PCA inputs.

    Attributes:
        width, height: resized image size [px] (the practical: 128 x 96).
        subtract_background: subtract the empty-cross image (absolute grey difference).
        normalize: ``"none"``, ``"unit"`` (each image scaled to unit L2 norm) or ``"table"`` (with
            ``align``: grey levels divided by the bright table around the object in the same image,
            which cancels the light intensity but keeps how dark the object is).
        align: segment the object (shadow-invariant colour difference to the background, as the
            overhead localisation does), keep its grey pixels only, and rotate/translate the image so the
            object's centroid is at the centre and its major axis horizontal (sign fixed by the third
            moment). This removes the yaw and offset variation PCA would otherwise have to learn from
            many views. Needs the background.
        threshold, min_area: segmentation threshold [0-255 units] and the smallest object [px of a
            640 x 480 image; scaled with the image area for other sizes]; an image with no object that
            large is flagged ``empty``.
        target_radius: with a target pixel (where the point the camera was sent above appears), the
            object is the component nearest it, and none farther than ``target_radius`` times the
            image width counts (neighbouring blocks at the edge of the view are ignored).
        channels: ``"grey"`` (the grey object image) or ``"chroma"``: three images stacked vertically,
            the object's silhouette and its red and green chromaticity. A shadow (the arm's, above the
            block) scales a pixel's colour and so changes its grey level, not its chromaticity; the
            silhouette carries the shape. The PCA input is then (3 height, width).
    """

    width: int = 128
    height: int = 96
    subtract_background: bool = True
    normalize: str = "table"
    align: bool = True
    threshold: float = 20.0
    min_area: int = 200
    target_radius: float = 0.2
    channels: str = "grey"

    def __post_init__(self) -> None:
        check_choice(self.channels, CHANNELS, "channels", plural="channels")
        if self.channels != "grey" and not self.align:
            raise InvalidInputError(f"channels '{self.channels}' needs align")
        if self.width < 4 or self.height < 4:
            raise InvalidInputError(f"preprocessing size: expected >= 4 x 4, got {self.width} x {self.height}")
        check_choice(self.normalize, NORMALIZE, "normalize", plural="normalize modes")


def to_grey(images: npt.ArrayLike) -> np.ndarray:
    """RGB (M, H, W, 3) or (H, W, 3) uint8 -> grey float32 in [0, 1], (M, H, W) or (H, W)."""
    arr = np.asarray(images)
    if arr.shape[-1] != 3:
        raise InvalidInputError(f"images: expected RGB with a last axis of 3, got shape {arr.shape}")
    w = np.array([0.299, 0.587, 0.114], dtype=np.float32)
    scale = 255.0 if arr.dtype == np.uint8 else 1.0
    return (arr.astype(np.float32) @ w) / np.float32(scale)


def resize(grey: np.ndarray, width: int, height: int) -> np.ndarray:
    """Resize grey images (M, H, W) or (H, W) to (…, height, width) with area interpolation."""
    import cv2

    if grey.ndim == 2:
        return np.asarray(cv2.resize(grey, (width, height), interpolation=cv2.INTER_AREA), dtype=np.float32)
    return np.stack([resize(g, width, height) for g in grey])


def select_blob(mask: np.ndarray, min_area: int, target_uv: npt.ArrayLike | None = None,
                max_dist_px: float = np.inf) -> np.ndarray | None:
    """The pixels (H, W) bool of one connected component of ``mask`` with at least ``min_area`` pixels:
    the one whose centroid is nearest ``target_uv`` (u, v) [px] and within ``max_dist_px`` of it, or
    (no target, or a NaN one) the largest. None when there is no such component."""
    import cv2

    n, labels, stats, cents = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    comps = [i for i in range(1, n) if stats[i, cv2.CC_STAT_AREA] >= min_area]
    if not comps:
        return None
    t = None if target_uv is None else np.asarray(target_uv, dtype=float).reshape(2)
    if t is None or not np.all(np.isfinite(t)):
        best = max(comps, key=lambda i: int(stats[i, cv2.CC_STAT_AREA]))
    else:
        dist = {i: float(np.hypot(*(cents[i] - t))) for i in comps}
        best = min(comps, key=lambda i: dist[i])
        if dist[best] > max_dist_px:
            return None
    return np.asarray(labels == best)


def _edge_direction_mod90(mask: np.ndarray) -> float:
    """Dominant outline direction of a silhouette mod 90 deg [rad, image frame]: ``arg(sum w e^(4 i phi)) / 4``
    over the gradient directions ``phi`` of the smoothed mask, weighted by the gradient magnitude."""
    import cv2

    m = cv2.GaussianBlur(mask.astype(np.float32), (0, 0), 1.5)
    gx = cv2.Sobel(m, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(m, cv2.CV_32F, 0, 1, ksize=3)
    z = (gx + 1j * gy).astype(np.complex128)
    mag = np.abs(z)
    sel = mag > 1e-3
    if not np.any(sel):
        return 0.0
    unit = z[sel] / mag[sel]
    return float(np.angle(np.sum(mag[sel] * unit ** 4))) / 4.0


def align_object(image: np.ndarray, background: np.ndarray, threshold: float = 20.0,
                 min_area: int = 200, white: bool = False, target_uv: npt.ArrayLike | None = None,
                 max_dist_px: float = np.inf, channels: str = "grey") -> tuple[np.ndarray, bool]:
    """Grey image (H, W) [0, 1] of the segmented object only, centred and turned to its principal axis.

    The object is the foreground component (shadow-invariant colour difference to ``background``)
    nearest ``target_uv`` [px] (the pixel of the point the camera was sent above), or the largest one
    without a target. Returns (aligned grey image, found) where ``found`` is False when no object of
    ``min_area`` pixels lies within ``max_dist_px`` of the target (the image is then all zeros).
    With ``channels="chroma"`` the result is (3, H, W): silhouette, red and green chromaticity.
    """
    import cv2

    from lfd.perception.localization import localize_blobs

    loc = localize_blobs(image, background, max_obj=1, threshold=threshold, min_area=min_area, open_radius=2)
    h, w = image.shape[:2]
    keep = select_blob(loc.mask, min_area, target_uv, max_dist_px)
    n_ch = 3 if channels == "chroma" else 1
    if keep is None:
        return np.zeros((h, w) if n_ch == 1 else (n_ch, h, w), dtype=np.float32), False
    mask = loc.mask
    vs, us = np.nonzero(keep)
    cu, cv = us.mean(), vs.mean()
    du, dv = us - cu, vs - cv
    cov = np.cov(np.stack([du, dv]))
    evals, evecs = np.linalg.eigh(cov)
    theta2 = float(np.arctan2(evecs[1, 1], evecs[0, 1]))  # major axis (undefined for a square's outline)
    # Edge direction mod 90 deg from the outline: the mean of 4 x the direction of the silhouette's
    # gradient (edge normals of a square or a rectangle agree mod 90 deg; well defined for a square,
    # whose covariance has no major axis). Of its four turns, the one nearest the major axis (mod 180
    # deg), so rectangles still lie along their length.
    theta4 = _edge_direction_mod90(keep)
    cands = theta4 + np.arange(4) * np.pi / 2.0
    theta = float(cands[np.argmin(np.abs(np.sin(cands - theta2)))])
    major = np.array([np.cos(theta), np.sin(theta)])
    if np.sum((du * major[0] + dv * major[1]) ** 3) < 0:  # skew sign fixes the 180 deg ambiguity
        major = -major
    angle = float(np.degrees(np.arctan2(major[1], major[0])))
    k32 = keep.astype(np.float32)
    if channels == "chroma":
        rgb = np.asarray(image, dtype=np.float32)
        total = np.maximum(rgb.sum(axis=2), 1.0)
        planes = np.stack([k32, rgb[..., 0] / total * k32, rgb[..., 1] / total * k32], axis=2)
    else:
        grey_full = to_grey(image)
        if white:  # relative to the brightest table pixels of this very image: cancels the light intensity
            ref = float(np.percentile(grey_full[~mask], 95)) if np.any(~mask) else 1.0
            grey_full = grey_full / max(ref, 1e-3)
        planes = grey_full * k32
    m = cv2.getRotationMatrix2D((float(cu), float(cv)), angle, 1.0)
    m[:, 2] += np.array([(w - 1) / 2.0 - cu, (h - 1) / 2.0 - cv])
    out = np.asarray(cv2.warpAffine(planes, m, (w, h), flags=cv2.INTER_LINEAR), dtype=np.float32)
    return (out if n_ch == 1 else np.moveaxis(out, 2, 0)), True


def preprocess(images: npt.ArrayLike, background: npt.ArrayLike | None, prep: Preprocessing,
               *, return_found: bool = False,
               target_uv: npt.ArrayLike | None = None) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """RGB images (M, H, W, 3) -> PCA inputs (M, height, width) float64.

    ``target_uv`` (M, 2) or (2,) [px, full resolution]: where the viewed table point appears in each
    image (``align`` picks the object nearest it; NaN or None: the largest object). With
    ``return_found`` also a bool (M,) saying whether an object was segmented (``align`` only;
    all True otherwise).
    """
    arr = np.asarray(images)
    if arr.ndim == 3:
        arr = arr[None]
    if arr.ndim != 4:
        raise InvalidInputError(f"images: expected (M, H, W, 3), got {arr.shape}")
    found = np.ones(len(arr), dtype=bool)
    targets = np.full((len(arr), 2), np.nan)
    if target_uv is not None:
        targets[:] = np.broadcast_to(np.asarray(target_uv, dtype=float).reshape(-1, 2), (len(arr), 2))
    if prep.align:
        if background is None:
            raise InvalidInputError("align needs the background image (empty cross)")
        bg = np.asarray(background)
        if bg.shape != arr.shape[1:]:
            raise InvalidInputError(f"background {bg.shape} does not match the images {arr.shape[1:]}")
        out = []
        max_dist = prep.target_radius * arr.shape[2]
        min_area = max(1, int(round(prep.min_area * arr.shape[1] * arr.shape[2] / (640 * 480))))
        for k, img in enumerate(arr):
            g, found[k] = align_object(img, bg, prep.threshold, min_area, prep.normalize == "table",
                                       targets[k], max_dist, prep.channels)
            planes = g[None] if g.ndim == 2 else g
            out.append(np.concatenate([resize(p, prep.width, prep.height) for p in planes], axis=0))
        x = np.stack(out).astype(np.float64)
    else:
        x = resize(to_grey(arr), prep.width, prep.height).astype(np.float64)
    if prep.subtract_background and not prep.align:
        if background is None:
            raise InvalidInputError("background subtraction asked for, but no background image was given")
        bg = np.asarray(background)
        if bg.shape != arr.shape[1:]:
            raise InvalidInputError(f"background {bg.shape} does not match the images {arr.shape[1:]}")
        x = np.abs(x - resize(to_grey(bg), prep.width, prep.height).astype(np.float64)[None])
    if prep.normalize == "unit":
        n = np.linalg.norm(x.reshape(len(x), -1), axis=1)
        x = x / np.maximum(n, 1e-9)[:, None, None]
    return (x, found) if return_found else x


@dataclass(frozen=True)
class Prediction:
    """Recognition of a batch: names (``"unknown"`` when rejected), PCA distance to the nearest centre,
    reconstruction residual, and whether each image was rejected."""

    names: list[str]
    distances: np.ndarray
    residuals: np.ndarray
    rejected: np.ndarray


class Recognition:
    """A fitted :class:`~lfd.learn.pca.PCARecognizer` plus its preprocessing and background.

    Build with :meth:`train`; :meth:`save` writes ``<dir>/pca_model.h5`` (the recogniser's own file)
    and ``<dir>/preprocessing.h5`` (settings, background, residual threshold).
    """

    def __init__(self, recognizer, prep: Preprocessing, background: np.ndarray | None,  # noqa: ANN001
                 residual_threshold: float = float("inf"), residual_factor: float = 1.5,
                 target_uv: npt.ArrayLike | None = None) -> None:
        self.recognizer = recognizer
        self.prep = prep
        self.background = background
        self.residual_threshold = float(residual_threshold)
        self.residual_factor = float(residual_factor)
        #: Default target pixel as fractions (u / W, v / H) of the image size, or None (largest object).
        self.target_uv = None if target_uv is None else np.asarray(target_uv, dtype=float).reshape(2)

    def _targets(self, images: np.ndarray, target_uv: npt.ArrayLike | None) -> np.ndarray | None:
        if target_uv is not None:
            return np.asarray(target_uv, dtype=float)
        if self.target_uv is None:
            return None
        h, w = images.shape[-3:-1]
        return self.target_uv * np.array([w, h])

    @property
    def label_names(self) -> list[str]:
        return list(self.recognizer.label_names)

    @classmethod
    def train(cls, images: npt.ArrayLike, labels: list[str] | np.ndarray, background: np.ndarray | None, *,
              prep: Preprocessing | None = None, energy: float = 0.85, n_components: int | None = None,
              reject_factor: float = 1.0, residual_factor: float | None = None,
              target_uv: npt.ArrayLike | None = None, per_class: bool = False) -> Recognition:
        """Fit on RGB images (M, H, W, 3) with object-name labels (M,).

        ``reject_factor`` scales the largest training distance to an own centre into the PCA rejection
        threshold (1.0: reject what lies farther than any training image did; needs a training set that
        spans the expected lighting). ``residual_factor`` (None: off) adds the reconstruction-residual
        test. ``per_class``: one threshold per object (see :class:`~lfd.learn.pca.PCARecognizer`).
        Images with no segmented object (``align``) are always rejected. ``target_uv`` (M, 2)
        [px]: where each training image's viewed point appears (see :func:`preprocess`); their median
        becomes the default target of :meth:`predict`.
        """
        from lfd.learn.pca import PCARecognizer

        prep = prep or Preprocessing()
        names = sorted({str(s) for s in labels})
        if len(names) < 1 or len(labels) < 2:
            raise TrainingError(f"PCA needs at least 2 training images; got {len(labels)}")
        y = np.array([names.index(str(s)) for s in labels])
        imgs = np.asarray(images)
        tgt = None if target_uv is None else np.asarray(target_uv, dtype=float).reshape(-1, 2)
        default = None
        if tgt is not None and np.any(np.isfinite(tgt[:, 0])):
            default = np.nanmedian(tgt, axis=0) / np.array([imgs.shape[2], imgs.shape[1]])
        x, _ = preprocess(imgs, background, prep, return_found=True, target_uv=tgt)
        rec = PCARecognizer(energy=energy, n_components=n_components, reject_factor=reject_factor,
                            per_class=per_class)
        rec.fit(x, y, label_names=names)
        bg = None if background is None else np.asarray(background)
        out = cls(rec, prep, bg, residual_factor=residual_factor or float("inf"), target_uv=default)
        res = out._residuals(x)
        if residual_factor is not None and res.max() > 0:
            out.residual_threshold = residual_factor * float(res.max())
        return out

    def _residuals(self, x: np.ndarray) -> np.ndarray:
        flat = x.reshape(len(x), -1)
        rec = self.recognizer.reconstruct(x).reshape(len(x), -1)
        return np.linalg.norm(flat - rec, axis=1)

    def predict(self, images: npt.ArrayLike, target_uv: npt.ArrayLike | None = None) -> Prediction:
        """Recognise RGB images (M, H, W, 3); ``target_uv`` (M, 2) or (2,) [px]: where the viewed point
        appears (default: the training median, :attr:`target_uv`)."""
        from lfd.learn.pca import UNKNOWN

        imgs = np.asarray(images)
        x, found = preprocess(imgs, self.background, self.prep, return_found=True,
                              target_uv=self._targets(imgs, target_uv))
        labels, dist = self.recognizer.predict(x)
        res = self._residuals(x)
        rejected = (labels == UNKNOWN) | (res > self.residual_threshold) | ~found
        names = [UNKNOWN_NAME if r else self.recognizer.label_names[int(lab)]
                 for lab, r in zip(labels, rejected, strict=True)]
        return Prediction(names, dist, res, rejected)

    # ---------------------------------------------------------------- files
    def save(self, folder: str | Path) -> Path:
        import h5py

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        self.recognizer.save(folder / "pca_model.h5")
        with h5py.File(folder / "preprocessing.h5", "w") as f:
            f.attrs["format"] = "lfd-pca-preprocessing"
            f.attrs["preprocessing"] = json.dumps(asdict(self.prep))
            f.attrs["residual_threshold"] = self.residual_threshold
            f.attrs["residual_factor"] = self.residual_factor
            if self.target_uv is not None:
                f.attrs["target_uv"] = self.target_uv
            if self.background is not None:
                f.create_dataset("background", data=self.background, compression="gzip")
        return folder

    @classmethod
    def load(cls, folder: str | Path) -> Recognition:
        import h5py

        from lfd.learn.pca import PCARecognizer

        folder = Path(folder)
        pre = folder / "preprocessing.h5"
        if not pre.is_file():
            raise DataFileError(f"{pre}: not found (train with `lfd train-pca` first)")
        rec = PCARecognizer.load(folder / "pca_model.h5")
        try:
            with h5py.File(pre, "r") as f:
                if f.attrs.get("format") != "lfd-pca-preprocessing":
                    raise DataFileError(f"{pre} is not an lfd PCA preprocessing file")
                prep = Preprocessing(**json.loads(f.attrs["preprocessing"]))
                bg = f["background"][()] if "background" in f else None
                thr = float(f.attrs["residual_threshold"])
                fac = float(f.attrs.get("residual_factor", 1.5))
                tgt = np.asarray(f.attrs["target_uv"], dtype=float) if "target_uv" in f.attrs else None
        except (OSError, KeyError, TypeError, json.JSONDecodeError) as exc:
            raise DataFileError(f"{pre}: corrupt ({exc})") from exc
        return cls(rec, prep, bg, thr, fac, tgt)


def confusion_matrix(true: list[str], pred: list[str], classes: list[str]) -> np.ndarray:
    """Counts (len(classes), len(classes) + 1): rows true class, columns predicted class then unknown."""
    cols = [*classes, UNKNOWN_NAME]
    m = np.zeros((len(classes), len(cols)), dtype=int)
    for t, p in zip(true, pred, strict=True):
        if t in classes:
            m[classes.index(t), cols.index(p) if p in cols else len(classes)] += 1
    return m


__all__ = [
    "CHANNELS",
    "NORMALIZE",
    "UNKNOWN_NAME",
    "Prediction",
    "Preprocessing",
    "Recognition",
    "confusion_matrix",
    "preprocess",
    "resize",
    "to_grey",
]
