"""One push cycle in the UR-10 cell, decided by vision only: plan, push once, wait until still, label.

Used by ``collect pushes`` (one random push per trial) and ``push-to`` (one planned push per step).

1. **Plan** the push at the object's *vision* position (``plan_push``: nothing moves if it cannot be
   planned; the result is ``skipped`` with the reason).
2. **Push** (``execute_push``) while the four depth cameras track the object at ``vision_hz``
   (the tracker's low-resolution copy).
3. **Wait until still, by vision**: the object is at rest when ``still_samples`` consecutive tracking
   samples lie within ``still_tol_m`` of their mean (the last samples of the push and retreat count:
   an object already at rest when the arm is back up is not watched any longer), or after
   ``settle_max_s``. This also follows an
   approach that collided and knocked the object: whatever happened is observed, not undone.
4. **Observe** the rest position with the full-resolution vision and **label** the outcome from the
   two vision positions and the visible shape: ``toppled`` when the visible top height differs from
   the upright height by more than ``topple_ratio`` of it (the study's objects stand 5.6-10.2 cm
   tall; lying on a side changes that by 20-30 %), ``stuck`` on a push collision or under 1 cm of
   motion, ``slipped`` more than 2 cm sideways and more than 15 deg off the push line, ``success``
   more than 3 cm forward and none of the others.

Every decision here uses vision; the cell's ground-truth fence can be up while a cycle runs. The
``on_track(time, detection)`` hook lets a caller record more at each tracking sample (the collection
adds the true pose there, inside ``cell.scoring()``).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lfd.perception.pointcloud import Detection
from lfd.tasks.ur10.push_primitive import PushCommand, PushPlan, PushResult, execute_push, plan_push

CONTROL_DT = 0.01


@dataclass(frozen=True)
class CycleSettings:
    """How a cycle pushes, waits and labels. Lengths [m], times [s], rates [Hz]."""

    push_speed: float = 0.25
    vision_hz: float = 5.0
    settle_max_s: float = 4.0
    still_samples: int = 3
    still_tol_m: float = 0.0025
    topple_ratio: float = 0.2
    #: the push's and retreat's last tracking samples count toward "still" (False: only samples
    #: taken after the retreat, the earlier behaviour)
    still_from_push: bool = True
    #: how the push is planned (:data:`lfd.tasks.ur10.push_primitive.IK_METHODS`)
    ik_method: str = "auto"
    #: render the push's and retreat's tracking samples only when a decision reads them (the last
    #: ``still_samples`` of them, once the arm is back up; see :class:`_Tracking`): every decision and
    #: label is the same as with every sample rendered, the other samples are not recorded
    defer_tracking: bool = False


@dataclass(frozen=True)
class Outcome:
    """A push's outcome as vision saw it: flags and the motion on/across the push line [m], [deg]."""

    success: bool
    slipped: bool
    toppled: bool
    stuck: bool
    along_m: float
    lateral_m: float
    travelled_m: float
    visible_top_m: float


@dataclass(frozen=True)
class CycleResult:
    """One cycle.

    Attributes:
        executed: the push line ran; ``skipped``: it did not (``reason`` from the primitive's SKIP_*).
        plan, push: the primitive's plan and result (``push`` None when planning failed).
        theta, distance: the push [rad], [m]; ``start``: the vision position (3,) it was planned at.
        end: the vision rest position (3,) after the cycle (NaN if not seen); ``end_detection`` the detection.
        still: vision judged the object at rest before ``settle_max_s``; ``settle_s`` the wait [s].
        outcome: labels from vision (None when nothing was pushed and the object was not seen).
        track_time, track_pos: tracking samples (T,) [s since the push started], (T, 3) [m, world].
    """

    executed: bool
    skipped: bool
    reason: str
    plan: PushPlan
    push: PushResult | None
    theta: float
    distance: float
    start: np.ndarray
    end: np.ndarray
    end_detection: Detection | None
    still: bool
    settle_s: float
    outcome: Outcome | None
    track_time: np.ndarray = field(default_factory=lambda: np.zeros(0))
    track_pos: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))


def visible_top(det: Detection) -> float:
    """Height [m] of the object's visible top (98th percentile of its points' z); NaN if not found."""
    if not det.found or len(det.points) == 0:
        return float("nan")
    return float(np.percentile(det.points.points[:, 2], 98.0))


def toppled_by_vision(det: Detection, upright_height: float, ratio: float = 0.2, *, rolls: bool = False) -> bool:
    """True if the visible top height differs from ``upright_height`` [m] by more than ``ratio`` of it
    (never for an object that ``rolls``: the ball has no upright)."""
    top = visible_top(det)
    return (not rolls) and bool(np.isfinite(top) and abs(top - upright_height) > ratio * upright_height)


def label_outcome(start: np.ndarray, end_det: Detection, theta: float, *, upright_height: float,
                  rolls: bool, collided: bool, ratio: float = 0.2) -> Outcome:
    """Outcome flags (see the module doc) from the vision start (3,) and end detection [m, world]."""
    if not end_det.found:  # not seen afterwards: off the table or hidden; nothing to measure
        return Outcome(False, False, False, collided, float("nan"), float("nan"), float("nan"), float("nan"))
    d = (end_det.position - start)[:2]
    u = np.array([np.cos(theta), np.sin(theta)])
    along = float(d @ u)
    lateral = float(abs(d[0] * u[1] - d[1] * u[0]))
    travelled = float(np.linalg.norm(d))
    toppled = toppled_by_vision(end_det, upright_height, ratio, rolls=rolls)
    stuck = collided or travelled < 0.01
    slipped = not toppled and not stuck and lateral > 0.02 and np.degrees(np.arctan2(lateral, along)) > 15.0
    success = not (toppled or stuck or slipped) and along > 0.03
    return Outcome(success, bool(slipped), toppled, stuck, along, lateral, travelled, visible_top(end_det))


class _Tracking:
    """Observer chain: ``observer`` every control step; vision tracking every ``1 / vision_hz`` s from
    the push on (and during the wait), with ``on_track`` per sample.

    ``keep`` > 0 defers the samples of the push and retreat: at a sample's tick only its depth noise
    is drawn (so the generator moves on exactly as if it had been rendered) and a copy of the state
    is kept, the last ``keep`` of them; :meth:`flush` renders those once the retreat is over. The
    wait then tracks live. A decision that reads only the last ``keep`` samples sees the same ones."""

    def __init__(self, ctx: Any, rng: np.random.Generator, hz: float, observer: Callable[[Any], None] | None,
                 on_track: Callable[[float, Detection], None] | None, keep: int = 0) -> None:
        self.ctx, self.rng, self.observer, self.on_track = ctx, rng, observer, on_track
        self.every = max(1, int(round(1.0 / (hz * CONTROL_DT))))
        self.active = False
        self.count = 0
        self.t0 = float("nan")
        self.time: list[float] = []
        self.pos: list[np.ndarray] = []
        self.keep = int(keep)
        self.kept: deque[tuple[float, Any, list[np.ndarray] | None]] = deque(maxlen=max(1, self.keep))
        self.deferred = 0

    def phase(self, name: str) -> None:
        if name == "push" and not self.active:
            self.active = True
            self.count = 0
            self.t0 = self.ctx.cell.time

    def sample(self) -> Detection:
        det = self.ctx.tracker.locate_now(self.ctx.threshold, self.rng)
        self._add(self.ctx.cell.time - self.t0, det)
        return det

    def _add(self, t: float, det: Detection) -> None:
        self.time.append(t)
        self.pos.append(det.position)
        if self.on_track is not None:
            self.on_track(t, det)

    def defer(self) -> None:
        """A deferred sample: its noise drawn now, the state kept for :meth:`flush`."""
        noise = self.ctx.tracker.draw_noise(self.rng)
        reuse = self.kept.popleft()[1] if len(self.kept) == self.keep else None  # its memory, for the copy
        self.kept.append((self.ctx.cell.time - self.t0, self.ctx.cell.copy_state(reuse), noise))
        self.deferred += 1

    def flush(self) -> None:
        """Render the kept samples (in order) and track live from now on."""
        for t, data, noise in self.kept:
            self._add(t, self.ctx.tracker.locate_now(self.ctx.threshold, noise=noise, data=data))
        self.deferred -= len(self.kept)
        self.kept.clear()
        self.keep = 0

    def __call__(self, cell: Any) -> None:
        if self.observer is not None:
            self.observer(cell)
        if not self.active:
            return
        if self.count % self.every == 0:
            if self.keep:
                self.defer()
            else:
                self.sample()
        self.count += 1


def wait_until_still(ctx: Any, tracking: _Tracking, settings: CycleSettings) -> tuple[bool, float]:
    """Step the cell until vision sees the object at rest (see the module doc); returns (still, waited [s])."""
    sub = max(1, int(round(CONTROL_DT / ctx.cell.timestep)))
    t0 = ctx.cell.time
    recent: list[np.ndarray] = []
    if tracking.keep:  # deferred samples of the push: render those the check below reads
        if not settings.still_from_push:
            tracking.kept.clear()
        tracking.flush()
    if not tracking.active:  # nothing was pushed (e.g. a collided approach): track from now on
        tracking.phase("push")
    elif settings.still_from_push:  # the push's and retreat's samples count: an object at rest needs no more
        for p in tracking.pos[::-1][:settings.still_samples]:
            if not np.all(np.isfinite(p)):
                break
            recent.insert(0, p[:2])
    if _still(recent, settings):
        return True, 0.0
    while ctx.cell.time - t0 < settings.settle_max_s:
        n = len(tracking.pos)
        while len(tracking.pos) == n:  # control steps until the tracker's next sample (its own cadence)
            ctx.cell.step(sub)
            tracking(ctx.cell)
        p = tracking.pos[-1]
        recent = ([*recent, p[:2]] if np.all(np.isfinite(p)) else [])[-settings.still_samples:]
        if _still(recent, settings):
            return True, ctx.cell.time - t0
    return False, ctx.cell.time - t0


def _still(recent: list[np.ndarray], settings: CycleSettings) -> bool:
    """``still_samples`` positions (2,) [m], all within ``still_tol_m`` of their mean."""
    if len(recent) < settings.still_samples:
        return False
    r = np.asarray(recent[-settings.still_samples:])
    return bool(np.max(np.linalg.norm(r - r.mean(axis=0), axis=1)) <= settings.still_tol_m)


def plan_cycle_push(ctx: Any, position_xy: np.ndarray, theta: float, distance: float,
                    settings: CycleSettings) -> PushPlan:
    """The primitive's plan of a push at vision position ``position_xy`` (2,) [m, world], from home."""
    target = np.array([position_xy[0], position_xy[1], ctx.catalogue.push_z])
    cmd = PushCommand(target, float(theta), float(distance), speed=settings.push_speed)
    return plan_push(ctx.arm, ctx.ik, cmd, q_start=ctx.home, seeds=ctx.push_seeds(cmd.start),
                     method=settings.ik_method)


def run_cycle(ctx: Any, start: Detection, theta: float, distance: float, rng: np.random.Generator, *,
              settings: CycleSettings | None = None, plan: PushPlan | None = None,
              observer: Callable[[Any], None] | None = None,
              on_track: Callable[[float, Detection], None] | None = None) -> CycleResult:
    """One push of the object seen at ``start`` along ``theta`` [rad] by ``distance`` [m] (see the module doc).

    ``ctx``: a loaded push cell (:class:`lfd.tasks.ur10.cell.PushCell`: cell, arm, ik, home,
    vision, tracker, threshold, catalogue, push_seeds); ``plan``: an already solved plan of this push.
    """
    s = settings or CycleSettings()
    obj = ctx.catalogue
    plan = plan if plan is not None else plan_cycle_push(ctx, start.position[:2], theta, distance, s)
    if not plan.success:
        return CycleResult(False, True, plan.reason, plan, None, float(theta), float(distance),
                           start.position.copy(), start.position.copy(), start, True, 0.0, None)
    tracking = _Tracking(ctx, rng, s.vision_hz, observer, on_track,
                         keep=s.still_samples if s.defer_tracking else 0)
    result = execute_push(ctx.arm, plan, control_dt=CONTROL_DT, observer=tracking, on_phase=tracking.phase)
    still, waited = wait_until_still(ctx, tracking, s)
    end = ctx.vision.locate_now(ctx.threshold, rng)
    outcome = label_outcome(start.position, end, theta, upright_height=obj.height, rolls=obj.name == "ball",
                            collided=result.reason == "push_collision", ratio=s.topple_ratio)
    return CycleResult(result.executed, result.skipped, result.reason, plan, result, float(theta), float(distance),
                       start.position.copy(), end.position.copy(), end, still, waited, outcome,
                       np.asarray(tracking.time, dtype=float), np.asarray(tracking.pos, dtype=float).reshape(-1, 3))


__all__ = [
    "CycleResult",
    "CycleSettings",
    "Outcome",
    "label_outcome",
    "plan_cycle_push",
    "run_cycle",
    "toppled_by_vision",
    "visible_top",
    "wait_until_still",
]
