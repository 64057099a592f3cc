"""The pushes push-to executes, kept as data (``lfd push-to --learn DATASET``) and learned from as they come.

:class:`PushExperience` opens (or creates) a push dataset of the object and surface, in the schema of
``lfd collect pushes`` and with its crash safety (each push is its own part file, renamed into place, so a kill
loses at most the push in progress). The pushes already in it and every push the loop executes update a
:class:`~lfd.learn.push_learning.PushLearner`, whose posterior is the model the next plan uses.

Each record holds what a collected trial holds for training (:func:`lfd.io.push_dataset.stack_pushes`): the push
(direction [rad, world], length [m]), the start and end positions by vision [m, world] and the vision labels;
the true start and end [m, world] ride along for scoring only. ``source = "push-to"`` and the goal mark where it
came from (``lfd collect pushes`` refuses to resume such a file: its design is not a collection's).
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from lfd.errors import DataFileError
from lfd.io.push_dataset import SCHEMA_VERSION, PushArrays, PushDataset, TrialRecord, stack_pushes
from lfd.learn.push_learning import PushLearner
from lfd.learn.push_regression import LinearPushModel
from lfd.tasks.ur10.cycle import CycleResult

#: ``source`` attribute of a push recorded by push-to (per trial, and in the file's ``collection`` header).
SOURCE_PUSH_TO = "push-to"


class PushExperience:
    """A push dataset being grown by push-to, and the model learned from it (see the module doc); ``update``
    False keeps the prior as the model (pushes still recorded and counted), the not-learning baseline.

    Raises (on construction, before anything moves):
        DataFileError: the file is another object's or surface's, of a newer schema, or damaged.
    """

    def __init__(self, path: str | Path, object_name: str, surface: str, prior: LinearPushModel,
                 strength: float = 10.0, *, update: bool = True, own: PushArrays | None = None) -> None:
        self.path = Path(path)
        self.update = update  # False: record every push but keep planning with the prior (the baseline)
        self.dataset = PushDataset.open(self.path, create={
            "object": object_name, "surface": surface,
            "collection": json.dumps({"source": SOURCE_PUSH_TO})})
        schema = int(self.dataset.attrs.get("schema_version", SCHEMA_VERSION))
        if schema > SCHEMA_VERSION:
            raise DataFileError(f"{self.path}: push dataset schema {schema}, newer than this lfd reads "
                                f"({SCHEMA_VERSION}); upgrade lfd or choose another --learn file")
        self.learner = PushLearner(prior, strength)
        self.prior_pushes = 0
        self.own_pushes = 0  # pushes of the object learned before the first goal (--prior own), not in the file
        if own is not None and len(own):
            self.learner.add(own.start_xy, own.theta, own.distance, own.end_xy)
            self.own_pushes = len(own)
        if len(self.dataset):
            try:
                arrays = stack_pushes(self.dataset)
            except DataFileError as exc:
                if "usable pushes" not in str(exc):
                    raise
            else:
                self.learner.add(arrays.start_xy, arrays.theta, arrays.distance, arrays.end_xy)
                self.prior_pushes = len(arrays)
        self.recorded = 0
        indices = self.dataset.indices()
        self._next_index = indices[-1] + 1 if indices else 0

    def set_prior(self, prior: LinearPushModel) -> None:
        """Start from ``prior`` instead, keeping every push learned so far (a prior made once the object is seen)."""
        self.learner = self.learner.with_prior(prior)

    def model(self) -> LinearPushModel:
        """The model after every push learned so far (the prior before any, and always without ``update``)."""
        return self.learner.model() if self.update else self.learner.prior

    def save_learned(self, path: str | Path) -> Path:
        """Write the model learned from every push (even without ``update``), with its metadata (pushes
        learned, prior, length range), as a push-model file."""
        from lfd.io.push_models import save_push_model

        learned = self.learner.model()
        return save_push_model(path, learned, meta=learned.extra)

    def record(self, cycle: CycleResult, true_start: np.ndarray, true_end: np.ndarray, *, goal: tuple[float, float],
               seed: int) -> None:
        """Write one executed push and learn from it (only if both ends were seen and it neither toppled
        nor stuck, as :func:`~lfd.io.push_dataset.stack_pushes` would use it). ``true_*``: scoring only."""
        oc = cycle.outcome
        toppled = bool(oc is not None and oc.toppled)
        stuck = bool(oc is None or oc.stuck)
        start, end = np.asarray(cycle.start, dtype=float), np.asarray(cycle.end, dtype=float)
        attrs: dict[str, Any] = {
            "source": SOURCE_PUSH_TO, "seed_entropy": int(seed), "goal": [float(goal[0]), float(goal[1])],
            "object": self.dataset.attrs.get("object"), "surface": self.dataset.attrs.get("surface"),
            "theta": float(cycle.theta), "distance": float(cycle.distance),
            "push_x": float(start[0]), "push_y": float(start[1]),
            "executed": bool(cycle.executed), "skipped": False, "knocked": False,
            "success": bool(oc is not None and oc.success), "slipped": bool(oc is not None and oc.slipped),
            "toppled": toppled, "stuck": stuck, "labels_from": "vision", "still": bool(cycle.still),
            "settle_s": float(cycle.settle_s), "push_reason": cycle.reason,
            "start_pos_vision": start.tolist(), "end_pos_vision": end.tolist(),
            "start_pos_true": np.asarray(true_start, dtype=float).tolist(),
            "end_pos_true": np.asarray(true_end, dtype=float).tolist(),
            "outcome": json.dumps(asdict(oc) if oc is not None else {}, default=float),
        }
        arrays = {"object_track/time": np.asarray(cycle.track_time, dtype=float),
                  "object_track/vision_pos": np.asarray(cycle.track_pos, dtype=float).reshape(-1, 3)}
        self.dataset.write_trial(TrialRecord(self._next_index, attrs, arrays))
        self._next_index += 1
        self.recorded += 1
        if cycle.executed and not toppled and not stuck and np.all(np.isfinite(start[:2])) and \
                np.all(np.isfinite(end[:2])):
            self.learner.add(start[None, :2], [cycle.theta], [cycle.distance], end[None, :2])


__all__ = ["SOURCE_PUSH_TO", "PushExperience"]
