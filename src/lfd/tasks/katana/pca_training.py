"""``lfd train-pca``: fit the PCA recogniser on an image set's training split and score it on its test split.

Shared by the CLI and ``experiments/recognition_seeds.py`` so both train and score the same way.
Scores: accuracy over the test images of trained objects (a rejection counts as wrong), and the reject
rate over the test images of untrained objects and empty views (cross or table), each also by label.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lfd.errors import InvalidInputError
from lfd.io.image_sets import ImageSet
from lfd.perception.recognition import Preprocessing, Recognition, confusion_matrix


@dataclass(frozen=True)
class TrainSettings:
    """Settings of :func:`train_on_image_set` (see :meth:`Recognition.train`); the defaults are
    ``lfd train-pca``'s: shadow-invariant chroma channels, one rejection threshold per object at twice
    its largest training distance."""

    prep: Preprocessing = field(default_factory=lambda: Preprocessing(channels="chroma"))
    energy: float = 0.85
    n_components: int | None = None
    reject_factor: float = 2.0
    per_class: bool = True


@dataclass(frozen=True)
class RecognitionScores:
    """Test-split scores of a recogniser.

    Attributes:
        accuracy: fraction of trained-object test images named correctly (nan if none).
        n_test: their number.
        false_reject_rate: fraction of them rejected as unknown.
        reject_rate: fraction of untrained-object / empty test images rejected (nan if none).
        n_reject_test: their number.
        reject_rate_by_label: per untrained label (e.g. ``block_unknown``, ``empty``).
        confusion: counts (classes, classes + 1), last column ``unknown``.
        classes: the trained objects (rows of ``confusion``).
        mistakes: ``(index, true, predicted, distance, placement)`` of every wrong answer (both kinds).
    """

    accuracy: float
    n_test: int
    false_reject_rate: float
    reject_rate: float
    n_reject_test: int
    reject_rate_by_label: dict[str, float]
    confusion: np.ndarray
    classes: list[str]
    mistakes: list[tuple[int, str, str, float, str]]

    def as_dict(self) -> dict:
        return {"accuracy": self.accuracy, "n_test": self.n_test, "false_reject_rate": self.false_reject_rate,
                "reject_rate": self.reject_rate, "n_reject_test": self.n_reject_test,
                "reject_rate_by_label": self.reject_rate_by_label, "confusion_matrix": self.confusion.tolist(),
                "confusion_columns": [*self.classes, "unknown"],
                "mistakes": [{"index": i, "true": t, "predicted": p, "distance": d, "placement": pl}
                             for i, t, p, d, pl in self.mistakes]}


def train_on_image_set(s: ImageSet, objects: list[str] | None = None,
                       settings: TrainSettings | None = None) -> Recognition:
    """Fit on the training images of ``objects`` (default: the set's objects), with each image's
    viewed-point pixel (``view_uv``) as the segmentation target."""
    cfg = settings or TrainSettings()
    trained = list(objects) if objects else s.object_names
    tr = s.mask("train", trained)
    if tr.sum() < 2:
        raise InvalidInputError(f"fewer than 2 training images of {trained}")
    uv = s.view_uv[tr] if s.view_uv is not None else None
    return Recognition.train(s.images[tr], s.labels[tr], s.background, prep=cfg.prep, energy=cfg.energy,
                             n_components=cfg.n_components, reject_factor=cfg.reject_factor, target_uv=uv,
                             per_class=cfg.per_class)


def evaluate_on_image_set(rec: Recognition, s: ImageSet, objects: list[str] | None = None) -> RecognitionScores:
    """Score ``rec`` on the test split of ``s`` (trained ``objects`` default: the model's classes)."""
    classes = rec.label_names
    trained = list(objects) if objects else classes
    te = s.mask("test", trained)
    neg = s.mask("test", exclude=trained)
    placement = s.placement if s.placement is not None else np.array(["cross"] * len(s), dtype=object)
    mistakes: list[tuple[int, str, str, float, str]] = []
    acc = fr = float("nan")
    cm = np.zeros((len(classes), len(classes) + 1), dtype=int)
    if te.any():
        p = rec.predict(s.images[te], target_uv=None if s.view_uv is None else s.view_uv[te])
        names = np.array(p.names, dtype=object)
        ok = names == s.labels[te]
        acc, fr = float(ok.mean()), float(p.rejected.mean())
        cm = confusion_matrix(list(s.labels[te]), p.names, classes)
        for i in np.flatnonzero(~ok):
            k = int(np.flatnonzero(te)[i])
            mistakes.append((k, str(s.labels[k]), str(names[i]), float(p.distances[i]), str(placement[k])))
    rej = float("nan")
    per: dict[str, float] = {}
    if neg.any():
        q = rec.predict(s.images[neg], target_uv=None if s.view_uv is None else s.view_uv[neg])
        rej = float(q.rejected.mean())
        labels = s.labels[neg]
        per = {str(lab): float(q.rejected[labels == lab].mean()) for lab in sorted(set(labels))}
        for i in np.flatnonzero(~q.rejected):
            k = int(np.flatnonzero(neg)[i])
            mistakes.append((k, str(s.labels[k]), q.names[i], float(q.distances[i]), str(placement[k])))
    return RecognitionScores(acc, int(te.sum()), fr, rej, int(neg.sum()), per, cm, classes, mistakes)


__all__ = ["RecognitionScores", "TrainSettings", "evaluate_on_image_set", "train_on_image_set"]
