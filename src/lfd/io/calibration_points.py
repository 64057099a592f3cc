"""Calibration point pairs (``lfd collect calibration`` writes them, ``lfd calibrate`` reads them): a JSON document.

Layout (``format = "lfd-calibration-points"``, ``version = 1``; lengths in metres, robot base frame)::

    {"format": ..., "version": 1, <collection settings: camera, seed, ...>,
     "robot_xy": [[x, y], ...],      # the tool's position above each point (forward kinematics)
     "pixel_uv": [[u, v], ...],      # the block's centroid in the overhead image [px]
     "split": ["fit" | "validate", ...],
     "true_xy": [[x, y], ...]}       # the block's true centre: scoring only
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lfd.atomic import atomic_write
from lfd.errors import DataFileError
from lfd.io.json_document import load_json_document
from lfd.validation import describe_nonfinite

FORMAT = "lfd-calibration-points"


@dataclass(frozen=True)
class CalibrationPoints:
    """Point pairs: robot (N, 2) [m, base frame], pixels (N, 2), split (N,) ``fit``/``validate``, true
    block centres (N, 2) [m, base frame] (scoring only), and the collection settings."""

    robot_xy: np.ndarray
    pixel_uv: np.ndarray
    split: np.ndarray
    true_xy: np.ndarray
    meta: dict[str, Any]

    def select(self, split: str) -> tuple[np.ndarray, np.ndarray]:
        m = self.split == split
        return self.pixel_uv[m], self.robot_xy[m]


def save_points(path: str | Path, pts: CalibrationPoints) -> Path:
    """Write ``pts`` as the points JSON (atomically: a kill leaves the old file or the new one)."""
    path = Path(path)
    doc = {"format": FORMAT, "version": 1, **pts.meta, "robot_xy": pts.robot_xy.tolist(),
           "pixel_uv": pts.pixel_uv.tolist(), "split": [str(s) for s in pts.split],
           "true_xy": pts.true_xy.tolist()}
    with atomic_write(path) as tmp:
        tmp.write_text(json.dumps(doc, indent=1) + "\n")
    return path


def load_points(path: str | Path) -> CalibrationPoints:
    """Read a points file; :class:`DataFileError` if missing, not JSON or malformed."""
    path = Path(path)
    doc = load_json_document(path, FORMAT, "calibration-points file", "lfd collect calibration")
    try:
        robot = np.asarray(doc["robot_xy"], dtype=float).reshape(-1, 2)
        pix = np.asarray(doc["pixel_uv"], dtype=float).reshape(-1, 2)
        split = np.asarray(doc.get("split", ["fit"] * len(robot)), dtype=object)
        true = np.asarray(doc.get("true_xy", robot.tolist()), dtype=float).reshape(-1, 2)
        if not (len(robot) == len(pix) == len(split) == len(true)):
            raise ValueError(f"robot_xy, pixel_uv, split and true_xy differ in length ({len(robot)}, {len(pix)}, "
                             f"{len(split)}, {len(true)})")
    except (KeyError, TypeError, ValueError) as exc:
        raise DataFileError(f"{path}: malformed calibration points ({exc}); expected lists robot_xy and pixel_uv "
                            "of [x, y] pairs, one per point") from exc
    for key, arr in (("robot_xy", robot), ("pixel_uv", pix), ("true_xy", true)):
        if not np.all(np.isfinite(arr)):
            raise DataFileError(f"{path}: {key} {describe_nonfinite(arr)}; expected finite numbers")
    meta = {k: v for k, v in doc.items() if k not in ("robot_xy", "pixel_uv", "split", "true_xy")}
    return CalibrationPoints(robot, pix, split, true, meta)


__all__ = ["FORMAT", "CalibrationPoints", "load_points", "save_points"]
