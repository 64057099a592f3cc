"""A tower build's settings, failure classes, results and build log (see :mod:`lfd.tasks.katana.tower`).

Frames: world [m] unless a name says ``_base``; yaws [rad] about +z.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import InvalidInputError
from lfd.plan.stacking import STRATEGIES
from lfd.sim.katana_scene import BLOCKS
from lfd.tasks.katana.setup import UNKNOWN_BLOCK
from lfd.validation import check_choice

FAIL_RECOGNITION = "recognition"
FAIL_LOCALISATION = "localisation"
FAIL_GRASP = "grasp"
FAIL_REACH = "reach/IK"
FAIL_COLLISION = "collision"
FAIL_COLLAPSE = "collapse"
FAILURE_CLASSES = (FAIL_RECOGNITION, FAIL_LOCALISATION, FAIL_GRASP, FAIL_REACH, FAIL_COLLISION, FAIL_COLLAPSE)

Progress = Callable[[str, int, int], None]
#: Kinds of scripted disturbance (:attr:`TowerConfig.disturb`; applied by :mod:`lfd.tasks.katana.tower.disturb`).
DISTURBANCES = ("none", "move", "knock", "nudge")
#: How a build times its moves (:attr:`TowerConfig.pace`).
PACES = ("servo", "fixed")
#: Scoring: an untrained object counts as left alone when it ends at most this far [m] from where it lay.
UNTRAINED_MOVED_TOL = 0.01


# ------------------------------------------------------------------ configuration
@dataclass(frozen=True)
class TowerConfig:
    """Settings of one tower build (validated by :meth:`validate` before any work).

    Attributes:
        seed: seed of the scatter (and of the ``random`` strategy).
        objects: blocks to scatter (catalogue names, or ``block_unknown`` for an untrained one).
        strategy: stacking strategy, one of :data:`~lfd.plan.stacking.STRATEGIES`.
        calibration, pca, pick_model, place_model: model files (calibration JSON, PCA folder, DS HDF5: SEDS or
            LPV-DS, opened by :func:`~lfd.learn.dynamical_system.load_ds`).
        out: output folder; video: record an MP4 from the front camera.
        wait_s: simulated wait before the stability check [s]; moved_tol: "stood" threshold [m].
        max_grasp_tries: attempts per block; max_replans: re-plans after a failed placement check;
        release_clearance: the held block is let go this far [m] above its support (a block that slipped
        a few mm down in the fingers then still lands without the arm pressing on the tower);
        overhead_supersample: overhead render scale.
        use_ds: drive approach and transport by the DS models (False: joint-space moves, for tests).
        ds_max_time: give up a DS segment after this long [s].
        disturb: ``none``, ``move``, ``knock`` or ``nudge`` (:mod:`lfd.tasks.katana.tower.disturb`, seeded by
            ``seed``).
        watch: the extra looks that notice disturbances (an overhead look before a pick whose estimate is older
            than the last carry, wrist looks on the approach, a wrist look from the hover point); None: on when
            ``disturb`` is not ``none``.
        pace: ``servo`` (lines and DS legs timed from the servos' velocity limits, grips ended by the finger
            gap, wrist looks in a nearest-first tour) or ``fixed`` (the earlier round-number speeds and
            durations, for before/after comparisons).
    """

    seed: int = 0
    objects: tuple[str, ...] = tuple(BLOCKS)
    strategy: str = "height"
    calibration: Path = Path("data/calibration/calibration.json")
    pca: Path = Path("data/pca")
    pick_model: Path = Path("data/models/seds_pick.h5")
    place_model: Path = Path("data/models/seds_place.h5")
    out: Path = Path("data/tower")
    video: bool = False
    viewer: bool = False
    wait_s: float = 5.0
    moved_tol: float = 0.01
    max_grasp_tries: int = 2
    max_replans: int = 2
    release_clearance: float = 0.008
    overhead_supersample: int = 2
    use_ds: bool = True
    ds_max_time: float = 15.0
    write_files: bool = True
    pace: str = "servo"
    disturb: str = "none"
    watch: bool | None = None

    @property
    def watching(self) -> bool:
        """Whether the build takes the looks that notice disturbances (see ``watch``)."""
        return self.disturb != "none" if self.watch is None else bool(self.watch)

    def validate(self) -> TowerConfig:
        if self.viewer:
            from lfd.sim.viewer import check_viewer

            check_viewer()
        known = set(BLOCKS) | {UNKNOWN_BLOCK}
        bad = [o for o in self.objects if o not in known]
        if bad:
            raise InvalidInputError(f"unknown objects {bad}. Available objects: {sorted(known)}")
        if not self.objects:
            raise InvalidInputError("--objects: give at least one block")
        if len(set(self.objects)) != len(self.objects):
            raise InvalidInputError(f"--objects lists a block twice: {list(self.objects)}")
        check_choice(self.strategy, STRATEGIES, "strategy", plural="strategies")
        check_choice(self.pace, PACES, "pace")
        check_choice(self.disturb, DISTURBANCES, "disturb", plural="disturbances")
        if not (self.wait_s >= 0 and self.moved_tol > 0) or self.max_grasp_tries < 1 or self.overhead_supersample < 1:
            raise InvalidInputError(f"--wait {self.wait_s}, moved_tol {self.moved_tol}, max_grasp_tries "
                                    f"{self.max_grasp_tries}, overhead_supersample {self.overhead_supersample}: "
                                    "expected --wait >= 0 [s], moved_tol > 0 [m], max_grasp_tries >= 1, "
                                    "overhead_supersample >= 1")
        return self


# ------------------------------------------------------------------ log, result, estimates
#: The phases a build's simulated time is charged to (:meth:`BuildLog.phase`); ``other`` is time outside any.
PHASES = ("look", "approach", "descent", "grasp", "lift", "transport", "place", "release", "clear", "check",
          "repair", "home", "wait", "other")


@dataclass
class BuildLog:
    """Every detection, recognition, grasp, placement and check, as JSON-ready dicts in time order, and the
    simulated time [s] spent in each phase (:data:`PHASES`).

    ``clock`` returns the simulated time [s]; phases nest, and time is charged to the innermost one."""

    events: list[dict[str, Any]] = field(default_factory=list)
    clock: Callable[[], float] | None = None
    phase_s: dict[str, float] = field(default_factory=lambda: dict.fromkeys(PHASES, 0.0))
    _stack: list[str] = field(default_factory=list)
    _mark: float = 0.0

    def add(self, kind: str, t: float, **info: Any) -> dict[str, Any]:
        ev = {"kind": kind, "t": round(float(t), 3), **info}
        self.events.append(ev)
        return ev

    def _charge(self) -> None:
        assert self.clock is not None
        now = self.clock()
        top = self._stack[-1] if self._stack else "other"
        self.phase_s[top] = self.phase_s.get(top, 0.0) + now - self._mark
        self._mark = now

    def start(self) -> None:
        """Start the phase clock now (time before it is not charged)."""
        if self.clock is not None:
            self._mark = self.clock()

    @contextmanager
    def phase(self, name: str) -> Iterator[None]:
        """Charge the simulated time inside the block to phase ``name`` (one of :data:`PHASES`)."""
        if self.clock is None:
            yield
            return
        self._charge()
        self._stack.append(name)
        try:
            yield
        finally:
            self._charge()
            self._stack.pop()

    def phases(self) -> dict[str, float]:
        """Simulated time [s] per phase so far (rounded to the control step's ms)."""
        if self.clock is not None and not self._stack:
            self._charge()
        return {k: round(v, 3) for k, v in self.phase_s.items()}


@dataclass(frozen=True)
class TowerResult:
    """Outcome of a build (the figures of ``metrics.json``)."""

    seed: int
    strategy: str
    objects: tuple[str, ...]
    plan: dict[str, Any]
    stacked: int
    planned: int
    height_m: float
    stood: bool
    max_moved_m: float
    sim_time_s: float
    wall_time_s: float
    cpu_time_s: float
    failure: str
    failure_reason: str
    recognised: dict[str, str]
    recognised_correctly: int
    n_detections: int
    grasp_attempts: int
    replans: int
    files: dict[str, str] = field(default_factory=dict)
    phase_s: dict[str, float] = field(default_factory=dict)
    blocks: dict[str, dict[str, Any]] = field(default_factory=dict)
    tolerances: dict[str, float] = field(default_factory=dict)
    disturb: str = "none"
    watching: bool = False
    disturbances: list[dict[str, Any]] = field(default_factory=list)
    responses: dict[str, int] = field(default_factory=dict)
    #: scoring: how far [m, table plane] each untrained object ended from where it was scattered
    untrained_moved_m: dict[str, float] = field(default_factory=dict)

    @property
    def left_alone(self) -> bool:
        """Every untrained object ended within :data:`UNTRAINED_MOVED_TOL` of where it lay (never carried off)."""
        return all(d <= UNTRAINED_MOVED_TOL for d in self.untrained_moved_m.values())

    @property
    def n_trained(self) -> int:
        """Number of trained (catalogue) objects scattered: what a full tower holds."""
        return sum(o != UNKNOWN_BLOCK for o in self.objects)

    @property
    def full(self) -> bool:
        """Every trained object stacked (on the tower, at rest, released) and the tower stood."""
        return self.stood and self.stacked == self.planned and self.planned == self.n_trained

    @property
    def stacked_fraction(self) -> float:
        """Partial credit: stacked blocks over trained objects scattered."""
        return self.stacked / max(self.n_trained, 1)

    def metrics(self) -> dict[str, Any]:
        d = asdict(self)
        d["full_tower"] = self.full
        d["untrained_left_alone"] = self.left_alone
        d["stacked_fraction"] = self.stacked_fraction
        d["disturbances_applied"] = sum("skipped" not in r for r in self.disturbances)
        d["disturbances_noticed"] = sum(bool(r.get("noticed")) for r in self.disturbances)
        d["realtime_ratio"] = self.wall_time_s / self.sim_time_s if self.sim_time_s > 0 else float("nan")
        return d


class BuildFailure(Exception):
    """Internal: a step failed with a named class."""

    def __init__(self, cls: str, reason: str) -> None:
        super().__init__(reason)
        self.cls, self.reason = cls, reason


@dataclass
class Estimate:
    """What the robot believes about one detected object (world frame)."""

    index: int
    label: str
    xy: np.ndarray
    yaw: float
    distance: float = float("nan")
    footprint: dict[str, Any] | None = None


__all__ = [
    "DISTURBANCES",
    "FAILURE_CLASSES",
    "FAIL_COLLAPSE",
    "FAIL_COLLISION",
    "FAIL_GRASP",
    "FAIL_LOCALISATION",
    "FAIL_REACH",
    "FAIL_RECOGNITION",
    "PHASES",
    "UNKNOWN_BLOCK",
    "BuildFailure",
    "BuildLog",
    "Estimate",
    "Progress",
    "TowerConfig",
    "TowerResult",
]
