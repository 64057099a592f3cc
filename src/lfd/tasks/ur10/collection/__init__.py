"""Autonomous random-push data collection in the UR-10 cell (``lfd collect pushes``).

- :mod:`~lfd.tasks.ur10.collection.config`: :class:`CollectionConfig` (one dataset file's options) and
  the per-trial generator;
- :mod:`~lfd.tasks.ur10.collection.trial`: one trial (place or find the object, draw and plan a push,
  run it, record it);
- :mod:`~lfd.tasks.ur10.collection.campaign`: the campaign of trials (episodes, resume, workers,
  summary, :func:`collect_pushes`).
"""

from lfd.tasks.ur10.collection.campaign import (
    CollectionSummary,
    CollectionWorker,
    EpisodeTask,
    check_resume_options,
    collect_pushes,
    collection_worker,
    episode_records,
    pending_tasks,
    run_episode,
    summarize,
)
from lfd.tasks.ur10.collection.config import DIRECTION_MODES, MAX_PUSH_DISTANCE, CollectionConfig, trial_rng
from lfd.tasks.ur10.collection.trial import choose_direction, run_trial

__all__ = [
    "DIRECTION_MODES",
    "MAX_PUSH_DISTANCE",
    "CollectionConfig",
    "CollectionSummary",
    "CollectionWorker",
    "EpisodeTask",
    "check_resume_options",
    "choose_direction",
    "collect_pushes",
    "collection_worker",
    "episode_records",
    "pending_tasks",
    "run_episode",
    "run_trial",
    "summarize",
    "trial_rng",
]
