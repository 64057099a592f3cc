"""Where a learning campaign's prior comes from (``lfd learn-pushing --prior``), read from push datasets.

- ``travel``: no experience (:func:`lfd.learn.push_learning.travel_prior`);
- ``shape``: other objects' pushes mapped through the shape the cameras measure
  (:class:`lfd.learn.push_priors.ShapePrior`); each training object's shape is the median of
  :func:`lfd.perception.object_shape.measure_shape` over its segmented start clouds (``object_start/points``)
  in its dataset, and the new object's is measured the same way when the campaign first sees it;
- ``own``: the object's own first ``K`` pushes of a dataset (by trial index), learned before the first goal and
  counted as experience.

:func:`starting_point` is the one definition of ``--prior`` / ``--prior-data`` / ``--own-pushes`` / ``--model``
that ``lfd push-to --learn`` and ``lfd learn-pushing`` share: it checks the choice and reads its data before
anything moves, and :meth:`StartingPoint.experience` opens the experience file from it. A shape prior needs the
object seen first: :func:`adopt_shape_prior` measures it in the cell (:func:`sense_shape`) and maps the prior.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from lfd.errors import DataFileError, InvalidInputError, UnreachableError
from lfd.io.push_dataset import PushArrays, PushDataset, stack_pushes
from lfd.learn.push_learning import travel_prior
from lfd.learn.push_priors import ShapePrior
from lfd.learn.push_regression import LinearPushModel
from lfd.perception.object_shape import MIN_SHAPE_POINTS, ObjectShape, measure_shape, median_shape

if TYPE_CHECKING:
    from lfd.tasks.ur10.cell import PushCell
    from lfd.tasks.ur10.push_experience import PushExperience

#: The prior choices of ``--prior``.
PRIORS = ("travel", "shape", "own")
#: Start clouds read per dataset to measure its object's shape.
SHAPE_TRIALS = 40
#: The shape prior's ridge on its shape blocks (per push), chosen once, before any campaign, by leave-one-object-out
#: over the study's three objects on wood (``experiments/learn_by_doing.py --score-priors``): the best of
#: 0.01-10, and as good as pooling the objects (ridge inf) within 0.4 mm.
SHAPE_RIDGE = 10.0
#: The push lengths the travel prior is fitted over [m] (those of the collections).
TRAVEL_RANGE = (0.02, 0.12)
#: Looks at the object to measure its shape for a shape prior (the median is kept).
SHAPE_LOOKS = 3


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


@dataclass
class StartingPoint:
    """Where learning by doing starts (:func:`starting_point`).

    Attributes:
        kind: ``travel``, ``shape``, ``own`` or ``model`` (a ``--model`` file).
        prior: the model learning starts from (for ``shape``, the travel prior until :func:`adopt_shape_prior`).
        shape_prior: the shape prior to map through the object's measured shape (``shape`` only).
        own: the object's own first pushes, learned before anything moves (``own`` only).
        info: what the run records of it (kind, data, model file; the shape prior's objects and ridge; the shape
            measured, once it is).
    """

    kind: str
    prior: LinearPushModel
    shape_prior: ShapePrior | None = None
    own: PushArrays | None = None
    info: dict[str, Any] = field(default_factory=dict)

    def experience(self, path: str | Path, object_name: str, surface: str, strength: float, *,
                   update: bool = True) -> PushExperience:
        """The experience file ``path`` opened (or created) from this starting point (refused before anything
        moves if it is another object's or surface's); ``strength``: the prior counts as that many pushes."""
        from lfd.tasks.ur10.push_experience import PushExperience

        exp = PushExperience(path, object_name, surface, self.prior, strength, update=update, own=self.own)
        self.info.update(strength=strength, own_pushes=exp.own_pushes)
        return exp


def starting_point(kind: str, prior_data: list[Path] | tuple[Path, ...] = (), *, object_name: str, surface: str,
                   own_pushes: int = 10, model_path: Path | None = None) -> StartingPoint:
    """The starting point of ``--prior kind`` (or of ``--model model_path``, a linear push model), its data read.

    Raises:
        InvalidInputError: an unknown kind, a kind with data it does not take or without the data it needs,
            ``--model`` with a prior other than ``travel``, a model that is not linear.
        DataFileError: a dataset (or model) of another object or surface, damaged, or too small.
    """
    from lfd.validation import check_choice

    check_choice(kind, PRIORS, "--prior")
    data = [Path(p) for p in prior_data]
    if kind != "travel" and model_path is not None:
        raise InvalidInputError(f"--prior {kind} with --model {model_path}: choose one starting point")
    if kind == "travel" and data:
        raise InvalidInputError("--prior-data is for --prior shape or --prior own; --prior travel reads no data")
    if kind == "own" and len(data) != 1:
        raise InvalidInputError(f"--prior own: expected one --prior-data file of the {object_name}'s pushes, "
                                f"got {len(data)}")
    info: dict[str, Any] = {"kind": kind if model_path is None else "model", "data": [str(p) for p in data],
                            "model": str(model_path) if model_path is not None else None}
    if model_path is not None:
        from lfd.io.push_models import load_push_model

        model = load_push_model(model_path, object_name=object_name, surface=surface)
        if not isinstance(model, LinearPushModel):
            raise InvalidInputError(f"--model {model_path}: holds {model.name!r}, expected a linear push model "
                                    "(lfd train-push --model linear) to update")
        return StartingPoint("model", model, info=info)
    if kind == "shape":
        sp = shape_prior_from_datasets(data, new_object=object_name, surface=surface)
        info.update(shape_trained_on=sp.objects, shape_ridge=sp.ridge)
        return StartingPoint(kind, travel_prior(TRAVEL_RANGE), shape_prior=sp, info=info)
    own = own_first_pushes(data[0], object_name=object_name, surface=surface, k=own_pushes) if kind == "own" \
        else None
    return StartingPoint(kind, travel_prior(TRAVEL_RANGE), own=own, info=info)


def sense_shape(ctx: PushCell, rng: np.random.Generator, looks: int = SHAPE_LOOKS) -> ObjectShape:
    """The object's shape as the cameras measure it: the median over ``looks`` views of its segmented points.

    Raises:
        UnreachableError: the cameras do not see the object.
    """
    shapes = []
    with ctx.cell.ground_truth_fence():
        for _ in range(looks):
            det = ctx.vision.locate_now(ctx.threshold, rng)
            if det.found and len(det.points) >= MIN_SHAPE_POINTS:
                shapes.append(measure_shape(np.asarray(det.points.points, dtype=float),
                                            table_z=ctx.vision.table_z))
    if not shapes:
        raise UnreachableError(f"the cameras do not see the {ctx.config.object}: no shape to map a prior through")
    return median_shape(shapes)


def adopt_shape_prior(ctx: PushCell, experience: PushExperience, start: StartingPoint,
                      rng: np.random.Generator) -> ObjectShape | None:
    """With a shape prior: measure the placed object (:func:`sense_shape`), start ``experience`` from the prior's
    model of that shape (keeping every push it learned) and record the shape in ``start.info``; returns the shape
    (None, doing nothing, without a shape prior)."""
    if start.shape_prior is None:
        return None
    shape = sense_shape(ctx, rng)
    experience.set_prior(start.shape_prior.at(shape.features()))
    start.info["shape"] = shape.as_dict()
    return shape


__all__ = ["PRIORS", "SHAPE_LOOKS", "SHAPE_RIDGE", "SHAPE_TRIALS", "TRAVEL_RANGE", "StartingPoint",
           "adopt_shape_prior", "dataset_shape", "own_first_pushes", "sense_shape", "shape_prior_from_datasets",
           "starting_point"]
