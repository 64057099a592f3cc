"""Where a learning campaign's prior comes from (``lfd learn-pushing --prior``), read from push datasets.

- ``travel``: no experience (:func:`lfd.learn.push_learning.travel_prior`);
- ``shape``: other objects' pushes mapped through the shape the cameras measure
  (:class:`lfd.learn.push_priors.ShapePrior`); each training object's shape is the median of
  :func:`lfd.perception.object_shape.measure_shape` over its segmented start clouds (``object_start/points``)
  in its dataset, and the new object's is measured the same way when the campaign first sees it;
- ``own``: the object's own first ``K`` pushes of a dataset (by trial index), learned before the first goal and
  counted as experience.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lfd.errors import DataFileError, InvalidInputError
from lfd.io.push_dataset import PushArrays, PushDataset, stack_pushes
from lfd.learn.push_priors import ShapePrior
from lfd.perception.object_shape import ObjectShape, measure_shape, median_shape

#: The prior choices of ``--prior``.
PRIORS = ("travel", "shape", "own")
#: Start clouds read per dataset to measure its object's shape.
SHAPE_TRIALS = 40
#: The shape prior's ridge on its shape blocks (per push), chosen once, before any campaign, by leave-one-object-out
#: over the study's three objects on wood (``experiments/learn_by_doing.py --score-priors``): the best of
#: 0.01-10, and as good as pooling the objects (ridge inf) within 0.4 mm.
SHAPE_RIDGE = 10.0


def dataset_shape(ds: PushDataset, indices: list[int] | np.ndarray, max_trials: int = SHAPE_TRIALS) -> ObjectShape:
    """The median measured shape of a dataset's object over the start clouds of up to ``max_trials`` of
    ``indices``.

    Raises:
        DataFileError: none of those trials has a start cloud to measure.
    """
    shapes = []
    for idx in list(indices)[:max_trials]:
        pts = ds.read_dataset(int(idx), "object_start/points")
        if pts is not None and len(pts) >= 20:
            shapes.append(measure_shape(np.asarray(pts, dtype=float)))
    if not shapes:
        raise DataFileError(f"{ds.path}: no trial holds the object's start cloud (object_start/points) to measure "
                            "its shape")
    return median_shape(shapes)


def shape_prior_from_datasets(paths: list[Path] | tuple[Path, ...], *, new_object: str, surface: str,
                              ridge: float = SHAPE_RIDGE) -> ShapePrior:
    """The shape prior fitted on the pushes of ``paths`` (other objects than ``new_object``, on ``surface``).

    Raises:
        InvalidInputError: no dataset, or a dataset of ``new_object`` itself.
        DataFileError: a dataset of another surface, damaged, or without usable pushes or start clouds.
    """
    if not paths:
        raise InvalidInputError("--prior shape: give the other objects' push datasets with --prior-data")
    parts, shapes = [], []
    for p in paths:
        ds = PushDataset.open(p)
        obj, surf = str(ds.attrs.get("object", "")), str(ds.attrs.get("surface", ""))
        if obj == new_object:
            raise InvalidInputError(f"--prior-data {p}: pushes of the {new_object} itself; the shape prior learns "
                                    "from other objects (use --prior own for the object's own pushes)")
        if surf != surface:
            raise DataFileError(f"--prior-data {p}: pushes on {surf!r}, expected {surface!r}")
        arrays = stack_pushes(ds, min_trials=10)
        parts.append(arrays)
        shapes.append(np.repeat(dataset_shape(ds, arrays.index).features()[None], len(arrays), axis=0))
    a = PushArrays.concat(parts)
    return ShapePrior.fit(a.start_xy, a.theta, a.distance, a.end_xy, np.vstack(shapes), a.object, ridge=ridge)


def own_first_pushes(path: Path, *, object_name: str, surface: str, k: int) -> PushArrays:
    """The first ``k`` usable pushes (by trial index) of a dataset of ``object_name`` on ``surface``.

    Raises:
        InvalidInputError: ``k`` < 1.
        DataFileError: a dataset of another object or surface, or fewer than ``k`` usable pushes.
    """
    if k < 1:
        raise InvalidInputError(f"--own-pushes {k}: expected at least 1 push")
    ds = PushDataset.open(path)
    obj, surf = str(ds.attrs.get("object", "")), str(ds.attrs.get("surface", ""))
    if (obj, surf) != (object_name, surface):
        raise DataFileError(f"--prior-data {path}: pushes of the {obj} on {surf}, expected the {object_name} on "
                            f"{surface} (--prior own learns the object's own pushes)")
    arrays = stack_pushes(ds, min_trials=k)
    return arrays.subset(np.argsort(arrays.index, kind="stable")[:k])


__all__ = ["PRIORS", "SHAPE_RIDGE", "SHAPE_TRIALS", "dataset_shape", "own_first_pushes",
           "shape_prior_from_datasets"]
