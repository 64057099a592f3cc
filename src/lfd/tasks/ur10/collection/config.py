"""The options of one push collection (:class:`CollectionConfig`) and the per-trial generator."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from lfd.errors import InvalidInputError
from lfd.learn.push_effect import MIN_PUSH_DISTANCE
from lfd.tasks.ur10.cell import PushCellConfig
from lfd.validation import check_choice

#: ``obstacles``: pushes aimed at the sensed boxes (with ``obstacles``; :meth:`TrialObstacles.aim
#: <lfd.tasks.ur10.collection.obstacles.TrialObstacles.aim>`), the data on what the boxes do
DIRECTION_MODES = ("uniform", "32", "obstacles")
#: What a trial records: ``full`` (tracking samples, joints, images, start/end scene clouds, the objects'
#: points) or ``end`` (the start and end poses and labels and the objects' points only: no images,
#: joints, tracking or scene clouds; the push's tracking is rendered only where a decision reads it).
RECORD_MODES = ("full", "end")
#: Longest push length accepted [m] (the tool must stay on the table and in the arm's reach).
MAX_PUSH_DISTANCE = 0.20


@dataclass(frozen=True)
class CollectionConfig:
    """Options of one collection (one dataset file). Lengths [m], angles [deg], rates [Hz].

    The cell's own options (object, surface, image sizes, depth noise, drift) are those of
    :meth:`cell_config`; the fields stay flat because the dataset file records them as one JSON
    object (:meth:`file_attrs`) and a resumed run compares them key by key."""

    object: str
    surface: str
    n: int
    out: str
    seed: int = 0
    directions: str = "uniform"
    keep_reachable: bool = False
    workers: int = 1
    episode_len: int = 10
    push_distance: float = 0.10
    distance_range: tuple[float, float] | None = None
    push_speed: float = 0.25
    vision_hz: float = 5.0
    image_hz: float = 2.0
    image_width: int = 160
    image_height: int = 120
    depth_width: int = 320
    depth_height: int = 240
    track_width: int = 160
    track_height: int = 120
    depth_noise_m: float = 0.002
    drift_mm: float = 0.0
    drift_deg: float = 0.0
    cloud_voxel_m: float = 0.02
    max_attempts: int = 8
    settle_max_s: float = 4.0
    record: str = "full"
    #: fixed boxes placed on the table from ``seed`` (:meth:`layout`); 0: the study's empty table
    obstacles: int = 0

    def validate(self) -> CollectionConfig:
        from lfd.sim.obstacles import MAX_OBSTACLES

        if not (isinstance(self.obstacles, int | np.integer) and 0 <= self.obstacles <= MAX_OBSTACLES):
            raise InvalidInputError(f"obstacles: expected an integer 0 to {MAX_OBSTACLES}, got {self.obstacles!r}")
        self.cell_config().validate()
        check_choice(self.directions, DIRECTION_MODES, "direction mode", plural="modes")
        if self.directions == "obstacles" and not self.obstacles:
            raise InvalidInputError("direction mode 'obstacles' aims pushes at the boxes: expected obstacles >= 1")
        check_choice(self.record, RECORD_MODES, "record mode", plural="modes")
        if self.n < 1 or self.workers < 1 or self.episode_len < 1:
            raise InvalidInputError(f"n, workers and episode_len: expected integers >= 1, got {self.n}, "
                                    f"{self.workers}, {self.episode_len}")
        if self.vision_hz <= 0 or self.image_hz < 0:
            raise InvalidInputError(f"vision_hz {self.vision_hz}, image_hz {self.image_hz}: expected vision_hz > 0 "
                                    "and image_hz >= 0 [Hz]")
        if self.distance_range is not None:
            lo, hi = (float(v) for v in self.distance_range)
            if not MIN_PUSH_DISTANCE <= lo <= hi <= MAX_PUSH_DISTANCE:
                raise InvalidInputError(f"distance range {lo} .. {hi} m: expected {MIN_PUSH_DISTANCE} <= min <= "
                                        f"max <= {MAX_PUSH_DISTANCE} m (negative: the tool stops before the "
                                        "object's centre)")
        return self

    def trial_distance(self, index: int) -> float:
        """Push length [m] of trial ``index``: ``push_distance``, or uniform over ``distance_range``
        from a generator of its own (the trial's other draws stay as without a range)."""
        if self.distance_range is None:
            return float(self.push_distance)
        lo, hi = (float(v) for v in self.distance_range)
        rng = np.random.default_rng(np.random.SeedSequence(int(self.seed), spawn_key=(int(index), 1)))
        return float(rng.uniform(lo, hi))

    def layout(self) -> Any:
        """The collection's obstacle layout (:class:`~lfd.sim.obstacles.ObstacleLayout`): ``obstacles`` boxes
        from ``seed`` (:func:`~lfd.tasks.ur10.push_obstacles.layout_for`, the same boxes as ``push-to``'s and
        the environment's for that seed), or None without obstacles."""
        if not self.obstacles:
            return None
        from lfd.tasks.ur10.push_obstacles import layout_for

        return layout_for(int(self.seed), int(self.obstacles), self.object)

    def cell_config(self) -> PushCellConfig:
        """The push cell this collection runs in (object, surface, cameras, noise, drift, obstacles)."""
        layout = self.layout()
        return PushCellConfig(self.object, self.surface, seed=self.seed, depth_width=self.depth_width,
                              depth_height=self.depth_height, track_width=self.track_width,
                              track_height=self.track_height, depth_noise_m=self.depth_noise_m,
                              drift_mm=self.drift_mm, drift_deg=self.drift_deg, image_width=self.image_width,
                              image_height=self.image_height, obstacles=layout.boxes if layout else ())

    def file_attrs(self) -> dict[str, Any]:
        a = asdict(self)
        for k in ("n", "out", "workers"):
            a.pop(k)
        return a


def trial_rng(seed: int, index: int) -> np.random.Generator:
    """The generator of trial ``index``: independent of every other trial and of the worker count."""
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(index),)))


__all__ = ["DIRECTION_MODES", "MAX_PUSH_DISTANCE", "RECORD_MODES", "CollectionConfig", "trial_rng"]
