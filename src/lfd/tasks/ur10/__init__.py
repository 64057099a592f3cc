"""The UR-10 pushing pipelines (study of push-effect learning and push planning).

Module map, from the cell up:

- :mod:`~lfd.tasks.ur10.cell`: the push cell (:class:`PushCell`, built from a :class:`PushCellConfig`):
  the simulated cell with one object, the arm, its IK, the depth cameras' vision and tracker;
- :mod:`~lfd.tasks.ur10.push_geometry`: the push's tool orientation, the push-line reach screen, the
  pushable region;
- :mod:`~lfd.tasks.ur10.push_primitive`: the study's push (``plan_push`` then ``execute_push``; failures
  as named ``SKIP_*`` reasons), its poses and lines solved in closed form by
  :mod:`~lfd.tasks.ur10.push_closed_form`;
- :mod:`~lfd.tasks.ur10.cycle`: one push cycle decided by vision (plan, push, wait until still, label);
- :mod:`~lfd.tasks.ur10.collection`: random-push data collection (``config``, one ``trial``, the
  ``campaign`` of trials);
- :mod:`~lfd.tasks.ur10.training`: push-effect models trained and scored on collected datasets;
- :mod:`~lfd.tasks.ur10.push_to_config`, :mod:`~lfd.tasks.ur10.feasibility`,
  :mod:`~lfd.tasks.ur10.replanning`, :mod:`~lfd.tasks.ur10.push_to`: closed-loop pushing to a goal (its
  options, the planners' feasibility, the decisions between pushes, the loop);
- :mod:`~lfd.tasks.ur10.reachability`: maps of the pushes the arm can execute.
"""

from lfd.tasks.ur10.cell import OBJECT_NAMES, SURFACE_NAMES, PushCell, PushCellConfig
from lfd.tasks.ur10.collection import CollectionConfig, CollectionSummary, collect_pushes, run_trial
from lfd.tasks.ur10.cycle import CycleResult, CycleSettings, run_cycle
from lfd.tasks.ur10.push_primitive import PushCommand, PushPlan, PushResult, execute_push, plan_push
from lfd.tasks.ur10.push_to import PushToResult, push_to, run_push_to
from lfd.tasks.ur10.push_to_config import PushToConfig
from lfd.tasks.ur10.reachability import ReachabilityConfig, compute_reachability
from lfd.tasks.ur10.training import TrainPushConfig, train_push

__all__ = [
    "OBJECT_NAMES",
    "SURFACE_NAMES",
    "CollectionConfig",
    "CollectionSummary",
    "CycleResult",
    "CycleSettings",
    "PushCell",
    "PushCellConfig",
    "PushCommand",
    "PushPlan",
    "PushResult",
    "PushToConfig",
    "PushToResult",
    "ReachabilityConfig",
    "TrainPushConfig",
    "collect_pushes",
    "compute_reachability",
    "execute_push",
    "plan_push",
    "push_to",
    "run_cycle",
    "run_push_to",
    "run_trial",
    "train_push",
]
