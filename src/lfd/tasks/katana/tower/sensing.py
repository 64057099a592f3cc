"""What the robot senses during a build: overhead localisation (through the calibration), wrist-camera
recognition with the block's fine position and yaw, the tower check from above, and the finger gap.

Images come from the cameras, the gap from the gripper's joint sensors (:class:`~lfd.robots.arm.Arm`);
nothing here reads the simulator's object state. World frame [m]; yaws [rad] about +z.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd.control.motion import Observer
from lfd.perception.block_pose import (
    COLOUR_HUE_DEG,
    Footprint,
    block_yaw,
    detect_blocks,
    hue_distance,
    wrist_block_pose,
)
from lfd.robots.arm import Arm
from lfd.robots.ik import IKSolver
from lfd.robots.katana import base_to_world
from lfd.sim.cell import Cell
from lfd.sim.katana_scene import BLOCKS, block_info
from lfd.tasks.katana.recognition import recognize_at
from lfd.tasks.katana.setup import OVERHEAD_CAMERA, WRIST_CAMERA
from lfd.tasks.katana.tower.config import BuildLog, Estimate, TowerConfig
from lfd.tasks.katana.tower.grasp import apparent_size_xy

#: The tendon whose length is the gap between the finger pads (the finger joint sensors).
GAP_TENDON = "katana_gripper_gap"


class TowerSensing:
    """The build's sensors; ``cell`` is used for time and camera images only.

    Attributes:
        background: the empty-table overhead image (set before the scatter).
        estimates: every recognition so far, in order.
    """

    def __init__(self, cell: Cell, arm: Arm, ik: IKSolver, calibration: Any, recognition: Any,
                 config: TowerConfig, log: BuildLog, observer: Observer | None = None) -> None:
        self.cell, self.arm, self.ik = cell, arm, ik
        self.cal, self.rec, self.cfg, self.log, self.observer = calibration, recognition, config, log, observer
        self.background: np.ndarray | None = None
        self.estimates: list[Estimate] = []

    @property
    def t(self) -> float:
        return self.cell.time

    def finger_gap(self) -> float:
        """Gap between the finger pads [m] (tendon length: the finger joint sensors)."""
        return self.arm.tendon_length(GAP_TENDON)

    def overhead(self) -> np.ndarray:
        """An overhead camera image (RGB) at the calibration's size times the supersampling."""
        w, h = self.cal.image_size
        s = self.cfg.overhead_supersample
        return self.cell.render_rgb(OVERHEAD_CAMERA, w * s, h * s)

    def localise(self, image: np.ndarray) -> list[np.ndarray]:
        """World xy (2,) of every blob of an overhead image (against :attr:`background`)."""
        assert self.background is not None
        dets = detect_blocks(image, self.background, self.cal.calibration, supersample=self.cfg.overhead_supersample)
        out = []
        for k, d in enumerate(dets):
            p = base_to_world(self.cell, np.array([*d.footprint.xy, 0.0]))
            out.append(p[:2])
            self.log.add("detection", self.t, index=k, xy_world=p[:2], area_px=d.footprint.area_px,
                         length_m=d.footprint.length, width_m=d.footprint.width)
        return out

    def wrist_footprint(self, image: np.ndarray, camera_pose: np.ndarray, plane_z: float) -> Footprint | None:
        """The outline of the block in a wrist image, cast onto the plane ``z = plane_z`` [m, world]."""
        h, w = image.shape[:2]
        return wrist_block_pose(image, camera_pose, self.cell.camera_intrinsics(WRIST_CAMERA, w, h), plane_z)

    def recognise(self, index: int, xy: np.ndarray) -> Estimate:
        """Wrist view above ``xy``: identity (PCA), then fine xy and yaw from the same image."""
        view = recognize_at(self.cell, self.arm, self.ik, self.rec, xy, observer=self.observer)
        if not view.ok:  # no view there: the object counts as unknown (logged) and the build goes on
            self.log.add("recognition", self.t, index=index, label="unknown", reason=view.reason)
            est = Estimate(index, "unknown", np.asarray(xy, float), 0.0)
            self.estimates.append(est)
            return est
        est = Estimate(index, view.label, np.asarray(xy, float), 0.0, view.distance)
        if view.label in BLOCKS and view.image is not None and view.camera_pose is not None:
            info = block_info(view.label)
            fp = self.wrist_footprint(view.image, view.camera_pose, info.height)
            if fp is not None:
                cam_h = float(view.camera_pose[2, 3])
                yaw = block_yaw(fp, apparent_size_xy(info, cam_h), info.rotation_symmetric)
                est = Estimate(index, view.label, fp.xy, yaw, view.distance, fp.to_dict())
        self.log.add("recognition", self.t, index=index, label=est.label, distance=est.distance,
                     xy_world=est.xy, yaw=est.yaw, footprint=est.footprint)
        self.estimates.append(est)
        return est

    def verify_top(self, name: str, tower: list[str], tower_top: float, spot: np.ndarray) -> dict[str, Any]:
        """Wrist look down the tower axis: which believed block is on top, and where.

        The top outline is cast onto the plane of the planned top; for each prefix of the believed tower,
        the outline its top block would give there (its known size, scaled by the camera's distance) is
        compared with the measured one, and the best match is the number of blocks still standing.
        ``ok``: all of them stand and the top block is within 12 mm of the tower axis. ``tower``: the
        believed content, bottom first; ``tower_top``: its planned top [m]; ``spot``: the tower axis (3,)."""
        img = self.cell.render_rgb(WRIST_CAMERA, 640, 480)
        pose = self.arm.camera_pose(WRIST_CAMERA)
        plane = tower_top
        fp = self.wrist_footprint(img, pose, plane)
        if fp is None:
            return {"ok": False, "standing": 0, "reason": "no block seen on the tower"}
        cam_z = float(pose[2, 3])
        best_k, best_err = 0, np.inf
        z = 0.0
        for k, n in enumerate(tower, 1):
            info = block_info(n)
            z_bottom, z = z, z + info.height
            ax, ay = apparent_size_xy(info, cam_z - z_bottom)
            scale = (cam_z - plane) / max(cam_z - z, 1e-6)
            err = abs(max(ax, ay) * scale - fp.length) + abs(min(ax, ay) * scale - fp.width)
            hue = COLOUR_HUE_DEG.get(info.colour)
            if hue is not None and np.isfinite(fp.hue_deg) and hue_distance(hue, fp.hue_deg) > 35.0:
                continue  # another colour: not this block
            if err < best_err:
                best_k, best_err = k, err
        xy_err = float(np.linalg.norm(fp.xy - spot[:2]))
        standing = best_k if best_err < 0.012 else 0
        ok = standing == len(tower) and xy_err < 0.012
        return {"ok": ok, "standing": standing, "size_error_m": float(best_err), "xy_error_m": xy_err,
                "footprint": fp.to_dict(), "top_z_planned_m": tower_top,
                "reason": "" if ok else (f"{name} not where the plan put it: the top looks like "
                                         f"{tower[standing - 1] if standing else 'nothing known'}")}


__all__ = ["GAP_TENDON", "TowerSensing"]
