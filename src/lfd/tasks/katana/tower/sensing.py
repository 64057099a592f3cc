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
    chroma,
    detect_blocks,
    footprint_of,
    hue_distance,
    wrist_block_pose,
)
from lfd.robots.arm import Arm
from lfd.robots.ik import IKSolver
from lfd.robots.katana import base_to_world, solve_top_down
from lfd.sim.camera import CameraIntrinsics
from lfd.sim.cell import Cell
from lfd.sim.katana_scene import BLOCKS, block_info
from lfd.tasks.katana.recognition import recognize_at
from lfd.tasks.katana.setup import OVERHEAD_CAMERA, WRIST_CAMERA
from lfd.tasks.katana.tower.config import BuildLog, Estimate, TowerConfig
from lfd.tasks.katana.tower.grasp import apparent_size_xy

#: The tendon whose length is the gap between the finger pads (the finger joint sensors).
GAP_TENDON = "katana_gripper_gap"
#: Wrist-camera image size [px] of a look while the arm moves (tracking), and of the look before a descent.
TRACK_SIZE = (160, 120)
CHECK_SIZE = (320, 240)


def project_to_image(cam2world: np.ndarray, intrinsics: CameraIntrinsics, point_world: np.ndarray) -> np.ndarray | None:
    """Pixel (u, v) of ``point_world`` (3,) [m] in an OpenCV-convention camera ``cam2world`` (4, 4); None
    behind the camera."""
    p = (np.asarray(point_world, float) - cam2world[:3, 3]) @ cam2world[:3, :3]
    if p[2] <= 1e-6:
        return None
    return np.array([intrinsics.fx * p[0] / p[2] + intrinsics.cx, intrinsics.fy * p[1] / p[2] + intrinsics.cy])


def find_coloured_block(image: np.ndarray, cam2world: np.ndarray, intrinsics: CameraIntrinsics, plane_z: float,
                        hue_deg: float, near_xy: np.ndarray, max_dist: float, *, threshold: float = 40.0,
                        hue_tol_deg: float = 20.0, min_area: int = 20, border_px: int = 2) -> Footprint | None:
    """The blob of hue ``hue_deg`` [deg] in a downward wrist image (H, W, 3) nearest ``near_xy`` (2,) [m, world]
    (within ``max_dist`` [m]), cast onto the plane ``z = plane_z`` [m, world]; None if there is none or it
    touches the image border (a block partly out of view would give a biased centre)."""
    import cv2

    img = np.ascontiguousarray(np.asarray(image, dtype=np.uint8))
    hue = cv2.cvtColor(img, cv2.COLOR_RGB2HSV)[..., 0].astype(np.float64) * 2.0
    dh = np.abs((hue - hue_deg + 180.0) % 360.0 - 180.0)
    raw = ((chroma(img) > threshold) & (dh <= hue_tol_deg)).astype(np.uint8)
    mask = cv2.morphologyEx(raw, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    h, w = mask.shape
    t = np.asarray(cam2world, dtype=float)
    best: Footprint | None = None
    best_d = max_dist
    for i in range(1, n):
        x, y, bw, bh, area = stats[i]
        if area < min_area or x < border_px or y < border_px or x + bw > w - border_px or y + bh > h - border_px:
            continue
        vs, us = np.nonzero(labels == i)
        rays = np.stack([(us - intrinsics.cx) / intrinsics.fx, (vs - intrinsics.cy) / intrinsics.fy,
                         np.ones(len(us))], axis=1) @ t[:3, :3].T
        pts = t[:3, 3] + ((plane_z - t[2, 3]) / rays[:, 2])[:, None] * rays
        fp = footprint_of(pts[:, :2], int(area))
        d = float(np.linalg.norm(fp.xy - np.asarray(near_xy)[:2]))
        if d <= best_d:
            best, best_d = Footprint(fp.xy, fp.length, fp.width, fp.axis_yaw, fp.area_px, hue_deg), d
    return best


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

    def overhead_xys(self) -> list[np.ndarray]:
        """World xy (2,) of every blob of a fresh overhead image (a check look: not logged as a detection)."""
        assert self.background is not None
        dets = detect_blocks(self.overhead(), self.background, self.cal.calibration,
                             supersample=self.cfg.overhead_supersample)
        return [base_to_world(self.cell, np.array([*d.footprint.xy, 0.0]))[:2] for d in dets]

    def wrist_look(self, label: str, near_xy: np.ndarray, max_dist: float, size: tuple[int, int] = TRACK_SIZE,
                   only_in_view: bool = True) -> tuple[Footprint, float] | None:
        """A wrist-camera look for block ``label`` near ``near_xy`` [m, world]: its footprint on the plane of its
        top (lying on the table) and its yaw [rad] (the block's symmetry applied), or None if it is not seen.
        With ``only_in_view`` no image is taken when ``near_xy`` is outside the camera's view (nothing to see)."""
        info = block_info(label)
        w, h = size
        pose = self.arm.camera_pose(WRIST_CAMERA)
        intr = self.cell.camera_intrinsics(WRIST_CAMERA, w, h)
        if only_in_view:
            uv = project_to_image(pose, intr, np.array([near_xy[0], near_xy[1], info.height]))
            if uv is None or not (0.1 * w <= uv[0] <= 0.9 * w and 0.1 * h <= uv[1] <= 0.9 * h):
                return None
        img = self.cell.render_rgb(WRIST_CAMERA, w, h)
        fp = find_coloured_block(img, pose, intr, info.height, COLOUR_HUE_DEG[info.colour], near_xy, max_dist,
                                 min_area=max(8, (w * h) // 2000))
        if fp is None:
            return None
        return fp, block_yaw(fp, apparent_size_xy(info, float(pose[2, 3])), info.rotation_symmetric)

    def tracker(self, est: Estimate, hover: np.ndarray, yaw: float) -> TargetTracker:
        """A :class:`TargetTracker` of ``est`` for an approach to ``hover`` (3,) [m, world] at tool ``yaw``."""
        return TargetTracker(self, est, hover, yaw)

    def verify_top(self, name: str, tower: list[str], tower_top: float, spot: np.ndarray) -> dict[str, Any]:
        """Wrist look down the tower axis: which believed block is on top, and where.

        The top outline is cast onto the plane of the planned top; for each prefix of the believed tower,
        the outline its top block would give there (its known size, scaled by the camera's distance) is
        compared with the measured one, and the best match is the number of blocks still standing. The believed
        top block is first looked for by its colour (within 4 cm of the axis): found with its size, all stand.
        ``ok``: all of them stand and the top block is within 12 mm of the tower axis. ``tower``: the
        believed content, bottom first; ``tower_top``: its planned top [m]; ``spot``: the tower axis (3,)."""
        img = self.cell.render_rgb(WRIST_CAMERA, 640, 480)
        pose = self.arm.camera_pose(WRIST_CAMERA)
        plane = tower_top
        cam_z = float(pose[2, 3])
        if tower:  # the believed top first, by its colour: a top shifted off the axis leaves its support under it
            info = block_info(tower[-1])
            hue = COLOUR_HUE_DEG.get(info.colour)
            intr = self.cell.camera_intrinsics(WRIST_CAMERA, 640, 480)
            top = None if hue is None else find_coloured_block(img, pose, intr, plane, hue, spot[:2], 0.04,
                                                               min_area=150)
            if top is not None:
                ax, ay = apparent_size_xy(info, cam_z - (tower_top - info.height))
                err = abs(max(ax, ay) - top.length) + abs(min(ax, ay) - top.width)
                xy_err = float(np.linalg.norm(top.xy - spot[:2]))
                if err < 0.012:
                    ok = xy_err < 0.012
                    return {"ok": ok, "standing": len(tower), "size_error_m": float(err), "xy_error_m": xy_err,
                            "footprint": top.to_dict(), "top_z_planned_m": tower_top, "found_by": "colour",
                            "reason": "" if ok else f"{name} {xy_err * 1000:.0f} mm off the tower axis"}
        fp = self.wrist_footprint(img, pose, plane)
        if fp is None:
            return {"ok": False, "standing": 0, "reason": "no block seen on the tower"}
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


class TargetTracker:
    """Follows a block lying on the table with the wrist camera while the arm approaches it, and moves the
    approach's target (the hover point above the block) when the block is seen elsewhere.

    A look (:meth:`TowerSensing.wrist_look`, :data:`TRACK_SIZE`) is taken every :attr:`period` [s] of
    simulated time while the believed position is in the camera's view; a block seen more than
    :attr:`min_move` [m] from where it was believed moves the target, if the new hover point has a top-down
    IK solution. Off-axis looks are biased by up to about 1 cm (the sides of a block, the prism's roof), so a
    move is believed only beyond :attr:`min_move`; the look from the hover point settles the rest."""

    period = 0.2
    min_move = 0.015
    max_dist = 0.09

    def __init__(self, sense: TowerSensing, est: Estimate, hover: np.ndarray, yaw: float) -> None:
        self.sense, self.est, self.yaw = sense, est, float(yaw)
        self.target = np.asarray(hover, dtype=float).copy()
        self.xy = np.asarray(est.xy, dtype=float).copy()
        self.last = -np.inf
        self.looks = self.moves = 0

    def look(self) -> np.ndarray | None:
        """One tracking step (call it every control step): the new hover target (3,) [m, world] or None."""
        s = self.sense
        if s.t - self.last < self.period - 1e-9:
            return None
        self.last = s.t
        seen = s.wrist_look(self.est.label, self.xy, self.max_dist)
        if seen is None:
            return None
        self.looks += 1
        fp = seen[0]
        if float(np.linalg.norm(fp.xy - self.xy)) < self.min_move:
            return None
        new = np.array([fp.xy[0], fp.xy[1], self.target[2]])
        if not solve_top_down(s.ik, new, self.yaw, cell=s.cell, q0=s.arm.q).success:
            s.log.add("tracked", s.t, label=self.est.label, from_xy=self.xy, seen_xy=fp.xy, retarget=False,
                      reason="no top-down pose above the new position at the hover height")
            return None
        s.log.add("tracked", s.t, label=self.est.label, from_xy=self.xy, seen_xy=fp.xy, retarget=True)
        self.xy, self.target = fp.xy.copy(), new
        self.moves += 1
        return new


__all__ = ["CHECK_SIZE", "GAP_TENDON", "TRACK_SIZE", "TargetTracker", "TowerSensing", "find_coloured_block",
           "project_to_image"]
