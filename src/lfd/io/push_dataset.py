"""One HDF5 file per push dataset (object x surface): a group per trial, crash-safe and resumable.

Layout (schema version 1; the README's "pushing" section documents every field)::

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

Crash safety: each trial is written into a group ``_partial_trial_XXXXX`` that is renamed to
``trial_XXXXX`` once complete, and the file is flushed and closed after every trial (it is open
only for those milliseconds). Opening removes any ``_partial_*`` group left by a kill, so a killed
collection loses at most the trials in progress.
"""

from __future__ import annotations

import json
import re
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

import lfd
from lfd.errors import DataFileError

SCHEMA_VERSION = 1
TRIAL_RE = re.compile(r"^trial_(\d{5,})$")
PARTIAL_PREFIX = "_partial_"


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


def _attr_value(value: Any) -> Any:
    if isinstance(value, dict | list | tuple):
        return json.dumps(value)
    if value is None:
        return ""
    if isinstance(value, np.generic):
        return value.item()
    return value


def _plain_attr(value: Any) -> Any:
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    return value


class PushDataset:
    """A push dataset file. Open with :meth:`open`; every write opens and closes the file."""

    def __init__(self, path: Path, attrs: dict[str, Any]) -> None:
        self.path = path
        self.attrs = attrs

    # ---------------------------------------------------------------- opening
    @staticmethod
    def _h5(path: Path, mode: str, retries: int = 25) -> h5py.File:
        """Open the file; while another process holds it (HDF5 file lock, e.g. a reader peeking
        during a collection) retry for about 5 s before calling it unreadable."""
        for attempt in range(retries + 1):
            try:
                return h5py.File(path, mode)
            except OSError as exc:
                locked = "lock" in str(exc).lower() or "resource temporarily unavailable" in str(exc).lower()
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

        With ``create`` and an existing file, the file's ``object``, ``surface`` and ``seed`` must
        match (resuming a different collection into it is refused). Partial trial groups left by
        a killed writer are removed.

        Raises:
            DataFileError: missing (without ``create``), corrupt, or another dataset's file.
        """
        path = Path(path)
        if not path.exists():
            if create is None:
                raise DataFileError(f"push dataset not found: {path}")
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(path.name + ".creating")
            with cls._h5(tmp, "w") as f:
                for k, v in create.items():
                    f.attrs[k] = _attr_value(v)
                f.attrs["lfd_version"] = lfd.__version__
                f.attrs["schema_version"] = SCHEMA_VERSION
                f.attrs["created"] = time.strftime("%Y-%m-%dT%H:%M:%S")
            tmp.replace(path)
        mode = "r" if create is None else "a"
        try:
            with cls._h5(path, mode) as f:
                attrs = {k: _plain_attr(v) for k, v in f.attrs.items()}
                if "schema_version" not in attrs or "object" not in attrs:
                    raise DataFileError(f"{path} is an HDF5 file but not a push dataset "
                                        "(no object/schema_version attributes)")
                if create is not None:
                    for key in ("object", "surface", "seed"):
                        if key in create and str(attrs.get(key)) != str(create[key]):
                            raise DataFileError(
                                f"{path} holds a dataset with {key}={attrs.get(key)!r}, not "
                                f"{create[key]!r}; choose another --out to start a new one")
                    for name in [n for n in f if n.startswith(PARTIAL_PREFIX)]:
                        del f[name]
                    f.flush()
        except DataFileError:
            raise
        except (OSError, KeyError, RuntimeError) as exc:
            raise DataFileError(f"{path}: damaged push dataset ({exc})") from None
        return cls(path, attrs)

    # ---------------------------------------------------------------- writing
    def write_trial(self, record: TrialRecord) -> None:
        """Write one complete trial (atomically: temporary group, then rename, flush, close)."""
        final = trial_name(record.index)
        tmp = PARTIAL_PREFIX + final
        with self._h5(self.path, "a") as f:
            if final in f:
                raise DataFileError(f"{self.path}: trial {record.index} already recorded")
            if tmp in f:
                del f[tmp]
            g = f.create_group(tmp)
            g.attrs["index"] = int(record.index)
            for k, v in record.attrs.items():
                g.attrs[k] = _attr_value(v)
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
            f.flush()
            f.move(tmp, final)
            f.flush()

    # ---------------------------------------------------------------- reading
    def indices(self) -> list[int]:
        """Indices of the complete trials, sorted."""
        with self._h5(self.path, "r") as f:
            return sorted(int(m.group(1)) for n in f if (m := TRIAL_RE.match(n)))

    def __len__(self) -> int:
        return len(self.indices())

    def trial_attrs(self) -> dict[int, dict[str, Any]]:
        """Attributes of every complete trial, by index."""
        out = {}
        with self._h5(self.path, "r") as f:
            for n in f:
                if m := TRIAL_RE.match(n):
                    out[int(m.group(1))] = {k: _plain_attr(v) for k, v in f[n].attrs.items()}
        return dict(sorted(out.items()))

    def read_trial(self, index: int) -> dict[str, Any]:
        """One trial as a dict: ``attrs`` plus every dataset by path (images as lists of bytes)."""
        with self._h5(self.path, "r") as f:
            name = trial_name(index)
            if name not in f:
                raise DataFileError(f"{self.path}: no trial {index}. Recorded trials: {len(self.indices())}")
            g = f[name]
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


__all__ = ["SCHEMA_VERSION", "PushDataset", "TrialRecord", "trial_name"]
