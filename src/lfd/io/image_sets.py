"""HDF5 image sets: the wrist-camera images ``lfd collect images`` grabs and ``lfd train-pca`` reads.

One file per collection. While it is collected, each grabbed image is its own small file in
``<file>.parts/`` (renamed into place: a kill never damages an image already taken); the set is built
from them at the end (temporary file + rename), see :class:`ImageSetWriter`. Layout (N images of H x W RGB)::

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
    """Writes an image set crash-safely: every image goes to its own small file, the set is built at the end.

    While collecting, ``<file>.parts/`` holds ``header.h5`` (the plan's attributes and the background) and
    one ``img_NNNNN.h5`` per grabbed image, each written under a temporary name and renamed into place
    (atomic), so a kill at any instant loses at most the image being written and never damages one
    already taken. :meth:`mark_complete` builds the image-set file from the parts (temporary file +
    rename) and removes the folder. With ``resume=True`` a parts folder of the same ``plan_hash`` (or an
    incomplete single-file set of the same plan, written by older versions) is continued, and
    :attr:`count` says how many planned images are already there; otherwise the collection starts afresh
    (an existing file is only replaced once the new collection completes).
    """

    def __init__(self, path: str | Path, *, width: int, height: int, n_lights: int, plan_hash: str,
                 n_planned: int, attrs: dict[str, Any] | None = None, resume: bool = True) -> None:
        import shutil

        import h5py

        self.path = Path(path)
        self.parts = parts_dir(self.path)
        self.width, self.height, self.n_lights = int(width), int(height), int(n_lights)
        self.plan_hash = plan_hash
        self.resumed = False
        self.count = 0
        self._background = False
        header = {"format": FORMAT, "version": VERSION, "width": self.width, "height": self.height,
                  "n_lights": self.n_lights, "plan_hash": plan_hash, "n_planned": int(n_planned)}
        header.update({k: json.dumps(v) if isinstance(v, list | dict) else v for k, v in (attrs or {}).items()})
        if resume and self._parts_plan() == plan_hash:
            for tmp in self.parts.glob(".*.tmp"):
                tmp.unlink()
            self.count = self._consecutive_parts()
            with h5py.File(self.parts / "header.h5", "r") as f:
                self._background = "background" in f
            self.resumed = True
            return
        if resume and self._complete_rows() is not None:  # finished already: nothing to write
            self.count, self._background, self.resumed = self._complete_rows() or 0, True, True
            return
        if self.parts.exists():
            shutil.rmtree(self.parts)
        self.parts.mkdir(parents=True)
        self._write_part("header.h5", attrs=header)
        if resume and self.path.exists():
            self._adopt_single_file()
            self.resumed = self.count > 0 or self._background

    # ---------------------------------------------------------------- parts
    def _parts_plan(self) -> str | None:
        import h5py

        try:
            with h5py.File(self.parts / "header.h5", "r") as f:
                v = f.attrs.get("plan_hash")
        except (OSError, FileNotFoundError):
            return None
        return v.decode() if isinstance(v, bytes) else (None if v is None else str(v))

    def _complete_rows(self) -> int | None:
        """Images in a complete set of this plan at :attr:`path` (None: no such set)."""
        import h5py

        try:
            with h5py.File(self.path, "r") as f:
                if (f.attrs.get("format") == FORMAT and f.attrs.get("plan_hash") == self.plan_hash
                        and bool(f.attrs.get("complete", False)) and "images" in f):
                    return int(f["images"].shape[0])
        except (OSError, FileNotFoundError):
            pass
        return None

    def _consecutive_parts(self) -> int:
        n = 0
        while (self.parts / _image_part(n)).is_file():
            n += 1
        return n

    def _write_part(self, name: str, *, attrs: dict[str, Any] | None = None,
                    data: dict[str, Any] | None = None) -> None:
        """One part file, written under a temporary name and renamed into place."""
        import h5py

        from lfd.atomic import durable_replace

        tmp = self.parts / f".{name}.tmp"
        with h5py.File(tmp, "w") as f:
            for k, v in (attrs or {}).items():
                f.attrs[k] = v
            for k, v in (data or {}).items():
                arr = np.asarray(v)
                if arr.dtype.kind in "UO":
                    f.create_dataset(k, data=str(v), dtype=h5py.string_dtype())
                else:
                    f.create_dataset(k, data=arr, compression="gzip" if arr.size > 4096 else None)
        durable_replace(tmp, self.parts / name)

    def _adopt_single_file(self) -> None:
        """Continue an incomplete set of the same plan written as one file (older versions): its rows
        become parts. A file of another plan, a complete one or an unreadable one is left alone."""
        import h5py

        try:
            with h5py.File(self.path, "r") as f:
                ok = (f.attrs.get("format") == FORMAT and f.attrs.get("plan_hash") == self.plan_hash
                      and not bool(f.attrs.get("complete", False)) and "images" in f
                      and f["images"].shape[1:] == (self.height, self.width, 3))
                if not ok:
                    return
                if "background" in f:
                    self.set_background(f["background"][()], f["background_camera_pose"][()])
                keys = ("images", *_PER_IMAGE, *[k for k in _OPTIONAL if k in f])
                n = min(int(f[k].shape[0]) for k in keys)
                for i in range(n):
                    row = {k: f[k][i] for k in keys}
                    row = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in row.items()}
                    self._write_part(_image_part(i), data={("image" if k == "images" else k): v
                                                           for k, v in row.items()})
                self.count = n
        except OSError:
            return

    # ---------------------------------------------------------------- the writer's API
    @property
    def has_background(self) -> bool:
        return self._background

    def set_background(self, image: npt.ArrayLike, camera_pose: npt.ArrayLike) -> None:
        """Store the empty-cross background image (H, W, 3) uint8 and its cam2world (4, 4)."""
        import h5py

        img = np.asarray(image, dtype=np.uint8)
        if img.shape != (self.height, self.width, 3):
            raise DataFileError(f"background: expected shape {(self.height, self.width, 3)}, got {img.shape}")
        with h5py.File(self.parts / "header.h5", "r") as f:
            attrs = dict(f.attrs.items())
        self._write_part("header.h5", attrs=attrs, data={
            "background": img, "background_camera_pose": np.asarray(camera_pose, dtype=np.float64)})
        self._background = True

    def append(self, rec: ImageRecord) -> None:
        """Write one image and its record as the next part."""
        img = np.asarray(rec.image, dtype=np.uint8)
        if img.shape != (self.height, self.width, 3):
            raise DataFileError(f"image: expected shape {(self.height, self.width, 3)}, got {img.shape}")
        self._write_part(_image_part(self.count), data={
            "image": img, "labels": rec.label, "split": rec.split, "yaw": float(rec.yaw),
            "offset": np.asarray(rec.offset, dtype=float).reshape(2),
            "object_position": np.asarray(rec.object_position, dtype=float).reshape(3),
            "light_pos": np.asarray(rec.light_pos, dtype=float).reshape(self.n_lights, 3),
            "light_diffuse": np.asarray(rec.light_diffuse, dtype=float).reshape(self.n_lights, 3),
            "camera_pose": np.asarray(rec.camera_pose, dtype=float).reshape(4, 4),
            "view_uv": np.full(2, np.nan) if rec.view_uv is None else np.asarray(rec.view_uv, dtype=float).reshape(2),
            "placement": str(rec.placement)})
        self.count += 1

    def mark_complete(self) -> None:
        """Build the image-set file from the parts (temporary file + rename), then remove the parts."""
        import shutil

        import h5py

        from lfd.atomic import atomic_write

        if not self.parts.is_dir():
            return
        n = self._consecutive_parts()
        h, w, n_l = self.height, self.width, self.n_lights
        sdt = h5py.string_dtype()
        with atomic_write(self.path) as tmp, h5py.File(tmp, "w") as f, \
                h5py.File(self.parts / "header.h5", "r") as hdr:
            for k, v in hdr.attrs.items():
                if k != "n_lights":
                    f.attrs[k] = v
            f.attrs["complete"] = True
            for k in ("background", "background_camera_pose"):
                if k in hdr:
                    f.create_dataset(k, data=hdr[k][()], compression="gzip" if k == "background" else None)
            f.create_dataset("images", shape=(n, h, w, 3), dtype=np.uint8, chunks=(1, h, w, 3), compression="gzip",
                             compression_opts=4)
            shapes: dict[str, tuple[tuple[int, ...], Any]] = {
                "labels": ((), sdt), "split": ((), sdt), "placement": ((), sdt), "yaw": ((), np.float64),
                "offset": ((2,), np.float64), "object_position": ((3,), np.float64), "view_uv": ((2,), np.float64),
                "light_pos": ((n_l, 3), np.float64), "light_diffuse": ((n_l, 3), np.float64),
                "camera_pose": ((4, 4), np.float64)}
            for k, (shape, dt) in shapes.items():
                f.create_dataset(k, shape=(n, *shape), dtype=dt, maxshape=(None, *shape))
            for i in range(n):
                with h5py.File(self.parts / _image_part(i), "r") as part:
                    f["images"][i] = part["image"][()]
                    for k in shapes:
                        v = part[k][()]
                        f[k][i] = v.decode() if isinstance(v, bytes) else v
        shutil.rmtree(self.parts)

    def close(self) -> None:
        """Nothing to close: every part is complete on disk once written."""

    def __enter__(self) -> ImageSetWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def parts_dir(path: str | Path) -> Path:
    """The folder of an image set's per-image files while it is being collected: ``<file>.parts``."""
    p = Path(path)
    return p.with_name(p.name + ".parts")


def _image_part(i: int) -> str:
    return f"img_{i:05d}.h5"


def load_image_set(path: str | Path, *, require_complete: bool = False) -> ImageSet:
    """Read an image set written by :class:`ImageSetWriter`.

    Raises:
        DataFileError: the file is missing, not HDF5, not an image set, lacks a dataset, or (with
            ``require_complete``) its collection was interrupted.
    """
    import h5py

    path = Path(path)
    if not path.is_file():
        if parts_dir(path).is_dir():
            raise DataFileError(f"image set {path} is incomplete (collection interrupted); rerun the same "
                                "`lfd collect images` command to finish it")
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
