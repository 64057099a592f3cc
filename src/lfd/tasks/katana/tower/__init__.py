"""``lfd build-tower``: the Katana finds, recognises, picks and stacks its blocks by itself.

- :mod:`~lfd.tasks.katana.tower.config`: settings, failure classes, the result and the build log;
- :mod:`~lfd.tasks.katana.tower.scatter`: the seeded scatter (the only ground-truth write);
- :mod:`~lfd.tasks.katana.tower.sensing`: overhead and wrist looks, recognition, the tower check;
- :mod:`~lfd.tasks.katana.tower.grasp`: grasp geometry (finger sizes, yaw periods, apparent sizes);
- :mod:`~lfd.tasks.katana.tower.motion`: legs through the DS, straight lines, reachability of lines;
- :mod:`~lfd.tasks.katana.tower.build`: the build loop (:class:`TowerBuilder`, :func:`build_tower`);
- :mod:`~lfd.tasks.katana.tower.disturb`: the scripted disturbances of ``--disturb`` (the simulation's side);
- :mod:`~lfd.tasks.katana.tower.scoring`: the truth after the build (inside ``cell.scoring()`` only).
"""

from lfd.tasks.katana.tower.build import TowerBuilder, build_tower
from lfd.tasks.katana.tower.config import (
    DISTURBANCES,
    FAILURE_CLASSES,
    BuildFailure,
    BuildLog,
    Estimate,
    TowerConfig,
    TowerResult,
)
from lfd.tasks.katana.tower.disturb import Disturber
from lfd.tasks.katana.tower.grasp import apparent_size_xy, block_geometry, finger_clearance, yaw_period
from lfd.tasks.katana.tower.motion import TowerMotion
from lfd.tasks.katana.tower.scatter import SPOT_CLEARANCE, scatter
from lfd.tasks.katana.tower.scoring import match_recognition, score_tower, true_positions
from lfd.tasks.katana.tower.sensing import TowerSensing

__all__ = [
    "DISTURBANCES",
    "FAILURE_CLASSES",
    "SPOT_CLEARANCE",
    "BuildFailure",
    "BuildLog",
    "Disturber",
    "Estimate",
    "TowerBuilder",
    "TowerConfig",
    "TowerMotion",
    "TowerResult",
    "TowerSensing",
    "apparent_size_xy",
    "block_geometry",
    "build_tower",
    "finger_clearance",
    "match_recognition",
    "scatter",
    "score_tower",
    "true_positions",
    "yaw_period",
]
