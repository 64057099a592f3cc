"""Autonomous random-push data collection in the UR-10 cell (study section 3.5 + the 5.1.3 improvement).

One trial: the arm starts at home; the vision system finds the object (resetting it automatically
when it is off the table, tipped over or outside the pushable region); a direction is drawn
(uniform, the study's 32 discrete ones, or ``keep_reachable``: only directions whose expected end
point stays inside the region); the push is planned (unplannable directions are redrawn, each
counted by its skip reason); the push runs as one :mod:`lfd.tasks.ur10.cycle` (shared with
``push-to``): tracked by vision (and ground truth, for scoring) at ``vision_hz``, joints at every
10 ms control step, wrist and side images at ``image_hz``; after the retreat the cameras watch the
object until it is still. Every decision (pushable, tipped over, still, the outcome labels) comes
from vision under the cell's ground-truth fence; an approach that collided and knocked the object
is recorded as what happened (the next trial starts there), not undone.

Determinism and resuming: trial ``i`` draws everything from ``SeedSequence(seed, spawn_key=(i,))``.
Trials come in *episodes* of ``episode_len`` consecutive trials; within an episode each trial
starts where the previous one left the object (its final true pose is stored in the file), and
every episode starts from a fresh random placement. A resumed or parallel run therefore produces
exactly the trials an uninterrupted single-process run would, and ``--workers`` can run episodes in
parallel (``--backend local``: spawned processes; ``ray``: Ray actors, see :mod:`lfd.parallel`; one
cell per worker, kept between episodes) while the parent writes the one file.

This module is the campaign (episodes, resume, workers, summary, :func:`collect_pushes`); one trial
is :mod:`lfd.tasks.ur10.collection.trial`, the options :mod:`lfd.tasks.ur10.collection.config`.
"""

from __future__ import annotations

import json
import time
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import DataFileError
from lfd.io.push_dataset import PushDataset, TrialRecord, dataset_obstacles, vector_attr
from lfd.parallel import BackendOptions, WorkerPool, WorkerSpec
from lfd.tasks.ur10.cell import PushCell
from lfd.tasks.ur10.collection.config import CollectionConfig
from lfd.tasks.ur10.collection.obstacles import TrialObstacles
from lfd.tasks.ur10.collection.trial import run_trial


def _next_start(attrs: dict[str, Any]) -> list[float]:
    """Where the trial after one with ``attrs`` starts (``next_pose``; older files: ``end_pose``)."""
    return vector_attr(attrs.get("next_pose", attrs["end_pose"])).tolist()


# ---------------------------------------------------------------------------------------------- scheduling
@dataclass(frozen=True)
class EpisodeTask:
    """Trials ``indices`` (consecutive, in one episode) to run, the first starting from ``start``."""

    episode: int
    indices: tuple[int, ...]
    start: list[float] | None


def pending_tasks(n: int, episode_len: int, done: dict[int, dict[str, Any]]) -> list[EpisodeTask]:
    """The episodes with missing trials among ``0..n-1``, given the attributes of the done trials."""
    tasks = []
    for e in range((n + episode_len - 1) // episode_len):
        idx = range(e * episode_len, min((e + 1) * episode_len, n))
        missing = [i for i in idx if i not in done]
        if not missing:
            continue
        first = missing[0]
        prev = first - 1
        start = None
        if first > idx[0] and prev in done:
            start = _next_start(done[prev])
        tasks.append(EpisodeTask(e, tuple(missing), start))
    return tasks


@dataclass
class CollectionWorker:
    """What one process collects with: its push cell (kept alive between episodes), the options and, with
    obstacles, its table survey (the same in every worker: a function of the seed and the scene)."""

    push_cell: PushCell
    config: CollectionConfig
    obstacles: TrialObstacles | None = None

    @classmethod
    def build(cls, config: CollectionConfig) -> CollectionWorker:
        cell = PushCell(config.cell_config())
        return cls(cell, config, TrialObstacles.survey(cell, config.seed) if config.obstacles else None)

    def close(self) -> None:
        self.push_cell.close()


def run_episode(worker: CollectionWorker, task: EpisodeTask, emit: Callable[[TrialRecord], None]) -> None:
    """Run an episode's missing trials in order, handing each finished record to ``emit``."""
    for rec in episode_records(worker, task):
        emit(rec)


def episode_records(worker: CollectionWorker, task: EpisodeTask) -> Iterator[TrialRecord]:
    """An episode's missing trials run in order, each record yielded as soon as it is finished."""
    start = task.start
    prev = None
    for i in task.indices:
        if prev is not None and i != prev + 1:
            start = None  # a gap (should not happen): start afresh
        rec = run_trial(worker.push_cell, worker.config, i, start, worker.obstacles)
        yield rec
        start = _next_start(rec.attrs)
        prev = i


# the collection as a lfd.parallel worker: a push cell kept alive between episodes
def _worker_setup(config: CollectionConfig) -> CollectionWorker:
    return CollectionWorker.build(config)


def _worker_close(worker: CollectionWorker) -> None:
    worker.close()


def _rest_of_episode(task: EpisodeTask, received: int, last: TrialRecord) -> EpisodeTask | None:
    """What is left of ``task`` after its first ``received`` trials (the last one ``last``) were
    written: the remaining trials, starting where ``last`` left the object (as a resumed run)."""
    rest = task.indices[received:]
    return EpisodeTask(task.episode, rest, _next_start(last.attrs)) if rest else None


def collection_worker(config: CollectionConfig) -> WorkerSpec:
    """The collection's worker for :class:`lfd.parallel.WorkerPool`: one :class:`CollectionWorker` per
    worker, an :class:`EpisodeTask` per task, a :class:`TrialRecord` per finished trial."""
    return WorkerSpec(setup=_worker_setup, work=episode_records, arg=config, teardown=_worker_close,
                      resume=_rest_of_episode)


@dataclass
class CollectionSummary:
    """What a collection did. ``trials`` counts the whole file; ``new_trials`` this run."""

    path: Path
    trials: int
    new_trials: int
    executed: int
    skipped: dict[str, int]
    resets: int
    wall_s: float
    trials_per_min: float
    vision_median_err_mm: float
    vision_start_median_err_mm: float
    outcomes: dict[str, int] = field(default_factory=dict)
    #: with obstacles: executed pushes that ended against a box by vision and by ground truth, that touched one
    #: (ground truth), those where vision and truth agree, the trials with the arm touching a box, and the
    #: pushes aimed at a box (``--directions obstacles``) and how many of them touched one
    obstacle_outcomes: dict[str, int] = field(default_factory=dict)

    def metrics(self) -> dict[str, Any]:
        d = asdict(self)
        d["path"] = str(self.path)
        return d


def summarize(dataset: PushDataset, new_trials: int, wall_s: float) -> CollectionSummary:
    """Summary of a dataset file (skips by reason include the redrawn directions)."""
    attrs = dataset.trial_attrs()
    skipped: Counter[str] = Counter()
    outcomes: Counter[str] = Counter()
    errs, errs0 = [], []
    resets = 0
    executed = 0
    for a in attrs.values():
        for r in json.loads(a.get("skipped_attempts", "[]")):
            skipped[r] += 1
        resets += int(a.get("resets", 0))
        executed += bool(a.get("executed"))
        for flag in ("success", "slipped", "toppled", "stuck", "skipped"):
            outcomes[flag] += bool(a.get(flag))
        if np.isfinite(a.get("vision_err_median_mm", np.nan)):
            errs.append(a["vision_err_median_mm"])
        if np.isfinite(a.get("vision_err_start_mm", np.nan)):
            errs0.append(a["vision_err_start_mm"])
    tpm = new_trials / (wall_s / 60.0) if wall_s > 0 and new_trials else 0.0
    return CollectionSummary(dataset.path, len(attrs), new_trials, executed, dict(skipped), resets, wall_s, tpm,
                             float(np.median(errs)) if errs else float("nan"),
                             float(np.median(errs0)) if errs0 else float("nan"), dict(outcomes),
                             obstacle_outcomes(attrs.values()) if dataset_obstacles(dataset) else {})


def obstacle_outcomes(attrs: Any) -> dict[str, int]:
    """Counts over the trials' attributes ``attrs`` (an iterable of dicts) of a collection with obstacles."""
    out = {"executed": 0, "against_vision": 0, "against_true": 0, "touched_true": 0, "agree": 0,
           "arm_touched_true": 0, "aimed": 0, "aimed_touched_true": 0}
    for a in attrs:
        out["arm_touched_true"] += int(a.get("arm_obstacle_contact_steps_true", 0)) > 0
        if not bool(a.get("executed")):
            continue
        vision, true = bool(a.get("against_obstacle")), bool(a.get("against_obstacle_true"))
        out["executed"] += 1
        out["against_vision"] += vision
        out["against_true"] += true
        out["agree"] += vision == true
        touched = int(a.get("obstacle_contact_steps_true", 0)) > 0
        out["touched_true"] += touched
        if bool(a.get("aimed_at_obstacle")):
            out["aimed"] += 1
            out["aimed_touched_true"] += touched
    return out


def _comparable(value: Any) -> Any:
    """A recorded option in a form that compares equal across JSON round trips (numbers as float lists)."""
    if value is None or isinstance(value, str | bool):
        return value
    try:
        return np.atleast_1d(np.asarray(value, dtype=float)).tolist()
    except (TypeError, ValueError):
        return value


def refuse_experience_file(path: str | Path) -> None:
    """Refuse to collect into a file of the pushes push-to made (``push-to --learn``): its design is not a
    collection's, so resuming it would mix the two."""
    if not Path(path).is_file():
        return
    raw = PushDataset.open(path).attrs.get("collection", "{}")
    try:
        stored = json.loads(raw) if isinstance(raw, str) and raw else {}
    except ValueError:
        return  # check_resume_options names a broken header
    if isinstance(stored, dict) and stored.get("source") == "push-to":
        raise DataFileError(f"{path} holds the pushes push-to made (--learn), not a collection; collect into "
                            "another --out (train-push reads both)")


def check_resume_options(ds: PushDataset, config: CollectionConfig) -> None:
    """Refuse to resume a file collected with other trial settings (push length, directions, speed,
    vision and image rates, noise, drift, episode length, ...): its trials would mix two designs.
    Settings the file does not record (older files) are not compared, except the push length, whose
    old default was 10 cm."""
    raw = ds.attrs.get("collection", "{}")
    try:
        stored = json.loads(raw) if isinstance(raw, str) and raw else {}
    except ValueError:
        raise DataFileError(f"{ds.path}: its 'collection' attribute is not valid JSON") from None
    stored.setdefault("distance_range", None)
    stored.setdefault("push_distance", 0.10)
    stored.setdefault("obstacles", 0)
    for key, new in config.file_attrs().items():
        if key in stored and _comparable(stored[key]) != _comparable(new):
            raise DataFileError(f"{ds.path} was collected with {key}={stored[key]!r}, not {new!r}; "
                                "resume it with the same setting or choose another --out")


def dataset_header(config: CollectionConfig) -> dict[str, Any]:
    """The file attributes a collection creates its dataset with: object, surface, seed, the options
    (``collection``) and, with obstacles, their number and the true layout (``obstacle_layout``, for scoring;
    each trial records the sensed boxes)."""
    header: dict[str, Any] = {"object": config.object, "surface": config.surface, "seed": config.seed,
                              "collection": config.file_attrs()}
    layout = config.layout()
    if layout is not None:
        header |= {"obstacles": int(config.obstacles), "obstacle_layout": layout.as_dict()}
    return header


def collect_pushes(config: CollectionConfig, *, progress: Callable[[int, int], None] | None = None,
                   backend: str = "local", ray_address: str | None = None) -> CollectionSummary:
    """Collect ``config.n`` trials into ``config.out`` (resuming what is there); see the module doc.

    ``progress(done, total)`` is called after every written trial. ``backend``: ``local`` (processes
    on this machine, ``config.workers`` of them) or ``ray`` (as many Ray actors, on ``ray_address`` /
    ``$RAY_ADDRESS`` or a local Ray); the trials are the same either way, and this process writes them.
    """
    config.validate()
    options = BackendOptions(backend, config.workers, ray_address).validate()
    wall0 = time.perf_counter()
    refuse_experience_file(config.out)
    ds = PushDataset.open(config.out, create=dataset_header(config))
    check_resume_options(ds, config)
    done = ds.trial_attrs()
    tasks = pending_tasks(config.n, config.episode_len, done)
    total = config.n
    count = len([i for i in done if i < config.n])
    new = 0
    if progress:
        progress(count, total)

    def emit(rec: TrialRecord) -> None:
        nonlocal count, new
        ds.write_trial(rec)
        count += 1
        new += 1
        if progress:
            progress(count, total)

    if tasks:
        _run_parallel(config, tasks, emit, options)
    return summarize(ds, new, time.perf_counter() - wall0)


def _run_parallel(config: CollectionConfig, tasks: list[EpisodeTask], emit: Callable[[TrialRecord], None],
                  options: BackendOptions) -> None:
    """Run ``tasks`` on the chosen backend (local with 1 worker: in this process), handing every trial
    record to ``emit`` in this process as it arrives (a lost worker's episode is rerun from its
    first unwritten trial)."""
    with WorkerPool(collection_worker(config), options) as pool:
        for _, rec in pool.imap(tasks):
            emit(rec)


__all__ = [
    "CollectionSummary",
    "CollectionWorker",
    "EpisodeTask",
    "check_resume_options",
    "collect_pushes",
    "collection_worker",
    "dataset_header",
    "obstacle_outcomes",
    "episode_records",
    "pending_tasks",
    "run_episode",
    "summarize",
]
