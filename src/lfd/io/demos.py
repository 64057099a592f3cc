"""Demonstration files: LASA ``.mat``, the project's HDF5 schema ``lfd.demos/1``, and CSV.

HDF5 schema ``lfd.demos/1`` (fixed; the kinesthetic-teaching stage writes it with :func:`write_demos`):

- root attrs: ``lfd_schema = "lfd.demos/1"``, ``task`` (str), ``frame`` (str), ``units = "m"``;
- one group per demonstration ``demo_000``, ``demo_001``, ... with datasets ``t (T,)`` [s],
  ``pos (T, d)`` [m], optional ``vel (T, d)`` [m/s], ``joints (T, n)`` [rad], ``quat (T, 4)`` (w, x, y, z),
  and group attr ``target (d,)``.

When ``vel`` is absent it is ``np.gradient(pos, t)``. LASA and CSV demonstrations end at their target
(target = last sample). For training, positions are taken relative to each demo's target.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from lfd.errors import DataFileError, InvalidInputError
from lfd.validation import describe_nonfinite

SCHEMA = "lfd.demos/1"
SUFFIXES = (".mat", ".h5", ".hdf5", ".csv")
MIN_SAMPLES = 3


@dataclass(frozen=True)
class Demo:
    """One demonstration.

    Attributes:
        t: times in [s], shape (T,), strictly increasing.
        pos: positions, shape (T, d), in the file's frame and units.
        vel: velocities, shape (T, d), units per second.
        target: the demonstration's target, shape (d,).
        name: where it came from (``file`` or ``file:demo``).
        joints: optional joint angles [rad], shape (T, n).
        quat: optional orientations (w, x, y, z), shape (T, 4).
    """

    t: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    target: np.ndarray
    name: str = ""
    joints: np.ndarray | None = None
    quat: np.ndarray | None = None

    @property
    def dim(self) -> int:
        """Dimension d of the positions."""
        return int(self.pos.shape[1])

    @property
    def rel(self) -> np.ndarray:
        """Positions relative to the target (target at the origin), shape (T, d)."""
        return self.pos - self.target

    def trim_rest(self, fraction: float) -> Demo:
        """Without its resting start and end: the samples before the speed ``|vel|`` first exceeds
        ``fraction`` x the demo's peak speed and after it last does, except the final sample (the point
        closest to where the demonstration ended, usually at the target), which is kept.

        Such samples (the hand has not started yet / has stopped) have velocity ~ 0 at a distance from
        the target; a DS fitted to them learns a field that barely moves there.

        Args:
            fraction: in [0, 1); 0 keeps everything.
        """
        fraction = float(fraction)
        if not 0.0 <= fraction < 1.0:
            raise InvalidInputError(f"fraction: expected 0 <= fraction < 1, got {fraction}")
        speed = np.linalg.norm(self.vel, axis=1)
        moving = np.flatnonzero(speed > fraction * speed.max())
        if fraction == 0.0 or moving.size == 0:
            return self
        keep = np.arange(moving[0], moving[-1] + 1)
        if keep[-1] != len(speed) - 1:
            keep = np.append(keep, len(speed) - 1)
        return Demo(self.t[keep], self.pos[keep], self.vel[keep], self.target, self.name,
                    None if self.joints is None else self.joints[keep],
                    None if self.quat is None else self.quat[keep])

    def subsample(self, step: int) -> Demo:
        """Every ``step``-th sample (times, positions, velocities, joints, quats)."""
        s = slice(None, None, int(step))
        return Demo(self.t[s], self.pos[s], self.vel[s], self.target, self.name,
                    None if self.joints is None else self.joints[s], None if self.quat is None else self.quat[s])


def _make_demo(name: str, t: np.ndarray, pos: np.ndarray, vel: np.ndarray | None,
               target: np.ndarray | None, joints: np.ndarray | None = None,
               quat: np.ndarray | None = None) -> Demo:
    t = np.asarray(t, dtype=float).ravel()
    pos = np.asarray(pos, dtype=float)
    if pos.ndim != 2 or pos.shape[1] < 1:
        raise DataFileError(f"{name}: pos has shape {pos.shape}, expected (T, d): one row per sample")
    T = pos.shape[0]
    if T < MIN_SAMPLES:
        raise DataFileError(f"{name}: too short ({T} samples; need at least {MIN_SAMPLES})")
    if t.shape != (T,):
        raise DataFileError(f"{name}: t has {t.size} samples but pos has {T}; expected one time per sample")
    for label, arr in (("t", t), ("pos", pos), ("vel", vel), ("target", target), ("joints", joints),
                       ("quat", quat)):
        if arr is not None and not np.all(np.isfinite(arr)):
            raise DataFileError(f"{name}: {label} {describe_nonfinite(np.asarray(arr, dtype=float))}; expected "
                                "finite numbers")
    if np.any(np.diff(t) <= 0):
        i = int(np.argmax(np.diff(t) <= 0))
        raise DataFileError(f"{name}: t is not strictly increasing (t[{i}] = {t[i]:g}, t[{i + 1}] = {t[i + 1]:g}); "
                            "expected increasing times [s]")
    if vel is None:
        vel = np.gradient(pos, t, axis=0)
    vel = np.asarray(vel, dtype=float)
    if vel.shape != pos.shape:
        raise DataFileError(f"{name}: vel has shape {vel.shape}, expected {pos.shape} like pos")
    tgt = pos[-1].copy() if target is None else np.asarray(target, dtype=float).ravel()
    if tgt.shape != (pos.shape[1],):
        raise DataFileError(f"{name}: target has shape {tgt.shape}, expected ({pos.shape[1]},)")
    for label, arr, width in (("joints", joints, None), ("quat", quat, 4)):
        if arr is not None and (arr.ndim != 2 or arr.shape[0] != T or (width and arr.shape[1] != width)):
            raise DataFileError(f"{name}: {label} has shape {arr.shape}, expected ({T}, {width or 'n'})")
    return Demo(t, pos, vel, tgt, name, joints, quat)


def load_lasa(path: str | Path) -> list[Demo]:
    """Read a LASA handwriting ``.mat`` file (``demos{n}.pos/.vel/.t``, 2 x T arrays; target = last sample)."""
    import scipy.io

    path = Path(path)
    try:
        mat = scipy.io.loadmat(path, squeeze_me=False)
    except Exception as exc:  # scipy raises several types for corrupt files
        raise DataFileError(f"{path}: not a readable .mat file ({exc})") from None
    if "demos" not in mat:
        raise DataFileError(f"{path}: no 'demos' variable (found {sorted(k for k in mat if not k.startswith('_'))})")
    demos = np.asarray(mat["demos"]).ravel()
    out: list[Demo] = []
    for i, entry in enumerate(demos):
        name = f"{path.name}:demo{i + 1}"
        try:
            rec = entry[0, 0] if isinstance(entry, np.ndarray) and entry.dtype.names is None else entry
            fields = rec.dtype.names or ()
            if "pos" not in fields or "t" not in fields:
                raise DataFileError(f"{name}: demo lacks 'pos' or 't' (fields {list(fields)})")
            pos = np.asarray(rec["pos"]).reshape(-1)[0] if rec["pos"].dtype == object else rec["pos"]
            t = np.asarray(rec["t"]).reshape(-1)[0] if rec["t"].dtype == object else rec["t"]
            vel = None
            if "vel" in fields:
                vel = np.asarray(rec["vel"]).reshape(-1)[0] if rec["vel"].dtype == object else rec["vel"]
                vel = np.asarray(vel, dtype=float).T
        except (IndexError, ValueError, TypeError) as exc:
            raise DataFileError(f"{name}: unexpected struct layout ({exc})") from None
        out.append(_make_demo(name, np.asarray(t, float), np.asarray(pos, float).T, vel, None))
    if not out:
        raise DataFileError(f"{path}: 'demos' is empty; expected at least one demonstration")
    return out


def load_csv(path: str | Path) -> Demo:
    """Read one CSV demonstration: columns ``t, x, y[, z]``, comma separated, header row optional."""
    path = Path(path)
    try:
        lines = [ln for ln in path.read_text().splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    except (OSError, UnicodeDecodeError) as exc:
        raise DataFileError(f"{path}: cannot read ({exc})") from None
    if lines and any(c.isalpha() and c not in "eE" for c in lines[0].replace("nan", "").replace("NaN", "")):
        header = [h.strip().lower() for h in lines[0].split(",")]
        expected = ["t", "x", "y", "z"][: len(header)]
        if header != expected or len(header) < 3:
            raise DataFileError(f"{path}: wrong columns {header}; expected t, x, y[, z]")
        lines = lines[1:]
    try:
        rows = [[float(v) for v in ln.split(",")] for ln in lines]
    except ValueError as exc:
        raise DataFileError(f"{path}: non-numeric value ({exc}); expected numbers t, x, y[, z]") from None
    widths = {len(r) for r in rows}
    if not rows:
        raise DataFileError(f"{path}: no data rows; expected rows t, x, y[, z]")
    if len(widths) != 1 or next(iter(widths)) not in (3, 4):
        raise DataFileError(f"{path}: wrong columns: rows of {sorted(widths)} values; expected 3 or 4 per row: "
                            "t, x, y[, z]")
    data = np.array(rows)
    return _make_demo(path.name, data[:, 0], data[:, 1:], None, None)


@dataclass(frozen=True)
class DemoFile:
    """An ``lfd.demos/1`` file as read: its demonstrations, its root attributes (strings decoded, other values as
    stored) and, per demonstration, the further datasets that were asked for (e.g. ``hand``) where present."""

    demos: list[Demo]
    attrs: dict[str, Any]
    extra: list[dict[str, np.ndarray]]


def read_h5(path: str | Path, *, extra: Sequence[str] = (), require_target: bool = False) -> DemoFile:
    """Read an ``lfd.demos/1`` HDF5 file (the one reader of the schema; see the module docstring).

    Args:
        extra: names of further per-demonstration datasets to return (absent ones are left out).
        require_target: refuse a demonstration without its ``target`` attribute (else: its last sample).

    Raises:
        DataFileError: not readable, another schema, no ``demo_###`` group, a group without ``t``/``pos``
            (or ``target``), NaN, too short, or inconsistent shapes.
    """
    import h5py

    path = Path(path)
    if not path.is_file():
        raise DataFileError(f"{path}: demonstration file not found")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise DataFileError(f"{path}: not a readable HDF5 file ({exc})") from None
    with f:
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
        if attrs.get("lfd_schema") != SCHEMA:
            raise DataFileError(f"{path}: not a demonstration file (attribute lfd_schema is "
                                f"{attrs.get('lfd_schema')!r}, expected {SCHEMA!r}, as `lfd collect demos` writes)")
        names = sorted(k for k in f if k.startswith("demo_"))
        if not names:
            raise DataFileError(f"{path}: no demo_### groups (found {sorted(f)}); expected one group per demonstration")
        demos, extras = [], []
        for g_name in names:
            g = f[g_name]
            name = f"{path.name}:{g_name}"
            if "t" not in g or "pos" not in g:
                raise DataFileError(f"{name}: missing dataset 't' or 'pos' (found {sorted(g)})")
            target = g.attrs.get("target")
            if require_target and target is None:
                raise DataFileError(f"{name}: lacks the attribute 'target' (every demo_NNN needs it)")

            def opt(key: str, g: h5py.Group = g) -> np.ndarray | None:
                return np.asarray(g[key][()], dtype=float) if key in g else None

            demos.append(_make_demo(name, g["t"][()], np.asarray(g["pos"][()], float), opt("vel"),
                                    None if target is None else np.asarray(target, float),
                                    opt("joints"), opt("quat")))
            extras.append({k: np.asarray(g[k][()], dtype=float) for k in extra if k in g})
    return DemoFile(demos, attrs, extras)


def load_h5(path: str | Path) -> tuple[list[Demo], dict[str, str]]:
    """Read an ``lfd.demos/1`` HDF5 file; returns the demos and the root attrs as strings (task, frame, units)."""
    f = read_h5(path)
    return f.demos, {k: str(v) for k, v in f.attrs.items()}


def load_demo_file(path: str | Path) -> list[Demo]:
    """Read one file by its suffix (.mat, .h5/.hdf5, .csv)."""
    path = Path(path)
    if not path.exists():
        raise DataFileError(f"{path}: file not found")
    suffix = path.suffix.lower()
    if suffix == ".mat":
        return load_lasa(path)
    if suffix in (".h5", ".hdf5"):
        return load_h5(path)[0]
    if suffix == ".csv":
        return [load_csv(path)]
    raise DataFileError(f"{path}: unsupported file type {suffix!r}; expected one of {list(SUFFIXES)}")


def load_demos(paths: str | Path | Iterable[str | Path]) -> list[Demo]:
    """Load demonstrations from files and/or folders (a folder: all its .mat/.h5/.hdf5/.csv, sorted).

    Raises:
        DataFileError: a path is missing, a folder holds no demonstration files, a file is corrupt,
            has wrong columns, NaN, is too short, or the demos disagree on the dimension.
    """
    if isinstance(paths, str | Path):
        paths = [paths]
    demos: list[Demo] = []
    for p in paths:
        p = Path(p)
        if p.is_dir():
            files = sorted(f for f in p.iterdir() if f.suffix.lower() in SUFFIXES)
            if not files:
                raise DataFileError(f"{p}: folder holds no demonstration files ({', '.join(SUFFIXES)})")
            for f in files:
                demos.extend(load_demo_file(f))
        else:
            demos.extend(load_demo_file(p))
    if not demos:
        raise DataFileError("no demonstrations given")
    dims = {d.dim for d in demos}
    if len(dims) > 1:
        by_dim = {d: next(x.name for x in demos if x.dim == d) for d in sorted(dims)}
        raise DataFileError("demonstrations have different dimensions: "
                            + ", ".join(f"{n} is {d}-D" for d, n in by_dim.items())
                            + "; expected every demonstration to have the same dimension")
    return demos


def write_demos(
    path: str | Path,
    demos: Sequence[Demo],
    *,
    task: str = "",
    frame: str = "world",
    units: str = "m",
    attrs: Mapping[str, object] | None = None,
    extra: Sequence[Mapping[str, npt.ArrayLike]] | None = None,
) -> Path:
    """Write demonstrations in the ``lfd.demos/1`` HDF5 schema (see the module docstring), atomically.

    Args:
        attrs: further root attributes (e.g. ``generator``, ``lfd_seed``), written after ``units``.
        extra: per demonstration, further datasets of its group (e.g. ``hand``, ``ref``), written after
            ``quat``; one mapping per demo.
    """
    import h5py

    from lfd.atomic import atomic_write

    path = Path(path)
    if extra is not None and len(extra) != len(demos):
        raise InvalidInputError(f"extra: one mapping per demonstration ({len(demos)}), got {len(extra)}")
    with atomic_write(path) as tmp, h5py.File(tmp, "w") as f:  # a kill leaves the old file or the new one
        f.attrs["lfd_schema"] = SCHEMA
        f.attrs["task"] = task
        f.attrs["frame"] = frame
        f.attrs["units"] = units
        for k, v in (attrs or {}).items():
            f.attrs[k] = v
        for i, d in enumerate(demos):
            g = f.create_group(f"demo_{i:03d}")
            g.create_dataset("t", data=np.asarray(d.t, float))
            g.create_dataset("pos", data=np.asarray(d.pos, float))
            g.create_dataset("vel", data=np.asarray(d.vel, float))
            if d.joints is not None:
                g.create_dataset("joints", data=np.asarray(d.joints, float))
            if d.quat is not None:
                g.create_dataset("quat", data=np.asarray(d.quat, float))
            for k, v in (extra[i] if extra is not None else {}).items():
                g.create_dataset(k, data=np.asarray(v, float))
            g.attrs["target"] = np.asarray(d.target, float)
    return path


def make_demo(
    t: npt.ArrayLike, pos: npt.ArrayLike, *, vel: npt.ArrayLike | None = None,
    target: npt.ArrayLike | None = None, joints: npt.ArrayLike | None = None,
    quat: npt.ArrayLike | None = None, name: str = "",
) -> Demo:
    """Build a validated :class:`Demo` (``vel`` by ``np.gradient`` if omitted; target = last sample)."""
    def arr(a: npt.ArrayLike | None) -> np.ndarray | None:
        return None if a is None else np.asarray(a, dtype=float)

    pos_a = arr(pos)
    assert pos_a is not None
    t_a = arr(t)
    assert t_a is not None
    return _make_demo(name, t_a, pos_a, arr(vel), arr(target), arr(joints), arr(quat))


def stack_demos(
    demos: Sequence[Demo], step: int = 1, *, trim_rest: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Training arrays from demos: positions relative to each target, velocities, and the mean target.

    Args:
        demos: the demonstrations.
        step: every ``step``-th sample (after trimming).
        trim_rest: if given, each demo's resting start and end are dropped first
            (:meth:`Demo.trim_rest` with this fraction of its peak speed, e.g. 0.05); None keeps all.

    Returns:
        X (N, d) relative positions, Xd (N, d) velocities, attractor (d,).
    """
    if not demos:
        raise DataFileError("no demonstrations given")
    if trim_rest is not None:
        if not 0.0 <= float(trim_rest) < 1.0:
            raise InvalidInputError(f"trim_rest: expected 0 <= trim_rest < 1, got {trim_rest}")
        demos = [d.trim_rest(trim_rest) for d in demos]
    subs = [d.subsample(step) for d in demos]
    X = np.vstack([d.rel for d in subs])
    Xd = np.vstack([d.vel for d in subs])
    att = np.mean([d.target for d in demos], axis=0)
    return X, Xd, att


__all__ = [
    "SCHEMA",
    "Demo",
    "load_csv",
    "load_demo_file",
    "load_demos",
    "load_h5",
    "load_lasa",
    "make_demo",
    "stack_demos",
    "write_demos",
]
