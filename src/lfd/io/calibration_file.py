"""The camera-to-robot calibration file (JSON), written by ``lfd calibrate``, read by localisation.

Layout (all lengths in metres, angles in radians; see ``docs/reference/file-formats.md``)::

    {
      "format": "lfd-calibration", "version": 1,
      "model": "X_robot = G * R(theta) * X_cam + P",
      "camera": "overhead", "image_width": 640, "image_height": 480,
      "robot_frame": "katana_base",
      "G": ..., "theta": ..., "cos_t": ..., "sin_t": ..., "Px": ..., "Py": ...,
      "flip_v": true,                      # X_cam = (u, -v) in pixels
      "table_z": ...,                      # robot-frame height of the calibrated plane [m]
      "method": "two-stage", "n_points": 8, "rms_m": ..., "residuals_m": [...], "inliers": [...],
      "pixel2robot": [[...], [...], [...]] # the same map as a homogeneous 3x3 on (u, v, 1)
    }

``G, cos_t, sin_t, Px, Py`` are the values the practical writes to its ``calibration_result`` file.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import DataFileError
from lfd.io.json_document import load_json_document
from lfd.learn.calibration import Calibration

FORMAT = "lfd-calibration"
VERSION = 1
_REQUIRED = ("G", "theta", "Px", "Py", "flip_v")


@dataclass(frozen=True)
class CalibrationFile:
    """A calibration with the context it is valid in.

    Attributes:
        calibration: the fitted similarity.
        camera: name of the camera the pixels come from.
        image_size: ``(width, height)`` [px] of the images it was fitted on.
        robot_frame: name of the frame ``X_robot`` is expressed in.
        table_z: height of the calibrated plane in the robot frame [m] (NaN if unknown).
        extra: any other keys found in the file (kept on load, written back on save).
    """

    calibration: Calibration
    camera: str = "overhead"
    image_size: tuple[int, int] = (640, 480)
    robot_frame: str = "katana_base"
    table_z: float = float("nan")
    extra: dict[str, Any] | None = None


def save_calibration(path: str | Path, cal: Calibration | CalibrationFile, **context: Any) -> Path:
    """Write a calibration (or a :class:`CalibrationFile`) as JSON; ``context`` overrides its fields."""
    cf = cal if isinstance(cal, CalibrationFile) else CalibrationFile(cal)
    c = cf.calibration
    camera = context.pop("camera", cf.camera)
    image_size = context.pop("image_size", cf.image_size)
    robot_frame = context.pop("robot_frame", cf.robot_frame)
    table_z = context.pop("table_z", cf.table_z)
    doc: dict[str, Any] = dict(cf.extra or {})
    doc.update({
        "format": FORMAT,
        "version": VERSION,
        "model": "X_robot = G * R(theta) * X_cam + P; X_cam = (u, -v) if flip_v else (u, v) [px]",
        "camera": camera,
        "image_width": int(image_size[0]),
        "image_height": int(image_size[1]),
        "robot_frame": robot_frame,
        "G": c.scale,
        "theta": c.theta,
        "cos_t": float(np.cos(c.theta)),
        "sin_t": float(np.sin(c.theta)),
        "Px": float(c.translation[0]),
        "Py": float(c.translation[1]),
        "flip_v": c.flip_v,
        "table_z": None if not np.isfinite(table_z) else float(table_z),
        "method": c.method,
        "n_points": c.n_points,
        "rms_m": None if not np.isfinite(c.rms_m) else c.rms_m,
        "residuals_m": [float(r) for r in c.residuals_m],
        "inliers": [bool(i) for i in c.inliers],
        "iterations": c.iterations,
        "pixel2robot": c.matrix().tolist(),
    })
    doc.update(context)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=2) + "\n")
    return path


def load_calibration(path: str | Path) -> CalibrationFile:
    """Read a calibration file; raises :class:`DataFileError` if missing, not JSON or incomplete."""
    path = Path(path)
    doc = load_json_document(path, FORMAT, "calibration file", "lfd calibrate")
    missing = [k for k in _REQUIRED if k not in doc]
    if missing:
        raise DataFileError(f"calibration file {path} lacks keys {missing}; expected every key of {list(_REQUIRED)}")
    try:
        res = np.asarray(doc.get("residuals_m", []), dtype=float)
        inl = np.asarray(doc.get("inliers", [True] * res.size), dtype=bool)
        cal = Calibration(float(doc["G"]), float(doc["theta"]), np.array([float(doc["Px"]), float(doc["Py"])]),
                          bool(doc["flip_v"]), str(doc.get("method", "umeyama")), res, inl,
                          int(doc.get("iterations", 0)))
        if not (np.isfinite(cal.scale) and cal.scale > 0 and np.all(np.isfinite(cal.translation))):
            raise ValueError(f"invalid parameters G={cal.scale}, P={cal.translation.tolist()}; expected a finite "
                             "scale G > 0 [m/px] and a finite offset P [m]")
        known = {"format", "version", "model", "camera", "image_width", "image_height", "robot_frame", "G",
                 "theta", "cos_t", "sin_t", "Px", "Py", "flip_v", "table_z", "method", "n_points", "rms_m",
                 "residuals_m", "inliers", "iterations", "pixel2robot"}
        tz = doc.get("table_z")
        return CalibrationFile(cal, str(doc.get("camera", "overhead")),
                               (int(doc.get("image_width", 640)), int(doc.get("image_height", 480))),
                               str(doc.get("robot_frame", "katana_base")),
                               float("nan") if tz is None else float(tz),
                               {k: v for k, v in doc.items() if k not in known})
    except (TypeError, ValueError) as exc:
        raise DataFileError(f"calibration file {path} is corrupt: {exc}") from exc


__all__ = ["CalibrationFile", "load_calibration", "save_calibration"]
