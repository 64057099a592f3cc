"""Linear push-effect regressions: the study's basis functions Phi0..Phi3 and a push-frame model.

Frames and units: start and end positions on the table in the **world** frame [m]; ``theta`` the push
direction about the vertical [rad] (0 = world +x), wrapped to [-pi, pi) before it enters a feature
(the study's raw angle is a feature of Phi0..Phi3, so its wrap matters); ``distance`` the commanded push
length [m].

Basis sets (each extends the previous one)::

    phi0 = [1, X0, Y0, theta]
    phi1 = phi0 + [cos theta, sin theta]
    phi2 = phi1 + [cos^2 theta, sin^2 theta]
    phi3 = phi2 + [X0 cos theta, Y0 sin theta]

They predict the world end point (Xf, Yf), one least-squares weight vector per coordinate. Note that
``cos^2 + sin^2 = 1`` duplicates the constant column in phi2/phi3: the design matrix has rank D - 1,
and :func:`fit_linear` returns the minimum-norm solution (predictions are unique, weights along the
null direction are not).

``push-frame``: the target is the displacement in the push frame, ``along`` (on ``u = (cos, sin)``) and
``side`` (on ``n = (-sin, cos)``, positive to the left of the push), with the features
``[1, cos theta, sin theta, X0, Y0]`` (plus ``[d, d cos theta, d sin theta]`` when the push length
varies); the end point is ``start + along u + side n``. Physics suggests it: a push carries the object
about a fixed distance along itself, whatever the direction.

``push-frame-yaw``: push-frame plus the push direction relative to the object's vision yaw before the
push, ``phi = theta - object_yaw``, encoded with the object's symmetry: ``[cos 2phi, sin 2phi]`` (valid
for a pi-symmetric yaw such as the brick's) plus ``[cos phi, sin phi]`` when the model is
``yaw_resolved`` (a head/tail-resolved yaw, the duck's). A NaN yaw (the ball; an unseen footprint)
gives zeros in these columns (no information). Same target as push-frame. Predicting needs
``object_yaw=`` [rad, world]: these models are for one-step prediction and do **not** fit the planners'
:class:`~lfd.learn.push_effect.PushEffectModel` call ``predict(start, theta, distance)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError, TrainingError
from lfd.learn.push_effect import DEFAULT_PUSH_DISTANCE, MIN_PUSH_DISTANCE

PHI_SETS = ("phi0", "phi1", "phi2", "phi3")
FEATURE_SETS = (*PHI_SETS, "push-frame", "push-frame-yaw")
#: feature sets whose target is the push-frame displacement (along, side)
PUSH_FRAME_SETS = ("push-frame", "push-frame-yaw")
#: feature sets that need the object's yaw before the push
YAW_SETS = ("push-frame-yaw",)

_PHI_NAMES = {
    "phi0": ["1", "X0", "Y0", "theta"],
    "phi1": ["1", "X0", "Y0", "theta", "cos", "sin"],
    "phi2": ["1", "X0", "Y0", "theta", "cos", "sin", "cos^2", "sin^2"],
    "phi3": ["1", "X0", "Y0", "theta", "cos", "sin", "cos^2", "sin^2", "X0 cos", "Y0 sin"],
}
_PUSH_FRAME_NAMES = ["1", "cos", "sin", "X0", "Y0"]
_DISTANCE_NAMES = ["d", "d cos", "d sin"]
_YAW_NAMES = ["cos 2phi", "sin 2phi"]
_YAW_RESOLVED_NAMES = ["cos phi", "sin phi"]


def wrap_angle(theta: npt.ArrayLike) -> np.ndarray:
    """Angles [rad] wrapped to [-pi, pi)."""
    t = np.asarray(theta, dtype=float)
    return (t + np.pi) % (2.0 * np.pi) - np.pi


def check_inputs(start_xy: npt.ArrayLike, theta: npt.ArrayLike, distance: npt.ArrayLike | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Canonical push inputs: starts (N, 2) [m], theta (N,) [rad], distance (N,) [m] and whether the
    input was a single push (start (2,), scalar theta).

    Raises:
        InvalidInputError: wrong shapes, mismatched lengths, NaN/inf, or a distance below
            :data:`~lfd.learn.push_effect.MIN_PUSH_DISTANCE`.
    """
    s = np.asarray(start_xy, dtype=float)
    single = s.ndim == 1
    s = np.atleast_2d(s)
    if s.ndim != 2 or s.shape[1] < 2:
        raise InvalidInputError(f"start_xy: expected shape (N, 2) or (2,), got {np.shape(start_xy)}")
    s = s[:, :2]
    t = np.atleast_1d(np.asarray(theta, dtype=float)).ravel()
    if t.size == 1 and len(s) > 1:
        t = np.full(len(s), t[0])
    if len(t) != len(s):
        raise InvalidInputError(f"theta: expected {len(s)} directions, got {len(t)}")
    if distance is None:
        d = np.full(len(s), DEFAULT_PUSH_DISTANCE)
    else:
        d = np.atleast_1d(np.asarray(distance, dtype=float)).ravel()
        if d.size == 1 and len(s) > 1:
            d = np.full(len(s), d[0])
        if len(d) != len(s):
            raise InvalidInputError(f"distance: expected {len(s)} push lengths, got {len(d)}")
        if np.any(d < MIN_PUSH_DISTANCE - 1e-12):
            raise InvalidInputError(f"distance: push lengths must be >= {MIN_PUSH_DISTANCE} m (the tool stopping "
                                    f"{-MIN_PUSH_DISTANCE * 100:.0f} cm before the object's centre)")
    for name, a in (("start_xy", s), ("theta", t), ("distance", d)):
        if not np.all(np.isfinite(a)):
            raise InvalidInputError(f"{name}: contains NaN or inf; expected finite numbers")
    return s, t, d, single


def push_frame(theta: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Unit push direction ``u`` (N, 2) and its left normal ``n`` (N, 2) in the world frame."""
    t = np.atleast_1d(np.asarray(theta, dtype=float))
    u = np.stack([np.cos(t), np.sin(t)], axis=-1)
    n = np.stack([-np.sin(t), np.cos(t)], axis=-1)
    return u, n


def to_push_frame(start_xy: np.ndarray, end_xy: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Displacement (N, 2) = (along, side) [m] of ``end - start`` in the push frame of ``theta``."""
    u, n = push_frame(theta)
    d = np.asarray(end_xy, dtype=float) - np.asarray(start_xy, dtype=float)
    return np.stack([np.sum(d * u, axis=1), np.sum(d * n, axis=1)], axis=1)


def from_push_frame(start_xy: np.ndarray, disp: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """End points (N, 2) [m, world] from push-frame displacements (N, 2) = (along, side)."""
    u, n = push_frame(theta)
    return np.asarray(start_xy, dtype=float) + disp[:, :1] * u + disp[:, 1:2] * n


def feature_names(features: str, uses_distance: bool = False, yaw_resolved: bool = False) -> list[str]:
    """Column names of :func:`push_features`."""
    if features in _PHI_NAMES:
        names = list(_PHI_NAMES[features])
    elif features in PUSH_FRAME_SETS:
        names = list(_PUSH_FRAME_NAMES)
    else:
        raise InvalidInputError(f"features: unknown set {features!r}; choose one of {', '.join(FEATURE_SETS)}")
    names += list(_DISTANCE_NAMES) if uses_distance else []
    if features in YAW_SETS:
        names += _YAW_NAMES + (_YAW_RESOLVED_NAMES if yaw_resolved else [])
    return names


def check_yaw(features: str, object_yaw: npt.ArrayLike | None, n: int) -> np.ndarray | None:
    """Canonical object yaws (N,) [rad] for a feature set that needs them (None otherwise); NaN allowed.

    Raises:
        InvalidInputError: the feature set needs ``object_yaw`` and it is missing, or of the wrong length.
    """
    if features not in YAW_SETS:
        return None
    if object_yaw is None:
        raise InvalidInputError(f"features {features!r}: predict needs object_yaw= (the object's yaw before the "
                                "push [rad, world], NaN where unknown)")
    y = np.atleast_1d(np.asarray(object_yaw, dtype=float)).ravel()
    if y.size == 1 and n > 1:
        y = np.full(n, y[0])
    if len(y) != n:
        raise InvalidInputError(f"object_yaw: expected {n} yaws, got {len(y)}")
    if np.any(np.isinf(y)):
        raise InvalidInputError("object_yaw: contains inf; expected finite yaws [rad] (NaN where unknown)")
    return y


def push_features(features: str, start_xy: np.ndarray, theta: np.ndarray, distance: np.ndarray | None = None,
                  uses_distance: bool = False, object_yaw: np.ndarray | None = None,
                  yaw_resolved: bool = False) -> np.ndarray:
    """Design matrix (N, D) of the feature set ``features`` (see the module docstring)."""
    x0, y0 = start_xy[:, 0], start_xy[:, 1]
    t = wrap_angle(theta)
    c, s = np.cos(t), np.sin(t)
    one = np.ones_like(x0)
    if features in PUSH_FRAME_SETS:
        cols = [one, c, s, x0, y0]
    elif features in _PHI_NAMES:
        cols = [one, x0, y0, t]
        k = PHI_SETS.index(features)
        if k >= 1:
            cols += [c, s]
        if k >= 2:
            cols += [c * c, s * s]
        if k >= 3:
            cols += [x0 * c, y0 * s]
    else:
        raise InvalidInputError(f"features: unknown set {features!r}; choose one of {', '.join(FEATURE_SETS)}")
    if uses_distance:
        d = np.full_like(x0, DEFAULT_PUSH_DISTANCE) if distance is None else np.asarray(distance, dtype=float)
        cols += [d, d * c, d * s]
    if features in YAW_SETS:
        yaw = check_yaw(features, object_yaw, len(x0))
        assert yaw is not None
        phi = np.asarray(theta, dtype=float) - yaw
        known = np.isfinite(phi)
        phi = np.where(known, phi, 0.0)
        cols += [np.where(known, np.cos(2 * phi), 0.0), np.where(known, np.sin(2 * phi), 0.0)]
        if yaw_resolved:
            cols += [np.where(known, np.cos(phi), 0.0), np.where(known, np.sin(phi), 0.0)]
    return np.stack(cols, axis=1)


def targets(features: str, start_xy: np.ndarray, end_xy: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Regression targets (N, 2): the world end point for phi0..phi3, (along, side) for push-frame."""
    if features in PUSH_FRAME_SETS:
        return to_push_frame(start_xy, end_xy, theta)
    return np.asarray(end_xy, dtype=float)


def to_end(features: str, start_xy: np.ndarray, theta: np.ndarray, y: np.ndarray) -> np.ndarray:
    """End points (N, 2) [m, world] from the regression outputs ``y`` of :func:`targets`."""
    if features in PUSH_FRAME_SETS:
        return from_push_frame(start_xy, y, theta)
    return y


def fit_linear(phi: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Least-squares weights (D, K) of ``y (N, K) ~ phi (N, D) @ W`` (minimum norm if rank-deficient).

    Raises:
        TrainingError: no samples, or NaN/inf in the data.
    """
    phi = np.asarray(phi, dtype=float)
    y = np.asarray(y, dtype=float)
    if phi.ndim != 2 or len(phi) == 0:
        raise TrainingError("linear push model: no training pushes")
    if not (np.all(np.isfinite(phi)) and np.all(np.isfinite(y))):
        raise TrainingError("linear push model: NaN or inf in the training data")
    w, *_ = np.linalg.lstsq(phi, y, rcond=None)
    return np.asarray(w)


@dataclass(frozen=True)
class Categories:
    """One-hot object/surface features of a universal model (trained on several datasets).

    Columns: one per object, one per surface, and one per (object, surface) pair seen in training
    (so that a linear model gets a per-dataset offset and a tree can split on the pair directly).
    """

    objects: tuple[str, ...]
    surfaces: tuple[str, ...]
    pairs: tuple[tuple[str, str], ...]

    @classmethod
    def from_rows(cls, objects: npt.ArrayLike, surfaces: npt.ArrayLike) -> Categories:
        o, s = np.asarray(objects, dtype=str), np.asarray(surfaces, dtype=str)
        pairs = sorted({(a, b) for a, b in zip(o.tolist(), s.tolist(), strict=True)})
        return cls(tuple(sorted(set(o.tolist()))), tuple(sorted(set(s.tolist()))), tuple(pairs))

    def names(self) -> list[str]:
        return ([f"object={o}" for o in self.objects] + [f"surface={s}" for s in self.surfaces]
                + [f"{o}_{s}" for o, s in self.pairs])

    def check(self, objects: np.ndarray, surfaces: np.ndarray) -> None:
        """Raise :class:`InvalidInputError` for an object/surface pair the model was not trained on."""
        for o, s in {(a, b) for a, b in zip(objects.tolist(), surfaces.tolist(), strict=True)}:
            if (o, s) not in self.pairs:
                known = ", ".join(f"{a}/{b}" for a, b in self.pairs)
                raise InvalidInputError(f"universal push model: not trained on object {o!r} on surface {s!r}; "
                                        f"known: {known}")

    def encode(self, objects: npt.ArrayLike, surfaces: npt.ArrayLike) -> np.ndarray:
        """One-hot columns (N, C) for rows of object and surface names."""
        o, s = np.asarray(objects, dtype=str), np.asarray(surfaces, dtype=str)
        self.check(o, s)
        cols = [o == a for a in self.objects] + [s == b for b in self.surfaces]
        cols += [(o == a) & (s == b) for a, b in self.pairs]
        return np.stack(cols, axis=1).astype(float)


class PushRegressorBase:
    """Shared machinery of the trained push models: design matrix, targets, universal context.

    Subclasses set ``features``, ``uses_distance``, ``categories`` (None = one dataset), ``context``
    ((object, surface) a universal model predicts for) and implement :meth:`_raw` (and :meth:`_raw_std`).
    """

    name: str
    features: str
    uses_distance: bool
    mean_travel: float
    categories: Categories | None
    context: tuple[str, str] | None
    #: push-frame-yaw: the yaw is head/tail resolved (adds cos phi, sin phi)
    yaw_resolved: bool = False
    #: drop the constant column (the sklearn models do not need it)
    _drop_constant: bool = False

    def design(self, s: np.ndarray, t: np.ndarray, d: np.ndarray, objects: np.ndarray | None = None,
               surfaces: np.ndarray | None = None, object_yaw: npt.ArrayLike | None = None) -> np.ndarray:
        """Design matrix (N, D [+ C]) for canonical inputs; the categorical columns of a universal model
        come from ``objects``/``surfaces`` (N,) or, if None, from :attr:`context`; ``object_yaw`` (N,)
        [rad] for a feature set in :data:`YAW_SETS`."""
        yaw = check_yaw(self.features, object_yaw, len(s))
        phi = push_features(self.features, s, t, d, self.uses_distance, yaw, self.yaw_resolved)
        if self._drop_constant:
            phi = phi[:, 1:]  # every feature set starts with the constant column
        if self.categories is None:
            return phi
        if objects is None or surfaces is None:
            if self.context is None:
                known = ", ".join(f"{a}/{b}" for a, b in self.categories.pairs)
                raise InvalidInputError("universal push model: choose the object and surface first "
                                        f"(model.bind(object, surface)); known: {known}")
            objects, surfaces = np.full(len(s), self.context[0]), np.full(len(s), self.context[1])
        return np.hstack([phi, self.categories.encode(objects, surfaces)])

    def _raw(self, x: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _raw_std(self, x: np.ndarray) -> np.ndarray | None:
        return None

    def predict_rows(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike, distance: npt.ArrayLike | None = None,
                     objects: npt.ArrayLike | None = None, surfaces: npt.ArrayLike | None = None,
                     object_yaw: npt.ArrayLike | None = None) -> np.ndarray:
        """End points (N, 2) [m, world]; a universal model takes each row's object/surface names;
        ``object_yaw`` (N,) [rad, world] is required by a push-frame-yaw model."""
        s, t, d, _ = check_inputs(start_xy, theta, distance)
        o = None if objects is None else np.asarray(objects, dtype=str)
        f = None if surfaces is None else np.asarray(surfaces, dtype=str)
        return to_end(self.features, s, t, self._raw(self.design(s, t, d, o, f, object_yaw)))

    def std_rows(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike, distance: npt.ArrayLike | None = None,
                 objects: npt.ArrayLike | None = None, surfaces: npt.ArrayLike | None = None,
                 object_yaw: npt.ArrayLike | None = None) -> np.ndarray | None:
        """Predictive std (N, 2) [m, world x/y] or None (push-frame stds rotated, covariance ignored)."""
        s, t, d, _ = check_inputs(start_xy, theta, distance)
        o = None if objects is None else np.asarray(objects, dtype=str)
        f = None if surfaces is None else np.asarray(surfaces, dtype=str)
        sd = self._raw_std(self.design(s, t, d, o, f, object_yaw))
        if sd is None or self.features not in PUSH_FRAME_SETS:
            return sd
        c, sn = np.cos(t), np.sin(t)
        va, vs = sd[:, 0] ** 2, sd[:, 1] ** 2
        return np.sqrt(np.stack([c * c * va + sn * sn * vs, sn * sn * va + c * c * vs], axis=1))

    def predict(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike,
                distance: npt.ArrayLike | None = None, *, object_yaw: npt.ArrayLike | None = None) -> np.ndarray:
        single = np.asarray(start_xy).ndim == 1
        out = self.predict_rows(start_xy, theta, distance, object_yaw=object_yaw)
        return out[0] if single else out

    def predict_std(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike,
                    distance: npt.ArrayLike | None = None, *,
                    object_yaw: npt.ArrayLike | None = None) -> np.ndarray | None:
        single = np.asarray(start_xy).ndim == 1
        out = self.std_rows(start_xy, theta, distance, object_yaw=object_yaw)
        return out[0] if (single and out is not None) else out

    def bind(self, object_name: str, surface: str) -> PushRegressorBase:
        """A copy of a universal model that predicts for ``object_name`` on ``surface``."""
        import copy

        if self.categories is None:
            raise InvalidInputError(f"{getattr(self, 'name', 'model')}: not a universal model (nothing to bind)")
        self.categories.check(np.array([object_name]), np.array([surface]))
        out = copy.copy(self)
        out.context = (object_name, surface)
        return out


@dataclass
class LinearPushModel(PushRegressorBase):
    """A linear push-effect model: ``targets = design(start, theta[, d][, object, surface]) @ coef``.

    Attributes:
        features: one of :data:`FEATURE_SETS`.
        coef: weights (D, 2): columns (Xf, Yf) for phi0..phi3, (along, side) for push-frame.
        uses_distance: the design matrix has the push-length columns.
        mean_travel: mean displacement along the push of the training pushes [m] (for planners).
        categories: the one-hot columns of a universal model (None: one dataset).
        context: (object, surface) a universal model predicts for (see :meth:`bind`).
        extra: free-form metadata stored with the model (training files, seed, ...).
        resid_std: residual standard deviation (2,) of the targets [m] (None: a model saved without it);
            with ``xtx_pinv`` (D, D), the pseudo-inverse of the design's Gram matrix, it gives the ordinary
            least-squares predictive standard deviation ``resid_std * sqrt(1 + x^T xtx_pinv x)``.
    """

    features: str
    coef: np.ndarray
    uses_distance: bool = False
    mean_travel: float = DEFAULT_PUSH_DISTANCE
    categories: Categories | None = None
    context: tuple[str, str] | None = None
    extra: dict[str, object] = field(default_factory=dict)
    name: str = ""
    kind: str = "linear"
    yaw_resolved: bool = False
    resid_std: np.ndarray | None = None
    xtx_pinv: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.name = self.name or f"linear-{self.features}" + ("-universal" if self.categories else "")

    @classmethod
    def fit(cls, features: str, start_xy: npt.ArrayLike, theta: npt.ArrayLike, end_xy: npt.ArrayLike,
            distance: npt.ArrayLike | None = None, uses_distance: bool = False,
            objects: npt.ArrayLike | None = None, surfaces: npt.ArrayLike | None = None, *,
            object_yaw: npt.ArrayLike | None = None, yaw_resolved: bool = False) -> LinearPushModel:
        """Fit on training pushes: starts (N, 2), directions (N,), ends (N, 2) [m, world]; with
        ``objects``/``surfaces`` (N,) names, a universal model with one-hot columns; ``object_yaw`` (N,)
        [rad] and ``yaw_resolved`` for push-frame-yaw."""
        feature_names(features)
        s, t, d, _ = check_inputs(start_xy, theta, distance)
        e = np.atleast_2d(np.asarray(end_xy, dtype=float))[:, :2]
        if len(e) != len(s):
            raise InvalidInputError(f"end_xy: expected {len(s)} end points, got {len(e)}")
        cats = None if objects is None or surfaces is None else Categories.from_rows(objects, surfaces)
        model = cls(features, np.zeros((0, 2)), uses_distance, categories=cats,
                    yaw_resolved=bool(yaw_resolved and features in YAW_SETS))
        o = None if objects is None else np.asarray(objects, dtype=str)
        f = None if surfaces is None else np.asarray(surfaces, dtype=str)
        x, y = model.design(s, t, d, o, f, object_yaw), targets(features, s, e, t)
        model.coef = fit_linear(x, y)
        rank = int(np.linalg.matrix_rank(x)) if len(x) else 0
        if len(x) > rank:  # the unbiased residual variance needs more pushes than free weights
            model.resid_std = np.sqrt(np.sum((y - x @ model.coef) ** 2, axis=0) / (len(x) - rank))
            model.xtx_pinv = np.linalg.pinv(x.T @ x)
        model.mean_travel = float(np.mean(to_push_frame(s, e, t)[:, 0])) if len(s) else DEFAULT_PUSH_DISTANCE
        return model

    def _raw(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(x @ self.coef)

    def _raw_std(self, x: np.ndarray) -> np.ndarray | None:
        if self.resid_std is None or self.xtx_pinv is None:
            return None
        lev = np.einsum("nd,de,ne->n", x, self.xtx_pinv, x)
        return np.sqrt(1.0 + np.maximum(lev, 0.0))[:, None] * np.asarray(self.resid_std, dtype=float)[None, :]


__all__ = [
    "FEATURE_SETS",
    "Categories",
    "PushRegressorBase",
    "PHI_SETS",
    "PUSH_FRAME_SETS",
    "YAW_SETS",
    "LinearPushModel",
    "check_yaw",
    "check_inputs",
    "feature_names",
    "fit_linear",
    "from_push_frame",
    "push_features",
    "push_frame",
    "targets",
    "to_end",
    "to_push_frame",
    "wrap_angle",
]
