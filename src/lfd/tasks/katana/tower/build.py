"""``lfd build-tower``: find, recognise, pick and stack the Katana's blocks by itself (practical section 4).

1. **Scatter** (:func:`scatter`): the blocks are put at seeded random, non-overlapping, reachable poses
   away from the tower spot. This is the only ground-truth write; everything after it runs inside
   :meth:`~lfd.sim.cell.Cell.ground_truth_fence` and uses the robot's sensing only.
2. **Localise** with the overhead camera through the calibration file
   (:func:`~lfd.perception.block_pose.detect_blocks`: background subtraction, blobs, pixel -> robot).
3. **Recognise** each blob with the wrist camera held above it
   (:func:`~lfd.tasks.katana.recognition.recognize_at`, PCA); the same wrist image gives a fine position
   and the yaw (:func:`~lfd.perception.block_pose.wrist_block_pose`, the block's symmetry applied).
   Unknown objects are reported and left where they are.
4. **Plan** the stacking order (:func:`~lfd.plan.stacking.plan_stack`) from the identities.
5. **Execute** each block: the approach (to a hover point above the block) is run by the DS pick
   model and the transport (to a point above the tower) by the DS place model (SEDS or LPV-DS), both
   as ``lfd run-ds`` runs them (:mod:`lfd.tasks.katana.ds.session`: DS reference through IK to the
   servos, floor and keep-out);
   the vertical descents and lifts are straight lines; grasps are friction only. The finger gap (a
   joint sensor) tells a missed or slipped grasp, which is re-localised and retried (bounded). After each
   placement the wrist camera looks down at the tower: the top block's position and (from its apparent
   size) its height are checked against the plan; a block knocked off makes the rest re-plan from an
   overhead image.
6. **Report** after ``wait_s`` of simulated waiting (scoring reads the true poses, inside
   :meth:`~lfd.sim.cell.Cell.scoring` only): blocks stacked, tower height, whether it stood (no block
   moved more than 1 cm during the wait), simulated and wall time, the failure class.

Failure classes (:data:`FAILURE_CLASSES`): ``recognition``, ``localisation``, ``grasp``, ``reach/IK``,
``collision``, ``collapse``. Frames: world [m] unless a name says ``_base``; yaws [rad] about +z.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from lfd.control.motion import Observer, actuate_gripper, move_to_joints, wait
from lfd.io.calibration_file import load_calibration
from lfd.io.metrics import write_metrics
from lfd.learn.dynamical_system import DynamicalSystem, load_ds
from lfd.plan.stacking import StackPlan, plan_stack
from lfd.robots.katana import solve_top_down
from lfd.sim.katana_scene import BLOCKS, TOOL_TO_FINGERTIP, TRANSIT_HEIGHT, block_info, radial_yaw, tower_spot_position
from lfd.sim.viewer import LiveViewer, chain
from lfd.tasks.katana.recognition import load_recognition
from lfd.tasks.katana.setup import KatanaSetup, katana_cell
from lfd.tasks.katana.tower.config import (
    FAIL_COLLAPSE,
    FAIL_GRASP,
    FAIL_LOCALISATION,
    FAIL_REACH,
    FAIL_RECOGNITION,
    UNKNOWN_BLOCK,
    BuildFailure,
    BuildLog,
    Estimate,
    Progress,
    TowerConfig,
    TowerResult,
)
from lfd.tasks.katana.tower.disturb import Disturber
from lfd.tasks.katana.tower.grasp import (
    block_geometry,
    grasp_obstacles,
    grasp_opening,
    ranked_grasp_yaws,
    yaw_period,
)
from lfd.tasks.katana.tower.motion import TowerMotion
from lfd.tasks.katana.tower.scatter import scatter
from lfd.tasks.katana.tower.scoring import TOLERANCES, match_recognition, noticed, score_tower, true_states
from lfd.tasks.katana.tower.sensing import CHECK_SIZE, TowerSensing
from lfd.viz.video import StreamingVideo, save_png

#: The build video is a time-lapse: this many simulated seconds per second of video (a build lasts minutes).
VIDEO_SPEED = 8.0
#: A grasp is closed once the finger gap changes by less than this [m/s] for :data:`GRIP_STILL_S` [s], after at
#: least :data:`GRIP_MIN_S` [s] (the fingers then press on the block with the servo's holding force).
GRIP_STILL_SPEED = 0.002
GRIP_STILL_S = 0.1
GRIP_MIN_S = 0.15
#: A release is done once the finger gap is this much wider than the block [m] (each pad 7.5 mm clear).
RELEASE_GAP = 0.015
#: Peak tool speed [m/s] when lowering a block onto the tower.
PLACE_SPEED = 0.2
#: Watching (``TowerConfig.watching``): the look from the hover point before a descent calls the block moved
#: when it lies more than :data:`MOVED_XY` [m] or :data:`MOVED_YAW` [rad] from the estimate (the look's error on
#: the optical axis is below 1 mm; the wrist recognition's fine pose agrees to about 2 mm); at most
#: :data:`MAX_REACQUIRE` re-approaches per pick.
MOVED_XY = 0.004
MOVED_YAW = np.radians(6.0)
MAX_REACQUIRE = 3
#: Overhead re-check before a pick (an estimate older than the last carry): the block is still there when a
#: blob lies within :data:`STILL_THERE` [m] of it; a blob up to :data:`SEARCH_RADIUS` [m] away that no other
#: estimate explains (within :data:`EXPLAINED` [m]) and that is not at the tower (:data:`TOWER_ZONE` [m]) is it.
STILL_THERE = 0.015
SEARCH_RADIUS = 0.15
EXPLAINED = 0.02
TOWER_ZONE = 0.07
#: After a placement, a top block standing but more than :data:`REPAIR_TOL` [m] off the tower axis is picked
#: up again and re-placed (at most :data:`MAX_REPAIRS` times per placement). Undisturbed placements measured
#: at most 5.7 mm off (150 placements, scenes 10-39).
REPAIR_TOL = 0.008
MAX_REPAIRS = 2
#: The camera of the finished tower's picture (close up beside the tower spot); the video keeps the wide ``front``.
TOWER_CAMERA = "tower"


class TowerBuilder:
    """Runs one build on a Katana set-up with loaded models (see the module docstring): the build state
    (believed tower, counters) and the order of steps; sensing, motion and grasp geometry live in
    :class:`~lfd.tasks.katana.tower.sensing.TowerSensing`, :class:`~lfd.tasks.katana.tower.motion.TowerMotion`
    and :mod:`lfd.tasks.katana.tower.grasp`."""

    def __init__(self, setup: KatanaSetup, config: TowerConfig, calibration: Any, recognition: Any,
                 pick_model: DynamicalSystem | None, place_model: DynamicalSystem | None,
                 observer: Observer | None = None, progress: Progress | None = None,
                 disturber: Disturber | None = None) -> None:
        self.s = setup
        self.cell, self.arm, self.ik = setup.cell, setup.arm, setup.ik
        self.cfg = config
        self.pick_model, self.place_model = pick_model, place_model
        self.observer = observer
        self.progress = progress
        self.log = BuildLog(clock=lambda: self.cell.time)
        self.sense = TowerSensing(self.cell, self.arm, self.ik, calibration, recognition, config, self.log, observer)
        self.motion = TowerMotion(self.cell, self.arm, self.ik, config, self.log, observer)
        self.spot = tower_spot_position(self.cell)
        self.place_yaw = radial_yaw(self.cell, self.spot)
        self.tower: list[str] = []  # believed tower content, bottom first
        self.tower_top = 0.0
        self.grasp_attempts = 0
        self.replans = 0
        self.first_estimates: list[Estimate] = []  # the first survey's (scored for recognition)
        self.disturber = disturber  # the simulation's side: told what the arm does, tells nothing back
        self.watching = config.watching
        self.carries = 0  # blocks carried so far
        self.seen_at: dict[int, int] = {}  # estimate index -> carries when it was last seen
        self.reacquisitions = 0
        self.moved_ids: set[int] = set()  # estimates moved since their last recognition view
        self.repairs = 0
        self.remaining: list[Estimate] = []  # estimates of the blocks still to pick

    @property
    def t(self) -> float:
        return self.cell.time

    @property
    def estimates(self) -> list[Estimate]:
        """Every recognition so far."""
        return self.sense.estimates

    def _begin(self, phase: str, label: str, target: np.ndarray, support: str | None = None) -> None:
        if self.disturber is not None:
            self.disturber.begin(phase, label, target, support)

    def _end(self, phase: str) -> None:
        if self.disturber is not None:
            self.disturber.end(phase)

    def clear_height(self) -> float:
        """Tool height [m] at which the fingertips clear the believed tower top by 3 cm."""
        return max(TRANSIT_HEIGHT, self.tower_top + TOOL_TO_FINGERTIP + 0.03)

    def grasp_line(self, est: Estimate, z_want: float) -> tuple[float, float]:
        """Tool yaw and hover height for a top-down grasp of ``est``: the yaws of
        :func:`~lfd.tasks.katana.tower.grasp.ranked_grasp_yaws` in turn, the highest reachable vertical
        line up to ``z_want`` (at least 6 cm above the grasp)."""
        info = block_info(est.label)
        obst = grasp_obstacles(est, self.tower, self.spot[:2], self.estimates)
        opening = grasp_opening(self.arm.spec.gripper_open, est.label)
        cands = ranked_grasp_yaws(est, self.place_yaw, opening, obst)
        res = self.motion.line_yaw(est.xy, z_want, info.grasp_height, cands, z_min_high=info.grasp_height + 0.06,
                                   opening=opening)
        if res is None:
            raise BuildFailure(FAIL_REACH, f"{est.label} at ({est.xy[0]:.3f}, {est.xy[1]:.3f}): no top-down grasp "
                                           "reachable along a vertical descent")
        return res

    def grip(self, value: float, max_s: float, open_to: float | None = None) -> float:
        """Command the finger gap ``value`` [m] and hold the arm until the fingers are done, as the finger joint
        sensors tell: with ``open_to`` [m], once the gap is at least that wide (a release: the fingers clear
        the block); otherwise once the gap has stopped changing (:data:`GRIP_STILL_SPEED` for
        :data:`GRIP_STILL_S`, after at least :data:`GRIP_MIN_S`: closed on the block, or at the command).
        At most ``max_s`` [s]; returns the time taken [s]."""
        if self.cfg.pace == "fixed":
            actuate_gripper(self.arm, value, max_s, observer=self.observer)
            return max_s
        self.arm.set_gripper(value)
        t0, dt = self.t, 0.01
        gap_prev, still = self.sense.finger_gap(), 0.0
        while self.t - t0 < max_s - 1e-9:
            wait(self.arm, dt, observer=self.observer)
            gap = self.sense.finger_gap()
            if open_to is not None and gap >= open_to:
                break
            still = still + dt if abs(gap - gap_prev) < GRIP_STILL_SPEED * dt else 0.0
            gap_prev = gap
            if open_to is None and still >= GRIP_STILL_S - 1e-9 and self.t - t0 >= GRIP_MIN_S:
                break
        return self.t - t0

    # ---------------------------------------------------------------- one block
    def pick(self, est: Estimate) -> float:
        """Grasp ``est`` and lift it; returns the lift height [m, world].

        Watching: an estimate older than the last carry is first checked with an overhead look
        (:meth:`recheck_overhead`); the approach's target follows the block as the wrist camera sees it
        (:class:`~lfd.tasks.katana.tower.sensing.TargetTracker`); from the hover point a last wrist look
        (:meth:`still_there`) re-plans the grasp when the block is not where it was believed."""
        info = block_info(est.label)
        spec = self.arm.spec
        if self.watching and self.seen_at.get(est.index, 0) < self.carries:
            self.recheck_overhead(est)
        attempt = reacquired = 0
        opening = grasp_opening(spec.gripper_open, est.label)
        while True:
            z_want = max(self.clear_height(), self.tower_top + info.grasp_height + 0.03)
            yaw, z_hover = self.grasp_line(est, z_want)
            with self.log.phase("clear"):
                self.motion.rise(self.clear_height())
            self.arm.set_gripper(opening)
            hover = np.array([est.xy[0], est.xy[1], z_hover])
            tracker = self.sense.tracker(est, hover, yaw) if self.watching else None
            self._begin("approach", est.label, hover)
            with self.log.phase("approach"):
                self.motion.reach(self.pick_model, hover, yaw, f"approach {est.label}", tracker=tracker)
            self._end("approach")
            if tracker is not None and tracker.moves:
                est.xy = tracker.xy.copy()
                self.moved_ids.add(est.index)
            if self.watching and reacquired < MAX_REACQUIRE and not self.still_there(est):
                reacquired += 1
                self.reacquisitions += 1
                continue
            if tracker is not None and tracker.moves and reacquired < MAX_REACQUIRE and not self.motion.line_clear(
                    self.arm.tool_pose()[0][:2], z_hover, info.grasp_height, yaw, opening):
                # the target moved during the approach: the descent planned for the old spot is checked again here
                self.log.add("grasp_replanned", self.t, label=est.label, xy=est.xy, yaw=yaw,
                             reason="the descent at the block's new spot is not clear with this yaw")
                reacquired += 1
                self.reacquisitions += 1
                continue
            attempt += 1
            self.grasp_attempts += 1
            with self.log.phase("descent"):
                self.motion.straight(info.grasp_height, what=f"descend to {est.label}")
            with self.log.phase("grasp"):
                self.grip(spec.gripper_closed, 0.8)
            gap_closed = self.sense.finger_gap()
            with self.log.phase("lift"):
                try:
                    self.motion.straight(z_hover, what=f"lift {est.label}")
                except BuildFailure as exc:  # the top of the checked line was marginal from the grasped pose
                    if exc.cls != FAIL_REACH:
                        raise
                    z_hover -= 0.02
                    self.motion.straight(z_hover, what=f"lift {est.label} (2 cm lower)")
            gap = self.sense.finger_gap()
            ok = abs(gap - info.grasp_width) < 0.008 and abs(gap - gap_closed) < 0.004
            self.log.add("grasp", self.t, label=est.label, attempt=attempt, yaw=yaw, xy_world=est.xy,
                         hover_z=z_hover, gap_closed_m=gap_closed, gap_lifted_m=gap,
                         expected_gap_m=info.grasp_width, ok=ok)
            if ok:
                return z_hover
            # missed or slipped: open, look again from above where it was, retry
            with self.log.phase("grasp"):
                self.grip(spec.gripper_open, 0.4, open_to=info.grasp_width + RELEASE_GAP)
            if attempt == self.cfg.max_grasp_tries:
                break
            with self.log.phase("look"):
                again = self.sense.recognise(est.index, est.xy)
            if again.label != est.label:
                raise BuildFailure(FAIL_GRASP, f"{est.label}: grasp failed and the block is no longer where it was")
            est.xy, est.yaw = again.xy, again.yaw
        raise BuildFailure(FAIL_GRASP, f"{est.label}: no firm grasp after {self.cfg.max_grasp_tries} attempts "
                                       f"(finger gap {self.sense.finger_gap() * 1000:.1f} mm, expected "
                                       f"{info.grasp_width * 1000:.1f} mm)")

    def still_there(self, est: Estimate) -> bool:
        """The wrist look from the hover point (:data:`~lfd.tasks.katana.tower.sensing.CHECK_SIZE`, no motion):
        True when the block lies where ``est`` says (:data:`MOVED_XY`, :data:`MOVED_YAW`); otherwise ``est``
        takes the seen pose (or, not seen, the overhead's) and the grasp is planned again."""
        info = block_info(est.label)
        with self.log.phase("look"):
            seen = self.sense.wrist_look(est.label, est.xy, SEARCH_RADIUS, size=CHECK_SIZE, only_in_view=False)
        if seen is None:
            self.log.add("moved", self.t, label=est.label, sensor="wrist", seen=False, believed_xy=est.xy)
            self.recheck_overhead(est, force=True)
            return False
        fp, yaw = seen
        d = float(np.linalg.norm(fp.xy - est.xy))
        period = yaw_period(info)  # the prism's near-square outline gives no yaw from this height: xy only
        dyaw = 0.0 if period == 0.0 or info.shape == "prism" else abs((yaw - est.yaw + period / 2) % period
                                                                      - period / 2)
        yaw_known = info.shape != "prism" or est.index not in self.moved_ids  # the prism's: from a recognition view
        if d <= MOVED_XY and dyaw <= MOVED_YAW and yaw_known:
            self.moved_ids.discard(est.index)
            return True
        self.moved_ids.discard(est.index)
        self.log.add("moved", self.t, label=est.label, sensor="wrist", seen=True, believed_xy=est.xy,
                     seen_xy=fp.xy, believed_yaw=est.yaw, seen_yaw=yaw, shift_m=d, turn_rad=dyaw)
        est.xy, est.yaw, est.footprint = fp.xy.copy(), yaw, fp.to_dict()
        with self.log.phase("look"):  # the recognition view: identity again, and the fine pose it was tested on
            again = self.sense.recognise(est.index, est.xy)
        if again.label == est.label:
            est.xy, est.yaw, est.footprint = again.xy, again.yaw, again.footprint
        self.seen_at[est.index] = self.carries
        return False

    def recheck_overhead(self, est: Estimate, force: bool = False) -> None:
        """An overhead look at the blocks still to pick, ``est`` first: each estimate with no blob within
        :data:`STILL_THERE` of it (``est`` always, with ``force``) takes the nearest blob within
        :data:`SEARCH_RADIUS` that no other estimate explains and that is not at the tower (the arm may hide
        part of the table). A moved estimate gets a recognition view before its grasp (:meth:`still_there`)."""
        xys = self.sense.overhead_xys()
        ests = [est, *[e for e in self.remaining if e is not est]]
        for e in ests:
            self.seen_at[e.index] = self.carries
        explained = {e.index: any(np.linalg.norm(xy - e.xy) < STILL_THERE for xy in xys) for e in ests}
        if force:
            explained[est.index] = False
        free = [xy for xy in xys if np.linalg.norm(xy - self.spot[:2]) > TOWER_ZONE
                and not any(explained[e.index] and np.linalg.norm(xy - e.xy) < EXPLAINED for e in ests)]
        for e in ests:
            if explained[e.index]:
                continue
            cands = [xy for xy in free if np.linalg.norm(xy - e.xy) < SEARCH_RADIUS]
            if not cands:
                self.log.add("moved", self.t, label=e.label, sensor="overhead", found=False, believed_xy=e.xy)
                continue
            new = min(cands, key=lambda xy: float(np.linalg.norm(xy - e.xy)))
            free = [xy for xy in free if xy is not new]
            self.log.add("moved", self.t, label=e.label, sensor="overhead", found=True, believed_xy=e.xy, seen_xy=new)
            e.xy = np.asarray(new, dtype=float).copy()
            self.moved_ids.add(e.index)

    def place(self, name: str, support_z: float) -> None:
        """Carry the held block over the tower (via a point where the carry height is reachable, if the
        block was lifted lower), lower it onto ``support_z`` [m] and let go."""
        info = block_info(name)
        z_carry = max(TRANSIT_HEIGHT, support_z + info.grasp_height + 0.03)
        z_low = support_z + info.grasp_height + self.cfg.release_clearance
        line = self.motion.line_yaw(self.spot[:2], z_carry, z_low, [self.place_yaw])
        if line is None:
            raise BuildFailure(FAIL_REACH, f"{name}: the tower top at {support_z * 1000:.0f} mm cannot be reached "
                                           "top-down")
        yaw = line[0]
        self._begin("transport", name, np.array([self.spot[0], self.spot[1], z_carry]))
        with self.log.phase("transport"):
            self.transport(name, z_carry, yaw)
        self._end("transport")
        with self.log.phase("place"):
            self.motion.straight(z_low, speed=PLACE_SPEED, what=f"lower {name}", gentle=True)
        with self.log.phase("release"):
            self.grip(self.arm.spec.gripper_open, 0.6, open_to=info.grasp_width + RELEASE_GAP)
        self.tower.append(name)
        self.tower_top = support_z + info.height
        self.carries += 1
        self._begin("clear_tower", name, np.array([self.spot[0], self.spot[1], self.clear_height()]),
                    self.tower[-2] if len(self.tower) > 1 else None)
        with self.log.phase("clear"):
            self.motion.rise(self.clear_height())
        self._end("clear_tower")

    def repair_top(self, name: str, chk: dict[str, Any]) -> bool:
        """Re-place the tower's top block ``name``, standing but off the axis by the check ``chk``: down at the
        seen position, grasp, lift 1.5 cm, across to the axis, lower, release, rise. False if the grasp failed
        (the fingers open again and the build goes on to the next check)."""
        info = block_info(name)
        support_z = self.tower_top - info.height
        xy = np.asarray(chk["footprint"]["xy"], dtype=float)
        z_grasp = support_z + info.grasp_height + 0.002
        z_low = support_z + info.grasp_height + self.cfg.release_clearance
        self.repairs += 1
        with self.log.phase("repair"):
            self.arm.set_gripper(grasp_opening(self.arm.spec.gripper_open, name))
            try:
                self.motion.straight(self.arm.tool_pose()[0][2], xy=xy, what=f"over {name} (repair)")
                self.motion.straight(z_grasp, what=f"descend to {name} (repair)")
            except BuildFailure as exc:
                if exc.cls != FAIL_REACH:
                    raise
                self.log.add("repair", self.t, label=name, seen_xy=xy, offset_m=chk["xy_error_m"], ok=False,
                             reason=exc.reason)
                self.motion.rise(self.clear_height())
                return False
            self.grip(self.arm.spec.gripper_closed, 0.8)
            gap = self.sense.finger_gap()
            ok = abs(gap - info.grasp_width) < 0.008
            self.log.add("repair", self.t, label=name, seen_xy=xy, offset_m=chk["xy_error_m"], gap_m=gap, ok=ok)
            if ok:
                self.motion.straight(z_grasp + 0.015, what=f"lift {name} (repair)")
                self.motion.straight(z_grasp + 0.015, xy=self.spot[:2], what=f"carry {name} to the axis (repair)")
                self.motion.straight(z_low, speed=PLACE_SPEED, what=f"lower {name} (repair)", gentle=True)
            self.grip(self.arm.spec.gripper_open, 0.6, open_to=info.grasp_width + RELEASE_GAP)
            self.motion.rise(self.clear_height())
        return ok

    def transport(self, name: str, z_carry: float, yaw: float) -> None:
        """Carry the held block to the point ``z_carry`` [m, world] above the tower spot at tool ``yaw``: by
        the place DS, via a point where the carry height is reachable if the block was lifted lower."""
        p = self.arm.tool_pose()[0]
        if p[2] < z_carry - 0.005:  # lifted lower than the carry height: rise on the way, before the tower
            for f in np.linspace(0.1, 0.6, 6):
                w = p[:2] + f * (self.spot[:2] - p[:2])
                if solve_top_down(self.ik, np.array([*w, z_carry]), yaw, cell=self.cell).success:
                    self.motion.reach(self.place_model, np.array([*w, z_carry]), yaw, f"transport {name} (rise)")
                    break
            else:
                raise BuildFailure(FAIL_REACH, f"{name}: no reachable point to rise to the carry height "
                                               f"{z_carry * 1000:.0f} mm")
        self.motion.reach(self.place_model, np.array([self.spot[0], self.spot[1], z_carry]), yaw, f"transport {name}")

    # ---------------------------------------------------------------- the whole build
    def survey(self) -> list[Estimate]:
        img = self.sense.overhead()
        xys = self.sense.localise(img)
        if not xys:
            raise BuildFailure(FAIL_LOCALISATION, "no block found in the overhead image")
        with self.log.phase("look"):
            ests = sorted((self.sense.recognise(k, xys[k]) for k in self.tour(xys)), key=lambda e: e.index)
        self.first_estimates = [replace(e, xy=e.xy.copy()) for e in ests]  # as first seen (scored)
        return ests

    def tour(self, xys: list[np.ndarray]) -> list[int]:
        """The order to look at the detections ``xys`` [m, world] in: each time the nearest to the last one,
        starting from the tool (a shorter path for the wrist views than the detection order)."""
        if self.cfg.pace == "fixed":
            return list(range(len(xys)))
        left, order = list(range(len(xys))), []
        here = self.arm.tool_pose()[0][:2]
        while left:
            k = min(left, key=lambda i: float(np.linalg.norm(xys[i] - here)))
            order.append(k)
            left.remove(k)
            here = xys[k]
        return order

    def make_plan(self, ests: list[Estimate], base: list[str]) -> StackPlan:
        by_label: dict[str, Estimate] = {}
        for e in ests:
            if e.label in BLOCKS and (e.label not in by_label or e.distance < by_label[e.label].distance):
                by_label[e.label] = e
        names = [n for n in self.cfg.objects if n in by_label] if self.cfg.strategy == "given" else \
            [e.label for e in ests if e.label in by_label and by_label[e.label] is e]
        geos = [block_geometry(block_info(n)) for n in names]
        rng = np.random.default_rng([self.cfg.seed, 7, self.replans])
        return plan_stack(geos, self.cfg.strategy, rng=rng, base=[block_geometry(block_info(n)) for n in base])

    def run(self) -> tuple[StackPlan, list[Estimate]]:
        ests = self.survey()
        plan = self.make_plan(ests, [])
        self.log.add("plan", self.t, **plan.to_dict())
        first_plan = plan
        by_label = {e.label: e for e in ests if e.label in BLOCKS}
        queue = list(plan.steps)
        done = 0
        total = len(queue)
        while queue:
            step = queue.pop(0)
            if self.progress:
                self.progress(f"stacking {step.name}", done, total)
            self.remaining = [by_label[st.name] for st in [step, *queue]]
            self.pick(by_label[step.name])
            self.place(step.name, self.tower_top)
            with self.log.phase("check"):
                chk = self.sense.verify_top(step.name, self.tower, self.tower_top, self.spot)
            self.log.add("placement", self.t, label=step.name, support_z_m=step.support_z, **chk)
            for _ in range(MAX_REPAIRS):
                if top_action(chk, len(self.tower)) != "repair":
                    break
                self.repair_top(step.name, chk)
                with self.log.phase("check"):
                    chk = self.sense.verify_top(step.name, self.tower, self.tower_top, self.spot)
                self.log.add("placement", self.t, label=step.name, support_z_m=step.support_z, repaired=True, **chk)
            done += 1
            if not chk["ok"]:
                ests, by_label, plan = self._replan(chk)
                queue = list(plan.steps)
                total = done + len(queue)
        if self.progress:
            self.progress("done", total, total)
        return first_plan, ests

    def _replan(self, chk: dict[str, Any]) -> tuple[list[Estimate], dict[str, Estimate], StackPlan]:
        """After a failed placement check: keep the blocks still standing, look again, plan the rest.

        Raises:
            BuildFailure: ``collapse`` when the re-plans are used up.
        """
        if self.replans >= self.cfg.max_replans:
            raise BuildFailure(FAIL_COLLAPSE, f"{chk['reason']}; {self.replans} re-plans already")
        self.replans += 1
        keep = self.tower[:chk["standing"]]
        fallen = self.tower[chk["standing"]:]
        self.tower = keep
        self.tower_top = sum(block_info(n).height for n in keep)
        ests = self.resurvey()
        by_label = {e.label: e for e in ests if e.label in BLOCKS}
        rest = [e for e in ests if e.label in BLOCKS and e.label not in keep]
        plan = self.make_plan(rest, keep)
        self.log.add("replan", self.t, tower=list(keep), fallen=fallen,
                     found=[e.label for e in rest], **plan.to_dict())
        return ests, by_label, plan

    def resurvey(self) -> list[Estimate]:
        """Arm home, overhead image, and a wrist look at every blob away from the tower spot."""
        self.go_home()
        xys = [xy for xy in self.sense.localise(self.sense.overhead()) if np.linalg.norm(xy - self.spot[:2]) > 0.04]
        with self.log.phase("look"):
            ests = [self.sense.recognise(100 * self.replans + k, xy) for k, xy in enumerate(xys)]
        self.seen_at.update({e.index: self.carries for e in ests})
        return ests

    def go_home(self) -> None:
        with self.log.phase("home"):
            self.motion.go_home(self.clear_height())


def top_action(chk: dict[str, Any], n_tower: int) -> str:
    """What a placement check ``chk`` (:meth:`~lfd.tasks.katana.tower.sensing.TowerSensing.verify_top`) of a
    tower believed to hold ``n_tower`` blocks calls for: ``ok`` (go on), ``repair`` (all standing, the top
    more than :data:`REPAIR_TOL` off the axis: re-place it) or ``replan`` (a block is missing)."""
    if chk.get("standing", 0) != n_tower:
        return "replan"
    if chk.get("xy_error_m", np.inf) > REPAIR_TOL and chk.get("footprint") is not None:
        return "repair"
    return "ok" if chk.get("ok") else "replan"


def build_tower(config: TowerConfig, *, progress: Progress | None = None, models: dict[str, Any] | None = None,
                fence_probe: Callable | None = None) -> TowerResult:
    """Scatter, localise, recognise, plan, stack, wait, score; write the outputs into ``config.out``.

    ``models`` may hold preloaded ``calibration`` (CalibrationFile), ``recognition``, ``pick``, ``place``
    (any :class:`~lfd.learn.dynamical_system.DynamicalSystem`); model files are opened with
    :func:`~lfd.learn.dynamical_system.load_ds` (SEDS or LPV-DS).
    ``fence_probe(cell)`` (tests) is called inside the fence once the build starts.
    """
    cfg = config.validate()
    models = dict(models or {})
    cal = models.get("calibration") or load_calibration(cfg.calibration)
    rec = models.get("recognition") or load_recognition(cfg.pca)
    pick = models.get("pick") if "pick" in models else (load_ds(cfg.pick_model) if cfg.use_ds else None)
    place = models.get("place") if "place" in models else (load_ds(cfg.place_model) if cfg.use_ds else None)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    setup = katana_cell(with_unknown_block=UNKNOWN_BLOCK in cfg.objects)
    cell = setup.cell
    out = Path(cfg.out)
    rec_video = None
    if cfg.video:
        out.mkdir(parents=True, exist_ok=True)
        rec_video = StreamingVideo(cell, out / "video.mp4", speed=VIDEO_SPEED)
    live = LiveViewer(cell) if cfg.viewer else None
    disturber = Disturber(cell, setup.arm, cfg.disturb, cfg.seed, names=tuple(n for n in cfg.objects if n in BLOCKS)) \
        if cfg.disturb != "none" else None
    observer = chain(rec_video, live, disturber)
    builder = TowerBuilder(setup, cfg, cal, rec, pick, place, observer=observer, progress=progress,
                           disturber=disturber)
    builder.sense.background = builder.sense.overhead()  # the empty table, arm home (the practical's bknd)
    layout = scatter(cell, cfg.objects, cfg.seed)
    cell.forward()
    over_before = builder.sense.overhead()
    t0 = cell.time
    builder.log.start()
    failure, reason = "", ""
    plan_dict: dict[str, Any] = {}
    with cell.ground_truth_fence():
        if fence_probe is not None:
            fence_probe(cell)
        try:
            plan, _ = builder.run()
            plan_dict = plan.to_dict()
        except BuildFailure as exc:
            failure, reason = exc.cls, exc.reason
            builder.log.add("failure", cell.time, failure=failure, reason=reason)
        try:
            builder.go_home()
        except BuildFailure:
            with builder.log.phase("home"):
                move_to_joints(builder.arm, np.asarray(builder.arm.spec.home), speed_scale=0.6, observer=observer,
                               check_collisions=False)
        sim_build = cell.time - t0
        names = list(layout)
        before = true_states(cell, names)
        with builder.log.phase("wait"):
            wait(builder.arm, cfg.wait_s, observer=observer)
        after = true_states(cell, names)
    score = score_tower(before, after, builder.spot, cfg.moved_tol)
    untrained = {n: float(np.linalg.norm(np.asarray(after[n]["position"])[:2] - np.asarray(layout[n][0])[:2]))
                 for n in names if n == UNKNOWN_BLOCK}
    if not plan_dict and builder.log.events:
        plan_dict = next((e for e in builder.log.events if e["kind"] == "plan"), {})
    planned = len(plan_dict.get("order", []))
    stacked = len(score["stacked"])
    if not failure and (not score["stood"] or stacked < planned):
        failure, reason = FAIL_COLLAPSE, (f"{stacked} of {planned} blocks on the tower after the wait; largest move "
                                          f"{score['max_moved_m'] * 1000:.1f} mm")
    recognised, correct = match_recognition(layout, builder.first_estimates)
    disturbances = noticed(disturber.records if disturber is not None else [], builder.log.events)
    if not failure and correct < len(layout):
        failure, reason = FAIL_RECOGNITION, f"recognised {recognised}"
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    files: dict[str, str] = {}
    if cfg.write_files:
        out.mkdir(parents=True, exist_ok=True)
        files["overhead_before"] = str(save_png(out / "overhead_before.png", over_before))
        files["overhead_after"] = str(save_png(out / "overhead_after.png", builder.sense.overhead()))
        files["tower_front"] = str(save_png(out / "tower_front.png", cell.render_rgb(TOWER_CAMERA, 640, 480)))
        files["plan"] = str(write_metrics(out / "plan.json", plan_dict))
        truth_events = [{**r, "kind": "disturbance", "disturbance": r["kind"]} for r in disturbances]
        events = sorted(builder.log.events + truth_events, key=lambda e: e["t"])
        files["log"] = str(write_metrics(out / "log.json", {"events": events, "layout_truth": {
            n: {"position": p, "yaw": y} for n, (p, y) in layout.items()}, "disturbances_truth": disturbances}))
        if rec_video is not None:
            files["video"] = str(rec_video.close())
    if live is not None:
        live.close()
    cell.close()
    res = TowerResult(cfg.seed, cfg.strategy, tuple(cfg.objects), plan_dict, stacked, planned, score["height_m"],
                      score["stood"], score["max_moved_m"], sim_build + cfg.wait_s, wall, cpu, failure, reason,
                      recognised, correct, len([e for e in builder.log.events if e["kind"] == "detection"]),
                      builder.grasp_attempts, builder.replans, files, phase_s=builder.log.phases(),
                      blocks=score["blocks"], tolerances={**TOLERANCES, "moved_m": cfg.moved_tol},
                      disturb=cfg.disturb, watching=cfg.watching, disturbances=disturbances,
                      responses={"reacquisitions": builder.reacquisitions, "repairs": builder.repairs,
                                 "retargets": sum(e.get("retarget", False) for e in builder.log.events
                                                  if e["kind"] == "tracked")},
                      untrained_moved_m=untrained)
    if cfg.write_files:
        files["metrics"] = str(write_metrics(out / "metrics.json", res.metrics()))
    return res


__all__ = ["MOVED_XY", "REPAIR_TOL", "TowerBuilder", "build_tower", "top_action"]
