"""A push dataset (object x surface): one HDF5 file indexing one small HDF5 file per finished trial.

Files::

    pushes.h5                  the index: attributes below, and per trial an HDF5 external link
                               ``trial_XXXXX -> pushes.h5.parts/trial_XXXXX.h5:/`` (plain ``h5py`` readers
                               see ordinary ``trial_XXXXX`` groups; keep the ``.parts`` folder beside it)
    pushes.h5.parts/           the trials, one file each (the data; written once, never modified)
        trial_00042.h5

Layout (schema version 2: a trial's numeric vectors are float64 arrays; version 1 stored them as JSON text;
``docs/reference/file-formats.md`` documents every field)::

    /                       attrs: object, surface, seed, lfd_version, schema_version, created,
                                   plus the collection options (directions, keep_reachable, ...)
    /trial_00000            attrs: index, seed, flags and push parameters (see TrialRecord)
        time                (T,)   s since the push started, vision sampling times (>= 5 Hz)
        vision_pos          (T, 3) vision estimate of the object position [m, world] (NaN = not seen)
        true_pos            (T, 3) ground-truth object centre [m, world] (for scoring only)
        true_quat           (T, 4) ground-truth object orientation (w, x, y, z)
        joints/time         (J,)   s, every control step (100 Hz) of the whole trial
        joints/q, joints/dq (J, 6) joint angles [rad] and velocities [rad/s]
        joints/tcp          (J, 3) tool position [m, world]
        images/<cam>/time   (K,)   s
        images/<cam>/jpeg   (K,)   variable-length uint8: JPEG bytes of each frame
        cloud_start/points  (N, 3) float32, cloud_start/colors (N, 3) uint8: the pass-through cloud
        cloud_end/...              (voxel-downsampled), and object_start/..., object_end/...: the
                                   object's own filtered points

Crash safety (a SIGKILL at any instant loses at most the trial in progress and never damages a
finished one): no HDF5 file is ever modified in place. A finished trial is written to
``.parts/.trial_XXXXX.h5.tmp``, flushed to disk and renamed to ``trial_XXXXX.h5`` (``os.replace``: atomic);
the index ``pushes.h5`` is then rebuilt beside itself (``pushes.h5.tmp``) and renamed over the old one.
A kill before the first rename leaves a ``.tmp`` file, removed on the next open; a kill between the two
renames leaves a finished part the index does not link yet: readers find trials from the ``.parts``
folder (the index only supplies the attributes), and the next writer relinks it. Files of the older
single-file layout (trial groups inside ``pushes.h5``) are read as they are, and moved into parts the
first time a collection resumes them.
"""

from __future__ import annotations

import json
import re
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

import lfd
from lfd.atomic import durable_replace
from lfd.errors import DataFileError

#: Version 2 stores a trial's numeric vectors (positions, poses) as float64 arrays; version 1 stored them as JSON
#: text. Both read the same (:func:`vector_attr`); a version-1 file being resumed keeps its own form.
SCHEMA_VERSION = 2
TRIAL_RE = re.compile(r"^trial_(\d{5,})$")
PART_RE = re.compile(r"^trial_(\d{5,})\.h5$")


def trial_name(index: int) -> str:
    """Group name of trial ``index``: ``trial_00042``."""
    return f"trial_{int(index):05d}"


@dataclass
class TrialRecord:
    """Everything recorded about one trial, ready to write.

    Attributes:
        index: trial number in the dataset (0-based).
        attrs: scalar attributes (numbers, bools, strings); dict/list values are stored as JSON.
        arrays: datasets by slash path inside the trial group (``"joints/q"``, ...).
        images: per camera, (times (K,) [s], list of K encoded frames as bytes).
    """

    index: int
    attrs: dict[str, Any] = field(default_factory=dict)
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    images: dict[str, tuple[np.ndarray, list[bytes]]] = field(default_factory=dict)


def _is_vector(value: Any) -> bool:
    return isinstance(value, list | tuple) and len(value) > 0 and all(
        isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool | np.bool_) for v in value)


def _attr_value(value: Any, *, vectors: bool = False) -> Any:
    """An attribute as stored: numeric vectors as float64 arrays (``vectors``, schema 2) or JSON, other
    lists and dicts as JSON, None as ""."""
    if vectors and _is_vector(value):
        return np.asarray(value, dtype=np.float64)
    if isinstance(value, dict | list | tuple):
        return json.dumps(value)
    if value is None:
        return ""
    if isinstance(value, np.generic):
        return value.item()
    return value


def vector_attr(value: Any) -> np.ndarray:
    """A numeric vector attribute of a trial as a float64 array, whichever schema wrote it (JSON text or an
    array); an empty or missing value (``""``, None) gives an empty array."""
    if isinstance(value, bytes):
        value = value.decode()
    if isinstance(value, str):
        value = json.loads(value) if value else []
    return np.asarray([] if value is None else value, dtype=np.float64).ravel()


def _plain_attr(value: Any) -> Any:
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    return value


class PushDataset:
    """A push dataset. Open with :meth:`open`; every write creates new files and renames them into place."""

    def __init__(self, path: Path, attrs: dict[str, Any]) -> None:
        self.path = path
        self.attrs = attrs
        self._pending_recovery: list[str] | None = None  # a writer's clean-up, done before its first write

    @property
    def parts_dir(self) -> Path:
        """The folder of the per-trial files: ``<file>.parts`` beside the index file."""
        return parts_dir(self.path)

    # ---------------------------------------------------------------- opening
    @staticmethod
    def _h5(path: Path, mode: str, retries: int = 25) -> h5py.File:
        """Open the file; while another process holds it (HDF5 file lock, e.g. a reader peeking
        during a collection) retry for about 5 s before calling it unreadable."""
        for attempt in range(retries + 1):
            try:
                return h5py.File(path, mode)
            except OSError as exc:
                # HDF5 says "unable to lock file, errno = 11, ... 'Resource temporarily unavailable'"; a bare
                # "lock" would also match a truncated file's "sblock->base_addr" and wait 5 s for nothing
                text = str(exc).lower()
                locked = "unable to lock" in text or "resource temporarily unavailable" in text
                if locked and attempt < retries:
                    time.sleep(0.2)
                    continue
                raise DataFileError(
                    f"{path} is not a readable HDF5 push dataset (corrupt or truncated file: {exc}). "
                    "Move it away or choose another --out.") from None
        raise AssertionError("unreachable")

    @classmethod
    def open(cls, path: str | Path, *, create: dict[str, Any] | None = None) -> PushDataset:
        """Open an existing dataset, or create it with the attributes ``create``.

        With ``create`` (a writer) and an existing file, the file's ``object``, ``surface`` and ``seed``
        must match (resuming a different collection into it is refused); before the first
        :meth:`write_trial`, leftovers of a killed writer are cleaned up and the index is rebuilt from the
        finished parts.

        Raises:
            DataFileError: missing (without ``create``), corrupt, or another dataset's file.
        """
        path = Path(path)
        if not path.exists():
            if create is None:
                raise DataFileError(f"push dataset not found: {path}")
            if path.is_symlink():
                raise DataFileError(f"{path} is a broken symbolic link")
            attrs = {k: _attr_value(v) for k, v in create.items()}
            attrs.update({"lfd_version": lfd.__version__, "schema_version": SCHEMA_VERSION,
                          "created": time.strftime("%Y-%m-%dT%H:%M:%S")})
            ds = cls(path, {k: _plain_attr(v) for k, v in attrs.items()})
            if ds.parts_dir.exists():  # parts whose index was deleted: never adopted into a new dataset
                ds.parts_dir.rename(ds.parts_dir.with_name(f"{ds.parts_dir.name}.orphaned-{time.strftime('%Y%m%dT%H%M%S')}"))
            ds._rebuild_index()
            return ds
        if path.is_dir():
            raise DataFileError(f"{path} is a folder, not a push dataset file")
        try:
            with cls._h5(path, "r") as f:
                attrs = {k: _plain_attr(v) for k, v in f.attrs.items()}
                embedded = [n for n in f if TRIAL_RE.match(n) and not _is_external(f, n)]
        except DataFileError:
            raise
        except (OSError, KeyError, RuntimeError) as exc:
            raise DataFileError(f"{path}: damaged push dataset ({exc})") from None
        if "schema_version" not in attrs or "object" not in attrs:
            raise DataFileError(f"{path} is an HDF5 file but not a push dataset (no object/schema_version attributes)")
        ds = cls(path, attrs)
        if create is not None:
            for key in ("object", "surface", "seed"):
                if key in create and str(attrs.get(key)) != str(create[key]):
                    raise DataFileError(f"{path} holds a dataset with {key}={attrs.get(key)!r}, not "
                                        f"{create[key]!r}; choose another --out to start a new one")
            ds._pending_recovery = embedded  # nothing is written until the first trial (a refused resume
        return ds                          # leaves the files byte-identical)

    def _recover(self, embedded: list[str]) -> None:
        """Writer start-up: drop unfinished temporaries, move trials of the single-file layout into parts
        (each atomically), and rebuild the index over every finished part."""
        folder = self.parts_dir
        if folder.is_dir():
            for tmp in folder.glob(".*.tmp"):
                tmp.unlink()
        for name in embedded:
            index = int(TRIAL_RE.match(name).group(1))  # type: ignore[union-attr]
            target = self._part(index)
            if target.exists():
                continue
            folder.mkdir(parents=True, exist_ok=True)
            tmp = folder / f".{target.name}.tmp"
            with self._h5(self.path, "r") as src, h5py.File(tmp, "w") as dst:
                g = src[name]
                for k, v in g.attrs.items():
                    dst.attrs[k] = v
                for key in g:
                    src.copy(g[key], dst, name=key)
            durable_replace(tmp, target)
        self._rebuild_index()

    def _part(self, index: int) -> Path:
        return self.parts_dir / f"{trial_name(index)}.h5"

    def _rebuild_index(self) -> None:
        """Write the index (attributes + one external link per finished part) beside the old one, then
        rename it over it."""
        tmp = self.path.with_name(f".{self.path.name}.tmp")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with h5py.File(tmp, "w") as f:
            for k, v in self.attrs.items():
                f.attrs[k] = _attr_value(v)
            for index in self._part_indices():
                f[trial_name(index)] = h5py.ExternalLink(f"{self.parts_dir.name}/{trial_name(index)}.h5", "/")
        durable_replace(tmp, self.path)

    def _part_indices(self) -> list[int]:
        folder = self.parts_dir
        if not folder.is_dir():
            return []
        return sorted(int(m.group(1)) for p in folder.iterdir() if (m := PART_RE.match(p.name)))

    # ---------------------------------------------------------------- writing
    def write_trial(self, record: TrialRecord) -> None:
        """Write one complete trial: its own file (temporary name, flushed, renamed), then the index."""
        if self._pending_recovery is not None:
            self._recover(self._pending_recovery)
            self._pending_recovery = None
        target = self._part(record.index)
        if record.index in self._sources():
            raise DataFileError(f"{self.path}: trial {record.index} already recorded")
        self.parts_dir.mkdir(parents=True, exist_ok=True)
        tmp = self.parts_dir / f".{target.name}.tmp"
        with h5py.File(tmp, "w") as g:
            g.attrs["index"] = int(record.index)
            vectors = int(self.attrs.get("schema_version", SCHEMA_VERSION)) >= 2
            for k, v in record.attrs.items():
                g.attrs[k] = _attr_value(v, vectors=vectors)
            for key, arr in record.arrays.items():
                arr = np.asarray(arr)
                big = arr.size > 2048
                g.create_dataset(key, data=arr, compression="gzip" if big else None,
                                 compression_opts=4 if big else None)
            for cam, (times, frames) in record.images.items():
                cg = g.create_group(f"images/{cam}")
                cg.create_dataset("time", data=np.asarray(times, dtype=np.float64))
                ds = cg.create_dataset("jpeg", (len(frames),), dtype=h5py.vlen_dtype(np.uint8))
                for i, b in enumerate(frames):
                    ds[i] = np.frombuffer(b, dtype=np.uint8)
        durable_replace(tmp, target)
        self._rebuild_index()

    # ---------------------------------------------------------------- reading
    def _sources(self) -> dict[int, tuple[Path, str]]:
        """Where each finished trial lives: (file, group) - its part, or a group of a single-file layout."""
        out: dict[int, tuple[Path, str]] = {}
        with self._h5(self.path, "r") as f:
            for n in f:
                if (m := TRIAL_RE.match(n)) and not _is_external(f, n):
                    out[int(m.group(1))] = (self.path, n)
        for index in self._part_indices():
            out[index] = (self._part(index), "/")
        return dict(sorted(out.items()))

    @contextmanager
    def _trial_group(self, index: int, sources: dict[int, tuple[Path, str]] | None = None) -> Iterator[h5py.Group]:
        src = (sources or self._sources()).get(index)
        if src is None:
            raise DataFileError(f"{self.path}: no trial {index}. Recorded trials: {len(self.indices())}")
        try:
            with self._h5(src[0], "r") as f:
                yield f[src[1]]
        except KeyError as exc:
            raise DataFileError(f"{src[0]}: damaged trial {index} ({exc})") from None

    def indices(self) -> list[int]:
        """Indices of the complete trials, sorted."""
        return list(self._sources())

    def __len__(self) -> int:
        return len(self.indices())

    def trial_attrs(self) -> dict[int, dict[str, Any]]:
        """Attributes of every complete trial, by index."""
        sources = self._sources()
        out = {}
        for index in sources:
            with self._trial_group(index, sources) as g:
                out[index] = {k: _plain_attr(v) for k, v in g.attrs.items()}
        return out

    def read_dataset(self, index: int, key: str) -> np.ndarray | None:
        """One dataset of trial ``index`` (``None`` if the trial has no ``key``)."""
        with self._trial_group(index) as g:
            return np.asarray(g[key][()]) if key in g else None

    def read_trial(self, index: int) -> dict[str, Any]:
        """One trial as a dict: ``attrs`` plus every dataset by path (images as lists of bytes)."""
        with self._trial_group(index) as g:
            out: dict[str, Any] = {"attrs": {k: _plain_attr(v) for k, v in g.attrs.items()}}

            def visit(key: str, obj: Any) -> None:
                if isinstance(obj, h5py.Dataset):
                    if obj.dtype.kind == "O":
                        out[key] = [bytes(x) for x in obj[()]]
                    else:
                        out[key] = obj[()]

            g.visititems(visit)
            return out

    def __iter__(self) -> Iterator[dict[str, Any]]:
        for i in self.indices():
            yield self.read_trial(i)


def parts_dir(path: str | Path) -> Path:
    """The per-trial folder of the dataset file ``path``: ``<path>.parts``."""
    p = Path(path)
    return p.with_name(p.name + ".parts")


def _is_external(f: h5py.File, name: str) -> bool:
    return isinstance(f.get(name, getlink=True), h5py.ExternalLink)


def pack_dataset(source: str | Path, out: str | Path) -> Path:
    """Write the push dataset ``source`` (an index and its ``.parts`` folder) as one self-contained HDF5 file
    ``out``: the same root attributes and every finished trial as an ordinary group (no external links), so a
    single file can be copied or sent and opens in any HDF5 reader and in :meth:`PushDataset.open` alike
    (a writer resuming into it first moves the trials back into parts). Written to a temporary name and renamed.

    Raises:
        DataFileError: ``source`` is not a push dataset, or ``out`` is ``source`` itself.
    """
    ds = PushDataset.open(source)
    out = Path(out)
    if out.resolve() == ds.path.resolve():
        raise DataFileError(f"{out}: the packed file must not replace its source; choose another path")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    with h5py.File(tmp, "w") as dst:
        for k, v in ds.attrs.items():
            dst.attrs[k] = _attr_value(v)
        for index, (path, group) in ds._sources().items():
            with PushDataset._h5(path, "r") as src:
                g = dst.create_group(trial_name(index))
                for k, v in src[group].attrs.items():
                    g.attrs[k] = v
                for key in src[group]:
                    src.copy(src[group][key], g, name=key)
    durable_replace(tmp, out)
    return out


__all__ = ["SCHEMA_VERSION", "PushDataset", "TrialRecord", "pack_dataset", "parts_dir", "trial_name", "vector_attr"]


# ---------------------------------------------------------------------------------------------- training arrays
@dataclass(frozen=True)
class PushArrays:
    """Training arrays of one push dataset (or several, concatenated): one row per usable push.

    Inputs and targets are the robot's **vision** estimates; the ground truth rides along for scoring.

    Attributes:
        start_xy: (N, 2) vision position before the push [m, world] (X0, Y0).
        theta: (N,) push direction [rad, world] (0 = +x).
        distance: (N,) commanded push length [m].
        end_xy: (N, 2) vision position after the push (and the roll-out) [m, world] (Xf, Yf).
        start_true, end_true: (N, 2) ground-truth centre before/after [m, world] (scoring only).
        index: (N,) trial index in its file.
        object, surface: (N,) object and surface name of each row.
        counts: trials in the file(s) and why the others were left out: ``trials``, ``used``,
            ``skipped`` (no plannable push), ``toppled``, ``stuck``, ``no_vision`` (start or end not seen).
        object_yaw: (N,) vision yaw of the object before the push [rad, world], from its filtered points
            (``object_start/points``) by :func:`lfd.perception.object_orientation.object_yaw` under the
            object's symmetry (brick modulo pi, duck head/tail resolved, ball NaN); None = not available.
    """

    start_xy: np.ndarray
    theta: np.ndarray
    distance: np.ndarray
    end_xy: np.ndarray
    start_true: np.ndarray
    end_true: np.ndarray
    index: np.ndarray
    object: np.ndarray
    surface: np.ndarray
    counts: dict[str, int]
    object_yaw: np.ndarray | None = None

    def yaw_or_nan(self) -> np.ndarray:
        """:attr:`object_yaw`, or NaN per row when it is not available."""
        return np.full(len(self), np.nan) if self.object_yaw is None else self.object_yaw

    def __len__(self) -> int:
        return len(self.theta)

    def subset(self, rows: Any) -> PushArrays:
        """The rows ``rows`` (indices or mask); ``counts`` are kept (they describe the source)."""
        return PushArrays(self.start_xy[rows], self.theta[rows], self.distance[rows], self.end_xy[rows],
                          self.start_true[rows], self.end_true[rows], self.index[rows], self.object[rows],
                          self.surface[rows], dict(self.counts),
                          None if self.object_yaw is None else self.object_yaw[rows])

    @staticmethod
    def concat(parts: list[PushArrays]) -> PushArrays:
        """Rows of several datasets, one after another (counts summed)."""
        if not parts:
            raise DataFileError("no push datasets given")
        counts: dict[str, int] = {}
        for p in parts:
            for k, v in p.counts.items():
                counts[k] = counts.get(k, 0) + v
        cat = np.concatenate
        return PushArrays(cat([p.start_xy for p in parts]), cat([p.theta for p in parts]),
                          cat([p.distance for p in parts]), cat([p.end_xy for p in parts]),
                          cat([p.start_true for p in parts]), cat([p.end_true for p in parts]),
                          cat([p.index for p in parts]), cat([p.object for p in parts]),
                          cat([p.surface for p in parts]), counts,
                          None if all(p.object_yaw is None for p in parts) else cat([p.yaw_or_nan() for p in parts]))


def _xy(value: Any) -> np.ndarray:
    a = vector_attr(value)
    return a[:2] if a.size >= 2 else np.full(2, np.nan)


def dataset_obstacles(dataset: PushDataset) -> int:
    """How many fixed obstacles a push dataset was collected with (its ``obstacles`` attribute; 0: the empty
    table, as every file without the attribute)."""
    try:
        return int(dataset.attrs.get("obstacles", 0) or 0)
    except (TypeError, ValueError):
        raise DataFileError(f"{dataset.path}: its 'obstacles' attribute is not a number") from None


def refuse_obstacles(dataset: PushDataset, use: str = "a push model") -> None:
    """Refuse a dataset collected with obstacles where ``use`` cannot take them into account.

    Raises:
        DataFileError: naming the file, its obstacles and what is expected."""
    n = dataset_obstacles(dataset)
    if n:
        raise DataFileError(f"{dataset.path} was collected with {n} obstacles on the table: its pushes that ended "
                            f"against a box would teach {use} what the boxes did; expected a dataset collected "
                            "without --obstacles")


def stack_pushes(dataset: PushDataset | str | Path, *, min_trials: int = 1, allow_obstacles: bool = False
                 ) -> PushArrays:
    """Training arrays from a push dataset's executed trials (like ``stack_demos`` for demos).

    Left out, and counted in ``counts``: skipped trials (no push was executed), toppled and stuck
    pushes, and pushes whose start or end the vision did not see. Slipped pushes are kept: they are
    what the object does.

    A dataset collected with obstacles is refused unless ``allow_obstacles`` (the push models know nothing
    of boxes).

    Raises:
        DataFileError: the file is missing/not a push dataset, was collected with obstacles, or fewer than
            ``min_trials`` pushes are usable.
    """
    ds = dataset if isinstance(dataset, PushDataset) else PushDataset.open(dataset)
    if not allow_obstacles:
        refuse_obstacles(ds)
    attrs = ds.trial_attrs()
    counts = {"trials": len(attrs), "used": 0, "skipped": 0, "toppled": 0, "stuck": 0, "no_vision": 0}
    rows: list[tuple[Any, ...]] = []
    for idx, a in attrs.items():
        if not bool(a.get("executed", False)) or bool(a.get("skipped", False)):
            counts["skipped"] += 1
            continue
        if bool(a.get("toppled", False)):
            counts["toppled"] += 1
            continue
        if bool(a.get("stuck", False)):
            counts["stuck"] += 1
            continue
        try:
            s, e = _xy(a["start_pos_vision"]), _xy(a["end_pos_vision"])
            st, et = _xy(a["start_pos_true"]), _xy(a["end_pos_true"])
            theta, dist = float(a["theta"]), float(a["distance"])
        except (KeyError, TypeError, ValueError) as exc:
            raise DataFileError(f"{ds.path}: trial {idx} lacks the push fields ({exc}); "
                                "is this a push dataset of schema_version 1?") from None
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(e)) and np.isfinite(theta) and np.isfinite(dist)):
            counts["no_vision"] += 1
            continue
        rows.append((s, theta, dist, e, st, et, idx))
    counts["used"] = len(rows)
    obj = str(ds.attrs.get("object", ""))
    yaws = _start_yaws(ds, [r[6] for r in rows], obj)
    if len(rows) < max(1, min_trials):
        raise DataFileError(f"{ds.path}: {len(rows)} usable pushes (need {max(1, min_trials)}); of "
                            f"{counts['trials']} trials {counts['skipped']} skipped, {counts['toppled']} toppled, "
                            f"{counts['stuck']} stuck, {counts['no_vision']} not seen by the vision")
    surf = str(ds.attrs.get("surface", ""))
    n = len(rows)
    return PushArrays(
        start_xy=np.array([r[0] for r in rows]), theta=np.array([r[1] for r in rows]),
        distance=np.array([r[2] for r in rows]), end_xy=np.array([r[3] for r in rows]),
        start_true=np.array([r[4] for r in rows]), end_true=np.array([r[5] for r in rows]),
        index=np.array([r[6] for r in rows], dtype=int), object=np.array([obj] * n), surface=np.array([surf] * n),
        counts=counts, object_yaw=yaws)


def _start_yaws(ds: PushDataset, indices: list[int], object_name: str) -> np.ndarray:
    """Vision yaw [rad] before the push of the trials ``indices``, from ``object_start/points``
    (NaN where a trial has no points or the object has no yaw)."""
    from lfd.perception.object_orientation import object_yaw, symmetry_of

    sym = symmetry_of(object_name)
    out = np.full(len(indices), np.nan)
    if sym == "round" or not indices:
        return out
    for k, idx in enumerate(indices):
        points = ds.read_dataset(idx, "object_start/points")
        if points is not None:
            out[k] = object_yaw(np.asarray(points, dtype=float), sym)
    return out


__all__ += ["PushArrays", "dataset_obstacles", "refuse_obstacles", "stack_pushes"]
