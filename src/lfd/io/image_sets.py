"""HDF5 image sets: the wrist-camera images ``lfd collect images`` grabs and ``lfd train-pca`` reads.

One file per collection; every image is appended and flushed as soon as it is grabbed, so an
interrupted collection keeps what it has and can be resumed. Layout (N images of H x W RGB)::

    /                       attrs: format="lfd-image-set", version=1, camera, width, height, seed,
                                   plan_hash (identifies the collection plan, for resuming),
                                   n_planned, complete (bool), object_names (JSON list), notes
    /images                 (N, H, W, 3) uint8   RGB, chunked one image per chunk, gzip
    /labels                 (N,) str             object name, or "empty" for the empty cross
    /split                  (N,) str             "train" or "test"
    /yaw                    (N,) float64         object heading about the vertical [rad] (0 for empty)
    /offset                 (N, 2) float64       object placement offset from the cross [m, world]
    /object_position        (N, 3) float64       true object centre [m, world] (scoring only; NaN if empty)
    /light_pos              (N, L, 3) float64    position of each of the scene's L lights [m]
    /light_diffuse          (N, L, 3) float64    diffuse colour/intensity of each light
    /camera_pose            (N, 4, 4) float64    cam2world of the wrist camera (OpenCV convention)
    /view_uv                (N, 2) float64       pixel (u, v) where the viewed table point appears: the
                                                 point the camera was sent above (optional; NaN unknown)
    /placement              (N,) str             "cross" (capture cross) or "table" (a random table spot
                                                 among the other blocks, arm above it; optional)
    /background             (H, W, 3) uint8      the empty cross under nominal lighting ("bknd")
    /background_camera_pose (4, 4) float64

Readers get an :class:`ImageSet`; a missing file, a file that is not HDF5, or a missing dataset raises
:class:`~lfd.errors.DataFileError`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from lfd.errors import DataFileError

FORMAT = "lfd-image-set"
VERSION = 1
EMPTY_LABEL = "empty"
SPLITS = ("train", "test")

_PER_IMAGE = ("labels", "split", "yaw", "offset", "object_position", "light_pos", "light_diffuse",
              "camera_pose")
#: Per-image datasets added later: absent from older files (read as NaN / "cross").
_OPTIONAL = ("view_uv", "placement")
PLACEMENTS = ("cross", "table")


@dataclass(frozen=True)
class ImageRecord:
    """One grabbed image and how it was taken (all poses in the world frame)."""

    image: np.ndarray
    label: str
    split: str
    yaw: float
    offset: np.ndarray
    object_position: np.ndarray
    light_pos: np.ndarray
    light_diffuse: np.ndarray
    camera_pose: np.ndarray
    view_uv: np.ndarray | None = None
    placement: str = "cross"


@dataclass(frozen=True)
class ImageSet:
    """An image set read from HDF5 (see the module docstring for each field's meaning)."""

    images: np.ndarray
    labels: np.ndarray
    split: np.ndarray
    yaw: np.ndarray
    offset: np.ndarray
    object_position: np.ndarray
    light_pos: np.ndarray
    light_diffuse: np.ndarray
    camera_pose: np.ndarray
    background: np.ndarray | None
    attrs: dict[str, Any] = field(default_factory=dict)
    view_uv: np.ndarray | None = None
    placement: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.images.shape[0])

    @property
    def object_names(self) -> list[str]:
        """The objects the collection was asked for (in order), from the file attributes."""
        names = self.attrs.get("object_names")
        if names is None:
            return sorted({str(s) for s in self.labels if s != EMPTY_LABEL})
        return list(json.loads(names)) if isinstance(names, str) else [str(n) for n in names]

    def mask(self, split: str | None = None, labels: list[str] | None = None,
             exclude: list[str] | None = None) -> np.ndarray:
        """Boolean selector (N,) of images in ``split`` whose label is in ``labels`` / not in ``exclude``."""
        m = np.ones(len(self), dtype=bool)
        if split is not None:
            m &= self.split == split
        if labels is not None:
            m &= np.isin(self.labels, labels)
        if exclude is not None:
            m &= ~np.isin(self.labels, exclude)
        return m


def _decode(arr: np.ndarray) -> np.ndarray:
    return np.array([s.decode() if isinstance(s, bytes) else str(s) for s in arr], dtype=object)


def check_target(path: str | Path, plan_hash: str, *, overwrite: bool = False) -> None:
    """Refuse, before any work, to write an image set over a file it would destroy.

    An existing file must be an lfd image set; one collected with another plan (other counts, seed,
    size, ...) is only replaced with ``overwrite``. The same plan resumes.

    Raises:
        InvalidInputError: ``path`` is a folder, another kind of file, or an image set of another plan.
    """
    import h5py

    from lfd.errors import InvalidInputError

    p = Path(path)
    if p.is_dir():
        raise InvalidInputError(f"--out '{p}' is a folder; give the image-set file, e.g. {p / 'image_set.h5'}")
    if not p.exists():
        return
    try:
        with h5py.File(p, "r") as f:
            fmt, old_hash = f.attrs.get("format"), f.attrs.get("plan_hash")
    except OSError:
        fmt, old_hash = None, None
    if fmt != FORMAT:
        raise InvalidInputError(f"--out '{p}' exists and is not an lfd image set; refusing to overwrite it")
    if old_hash != plan_hash and not overwrite:
        raise InvalidInputError(f"--out '{p}' holds an image set collected with other settings; rerun with "
                                "the same options to resume it, pick another --out, or pass --overwrite")


class ImageSetWriter:
    """Appends images to an HDF5 image set, flushing after each one.

    With ``resume=True`` an existing file with the same ``plan_hash`` is reopened and :attr:`count`
    says how many planned images it already holds; otherwise the file is (re)created.
    """

    def __init__(self, path: str | Path, *, width: int, height: int, n_lights: int, plan_hash: str,
                 n_planned: int, attrs: dict[str, Any] | None = None, resume: bool = True) -> None:
        import h5py

        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.width, self.height, self.n_lights = int(width), int(height), int(n_lights)
        self.resumed = False
        f = None
        if resume and self.path.exists():
            try:
                f = h5py.File(self.path, "a")
                ok = (f.attrs.get("format") == FORMAT and f.attrs.get("plan_hash") == plan_hash
                      and "images" in f and f["images"].shape[1:] == (self.height, self.width, 3))
                if not ok:
                    f.close()
                    f = None
                else:
                    self.resumed = True
            except OSError:
                f = None
        if f is None:
            f = h5py.File(self.path, "w")
            self._create(f, plan_hash, n_planned, attrs or {})
        self._f = f
        # A crash between writing the images row and the last per-image dataset leaves them uneven.
        self.count = min(int(f[k].shape[0]) for k in ("images", *_PER_IMAGE, *[k for k in _OPTIONAL if k in f]))

    def _create(self, f: Any, plan_hash: str, n_planned: int, attrs: dict[str, Any]) -> None:
        import h5py

        h, w, n_l = self.height, self.width, self.n_lights
        f.attrs["format"] = FORMAT
        f.attrs["version"] = VERSION
        f.attrs["width"] = w
        f.attrs["height"] = h
        f.attrs["plan_hash"] = plan_hash
        f.attrs["n_planned"] = int(n_planned)
        f.attrs["complete"] = False
        for k, v in attrs.items():
            f.attrs[k] = json.dumps(v) if isinstance(v, list | dict) else v
        f.create_dataset("images", shape=(0, h, w, 3), maxshape=(None, h, w, 3), dtype=np.uint8,
                         chunks=(1, h, w, 3), compression="gzip", compression_opts=4)
        sdt = h5py.string_dtype()
        f.create_dataset("labels", shape=(0,), maxshape=(None,), dtype=sdt, chunks=(256,))
        f.create_dataset("split", shape=(0,), maxshape=(None,), dtype=sdt, chunks=(256,))
        f.create_dataset("yaw", shape=(0,), maxshape=(None,), dtype=np.float64, chunks=(256,))
        f.create_dataset("offset", shape=(0, 2), maxshape=(None, 2), dtype=np.float64, chunks=(256, 2))
        f.create_dataset("object_position", shape=(0, 3), maxshape=(None, 3), dtype=np.float64, chunks=(256, 3))
        f.create_dataset("light_pos", shape=(0, n_l, 3), maxshape=(None, n_l, 3), dtype=np.float64,
                         chunks=(64, n_l, 3))
        f.create_dataset("light_diffuse", shape=(0, n_l, 3), maxshape=(None, n_l, 3), dtype=np.float64,
                         chunks=(64, n_l, 3))
        f.create_dataset("camera_pose", shape=(0, 4, 4), maxshape=(None, 4, 4), dtype=np.float64,
                         chunks=(64, 4, 4))
        f.create_dataset("view_uv", shape=(0, 2), maxshape=(None, 2), dtype=np.float64, chunks=(256, 2))
        f.create_dataset("placement", shape=(0,), maxshape=(None,), dtype=sdt, chunks=(256,))
        f.flush()

    @property
    def has_background(self) -> bool:
        return "background" in self._f

    def set_background(self, image: npt.ArrayLike, camera_pose: npt.ArrayLike) -> None:
        """Store the empty-cross background image (H, W, 3) uint8 and its cam2world (4, 4)."""
        img = np.asarray(image, dtype=np.uint8)
        if img.shape != (self.height, self.width, 3):
            raise DataFileError(f"background: expected shape {(self.height, self.width, 3)}, got {img.shape}")
        for name in ("background", "background_camera_pose"):
            if name in self._f:
                del self._f[name]
        self._f.create_dataset("background", data=img, compression="gzip", compression_opts=4)
        self._f.create_dataset("background_camera_pose", data=np.asarray(camera_pose, dtype=np.float64))
        self._f.flush()

    def append(self, rec: ImageRecord) -> None:
        """Write one image and its record, then flush to disk."""
        img = np.asarray(rec.image, dtype=np.uint8)
        if img.shape != (self.height, self.width, 3):
            raise DataFileError(f"image: expected shape {(self.height, self.width, 3)}, got {img.shape}")
        i = self.count
        values = {
            "labels": rec.label, "split": rec.split, "yaw": float(rec.yaw),
            "offset": np.asarray(rec.offset, dtype=float).reshape(2),
            "object_position": np.asarray(rec.object_position, dtype=float).reshape(3),
            "light_pos": np.asarray(rec.light_pos, dtype=float).reshape(self.n_lights, 3),
            "light_diffuse": np.asarray(rec.light_diffuse, dtype=float).reshape(self.n_lights, 3),
            "camera_pose": np.asarray(rec.camera_pose, dtype=float).reshape(4, 4),
        }
        if "view_uv" in self._f:
            values["view_uv"] = np.full(2, np.nan) if rec.view_uv is None else \
                np.asarray(rec.view_uv, dtype=float).reshape(2)
        if "placement" in self._f:
            values["placement"] = str(rec.placement)
        for name in ("images", *_PER_IMAGE, *[k for k in _OPTIONAL if k in self._f]):
            ds = self._f[name]
            ds.resize(i + 1, axis=0)
        self._f["images"][i] = img
        for name, v in values.items():
            self._f[name][i] = v
        self._f.flush()
        self.count = i + 1

    def mark_complete(self) -> None:
        self._f.attrs["complete"] = True
        self._f.flush()

    def close(self) -> None:
        if self._f:
            self._f.close()

    def __enter__(self) -> ImageSetWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def load_image_set(path: str | Path, *, require_complete: bool = False) -> ImageSet:
    """Read an image set written by :class:`ImageSetWriter`.

    Raises:
        DataFileError: the file is missing, not HDF5, not an image set, lacks a dataset, or (with
            ``require_complete``) its collection was interrupted.
    """
    import h5py

    path = Path(path)
    if not path.is_file():
        raise DataFileError(f"image set not found: {path} (run `lfd collect images` first)")
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("format") != FORMAT:
                raise DataFileError(f"{path} is not an lfd image set (attribute format != '{FORMAT}')")
            missing = [k for k in ("images", *_PER_IMAGE) if k not in f]
            if missing:
                raise DataFileError(f"image set {path} lacks datasets {missing}")
            attrs = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in f.attrs.items()}
            if require_complete and not bool(attrs.get("complete", False)):
                raise DataFileError(f"image set {path} is incomplete (collection interrupted); rerun the "
                                    "same `lfd collect images` command to resume it")
            n = min(int(f[k].shape[0]) for k in ("images", *_PER_IMAGE))
            view_uv = f["view_uv"][:n] if "view_uv" in f and f["view_uv"].shape[0] >= n else np.full((n, 2), np.nan)
            placement = _decode(f["placement"][:n]) if "placement" in f and f["placement"].shape[0] >= n \
                else np.array(["cross"] * n, dtype=object)
            return ImageSet(
                images=f["images"][:n],
                labels=_decode(f["labels"][:n]),
                split=_decode(f["split"][:n]),
                yaw=f["yaw"][:n],
                offset=f["offset"][:n],
                object_position=f["object_position"][:n],
                light_pos=f["light_pos"][:n],
                light_diffuse=f["light_diffuse"][:n],
                camera_pose=f["camera_pose"][:n],
                background=f["background"][()] if "background" in f else None,
                attrs=attrs,
                view_uv=view_uv,
                placement=placement,
            )
    except OSError as exc:
        raise DataFileError(f"cannot read image set {path}: {exc}") from exc


def export_pngs(image_set: ImageSet, folder: str | Path) -> int:
    """Write ``training/`` and ``testing/`` PNG folders like the practical's, plus ``bknd.png``.

    Files are named ``<label>_<k>.png`` (k counts per label and split). Returns the number written.
    """
    import cv2

    folder = Path(folder)
    counts: dict[tuple[str, str], int] = {}
    written = 0
    for img, label, split in zip(image_set.images, image_set.labels, image_set.split, strict=True):
        sub = folder / ("training" if split == "train" else "testing")
        sub.mkdir(parents=True, exist_ok=True)
        k = counts.get((split, label), 0) + 1
        counts[(split, label)] = k
        cv2.imwrite(str(sub / f"{label}_{k}.png"), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
        written += 1
    if image_set.background is not None:
        (folder / "training").mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(folder / "training" / "bknd.png"), cv2.cvtColor(image_set.background, cv2.COLOR_RGB2BGR))
        written += 1
    return written


__all__ = [
    "EMPTY_LABEL",
    "PLACEMENTS",
    "SPLITS",
    "ImageRecord",
    "ImageSet",
    "ImageSetWriter",
    "export_pngs",
    "load_image_set",
]
