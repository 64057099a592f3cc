"""An analytical push model: quasi-static pushing of a sliding object on an ellipsoidal limit surface, and a
rolling sphere (pure numpy, no MuJoCo).

**Sliding objects** (Goyal, Ruina & Papadopoulos's limit surface in the ellipsoidal approximation of Lynch,
Maekawa & Tanie 1992; the sticking/sliding solution as in Hogan & Rodriguez 2016). The object rests on its
support footprint with uniform pressure; the frictional wrench it can resist lies on a limit surface that is
approximated by an ellipsoid, ``(f / f_max)^2 + (m / m_max)^2 = 1``, whose one shape parameter is
``c = m_max / f_max``: the mean distance of the footprint from the centre of mass [m] (``f_max = mu N``,
``m_max = mu N mean|r|``, so the support friction ``mu`` cancels). For a wrench ``(f, m)`` on the surface the
object's twist is along its normal: ``v ∝ f``, ``omega ∝ m / c^2``. A pusher at the contact point ``r`` (from
the centre of mass) with contact normal ``n`` (into the object) and pusher-object friction ``mu_p`` moves
with velocity ``v_p``:

* **sticking** (the contact point moves with the pusher) when the force this needs lies inside the friction
  cone: ``v = ((c^2 + rx^2) vpx + rx ry vpy, rx ry vpx + (c^2 + ry^2) vpy) / (c^2 + rx^2 + ry^2)``,
  ``omega = (rx vy - ry vx) / c^2``;
* **sliding** otherwise: the force lies on the cone's edge nearer to it, and the twist is scaled so that the
  contact keeps up with the pusher along the normal.

The pusher is a flat face of half-width ``half_width`` across the push (the tool's finger pads), moving
straight along the push; the object is a convex outline (polygon) in its own frame. Where several outline
points touch the face at once (an edge flush against it), the contact is the point of that span nearest the
centre of mass. A push is integrated in steps of the pusher's travel [m]; after each step the object is moved
out of the face along the push if the rotation left it overlapping.

**Rolling objects** (a sphere, rolling friction ``mu_r`` [m], MuJoCo's rolling-friction law: a torque
``mu_r N`` resists rolling): a flat face pushes a sphere along the face's normal, so the ball goes straight
along the push. It leaves the pusher where the pusher starts to slow down (the middle of the push line, whose
speed follows a minimum-jerk profile peaking at ``speed``), or at contact if that comes later, and then rolls
to rest with the deceleration ``mu_r g / (R (1 + 2/5))`` of a rolling solid sphere. It ends no nearer than
the pusher's own end.

Frames: the push frame has ``+x`` along the push and ``+y`` to its left, origin at the object's start centre
(the point the push line passes through); the object frame has its outline's long axis on ``+x``. Positions
[m], angles [rad], world inputs as in :mod:`lfd.learn.push_effect`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError
from lfd.learn.push_regression import check_inputs, from_push_frame

#: gravity [m/s^2]
GRAVITY = 9.81
#: minimum-jerk profile: peak speed = MIN_JERK_PEAK * length / duration
_MIN_JERK_PEAK = 1.875


def _rot(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s], [s, c]])


def box_outline(half_x: float, half_y: float) -> np.ndarray:
    """The outline (4, 2) [m, object frame] of a box footprint, counter-clockwise."""
    return np.array([[half_x, half_y], [-half_x, half_y], [-half_x, -half_y], [half_x, -half_y]], dtype=float)


def ellipse_outline(semi_x: float, semi_y: float, n: int = 48) -> np.ndarray:
    """A polygon (n, 2) [m, object frame] through ``n`` points of an ellipse, counter-clockwise."""
    a = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.stack([semi_x * np.cos(a), semi_y * np.sin(a)], axis=1)


def limit_surface_c(outline: npt.ArrayLike, grid: int = 81) -> float:
    """``c = m_max / f_max`` [m] of uniform pressure over the convex ``outline`` (K, 2) [m, centre of mass at
    the origin]: the mean distance of the footprint from the origin, on a ``grid`` x ``grid`` raster.

    Raises:
        InvalidInputError: not a convex counter-clockwise polygon of at least 3 points, or too small a grid.
    """
    p = _check_outline(outline)
    if grid < 5:
        raise InvalidInputError(f"grid: expected >= 5 cells per side, got {grid}")
    lo, hi = p.min(axis=0), p.max(axis=0)
    xs = np.linspace(lo[0], hi[0], grid)
    ys = np.linspace(lo[1], hi[1], grid)
    xx, yy = np.meshgrid(xs, ys)
    q = np.stack([xx.ravel(), yy.ravel()], axis=1)
    inside = np.ones(len(q), dtype=bool)
    for i in range(len(p)):
        a, b = p[i], p[(i + 1) % len(p)]
        inside &= (b[0] - a[0]) * (q[:, 1] - a[1]) - (b[1] - a[1]) * (q[:, 0] - a[0]) >= -1e-12
    return float(np.mean(np.linalg.norm(q[inside], axis=1)))


def _check_outline(outline: npt.ArrayLike) -> np.ndarray:
    p = np.asarray(outline, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 3 or not np.all(np.isfinite(p)):
        raise InvalidInputError(f"outline: expected a finite (K >= 3, 2) polygon [m], got shape {p.shape}")
    d = np.roll(p, -1, axis=0) - p
    cross = d[:, 0] * np.roll(d, -1, axis=0)[:, 1] - d[:, 1] * np.roll(d, -1, axis=0)[:, 0]
    if np.any(cross < -1e-12):
        raise InvalidInputError("outline: expected a convex polygon listed counter-clockwise")
    return p


@dataclass(frozen=True)
class PushedBody:
    """The planar facts of a pushed object.

    Attributes:
        name: label.
        outline: (K, 2) convex outline the pusher meets [m, object frame, centre of mass at the origin],
            counter-clockwise.
        c: limit-surface parameter ``m_max / f_max`` [m] of its support footprint (:func:`limit_surface_c`).
        rolls: a sphere that rolls (the outline is then its horizontal section, a circle of ``radius``).
        radius: the sphere's radius [m] (rolling bodies).
        rolling_friction: MuJoCo rolling-friction coefficient with the surface [m] (rolling bodies).
        symmetric_yaw: the outline looks the same turned by pi (its yaw is needed only modulo pi).
    """

    name: str
    outline: np.ndarray
    c: float
    rolls: bool = False
    radius: float = 0.0
    rolling_friction: float = 0.0
    symmetric_yaw: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "outline", _check_outline(self.outline))
        if not (np.isfinite(self.c) and self.c > 0):
            raise InvalidInputError(f"c: expected a limit-surface parameter > 0 [m], got {self.c}")
        if self.rolls and not (self.radius > 0 and self.rolling_friction > 0):
            raise InvalidInputError(f"a rolling body needs radius > 0 and rolling_friction > 0 [m], got "
                                    f"{self.radius}, {self.rolling_friction}")

    @property
    def rolling_deceleration(self) -> float:
        """Deceleration [m/s^2] of the rolling sphere: ``mu_r g / (R (1 + 2/5))``."""
        return self.rolling_friction * GRAVITY / (self.radius * 1.4) if self.rolls else float("nan")


@dataclass(frozen=True)
class Pusher:
    """The pushing tool as the model sees it.

    Attributes:
        half_width: half the width of its flat face across the push [m].
        lead: how far the face is ahead of the commanded tool point along the push [m].
        friction: pusher-object friction coefficient.
        approach: the tool point starts this far behind the object's centre [m].
        speed: peak speed of the push line [m/s] (minimum-jerk profile; only rolling bodies use it).
    """

    half_width: float = 0.011
    lead: float = 0.0127
    friction: float = 0.8
    approach: float = 0.10
    speed: float = 0.25

    def __post_init__(self) -> None:
        for name in ("half_width", "friction", "approach", "speed"):
            v = float(getattr(self, name))
            if not (np.isfinite(v) and v >= 0):
                raise InvalidInputError(f"{name}: expected a finite value >= 0, got {v}")
        if not np.isfinite(self.lead):
            raise InvalidInputError(f"lead: expected a finite length [m], got {self.lead}")


@dataclass(frozen=True)
class PushOutcome:
    """One simulated push in the push frame: the centre's displacement ``along`` and ``side`` [m] and the
    object's rotation ``turn`` [rad, counter-clockwise]; ``contact`` whether the pusher reached it;
    ``slid`` the fraction of contact steps in which the contact slid."""

    along: float
    side: float
    turn: float
    contact: bool
    slid: float


def quasi_static_twist(r: npt.ArrayLike, n: npt.ArrayLike, mu: float, c: float,
                       v_pusher: npt.ArrayLike = (1.0, 0.0)) -> tuple[np.ndarray, float, bool]:
    """The object's twist for a pusher velocity ``v_pusher`` (2,) at contact ``r`` (2,) [m, from the centre of
    mass] with the unit normal ``n`` (2,) into the object, pusher friction ``mu`` and limit-surface
    parameter ``c`` [m]: (velocity (2,), angular velocity [rad per unit of v], sticking).

    Returns zero motion when the pusher moves away from the contact (``v_pusher . n <= 0``).
    """
    rx, ry = (float(v) for v in np.asarray(r, dtype=float))
    nv = np.asarray(n, dtype=float)
    vp = np.asarray(v_pusher, dtype=float)
    if float(vp @ nv) <= 0.0:
        return np.zeros(2), 0.0, True
    c2 = c * c
    den = c2 + rx * rx + ry * ry
    v = np.array([(c2 + rx * rx) * vp[0] + rx * ry * vp[1], rx * ry * vp[0] + (c2 + ry * ry) * vp[1]]) / den
    w = (rx * v[1] - ry * v[0]) / c2
    half = np.arctan(mu)
    ang = np.arctan2(nv[0] * v[1] - nv[1] * v[0], float(nv @ v))
    if abs(ang) <= half + 1e-12:
        return v, float(w), True
    f = _rot(np.sign(ang) * half) @ nv
    we = (rx * f[1] - ry * f[0]) / c2
    vc = np.array([f[0] - we * ry, f[1] + we * rx])  # the contact point's velocity on the object
    k = float(vp @ nv) / float(vc @ nv)
    return k * f, float(k * we), False


def back_contact(verts: np.ndarray, centre: np.ndarray, half_width: float, tol: float = 2e-4
                 ) -> tuple[float, np.ndarray, np.ndarray] | None:
    """Where a flat face across the push (``|y| <= half_width``, normal ``+x``) moving along ``+x`` meets the
    outline ``verts`` (K, 2) [m, push frame, counter-clockwise]: (x of first touch, contact point (2,),
    normal into the object (2,)), or None if the outline does not cross the face's strip.

    Candidates are the outline's vertices inside the strip (normal ``+x``, the face's) and the crossings of
    its edges with the strip's sides (the face's corner on an edge: the edge's inward normal). Candidates
    within ``tol`` [m] of the first touch form a flush contact: the point of their span nearest to
    ``centre`` (2,) laterally, normal ``+x``.
    """
    xs: list[float] = []
    ys: list[float] = []
    normals: list[np.ndarray] = []
    inside = np.abs(verts[:, 1]) <= half_width
    for v in verts[inside]:
        xs.append(float(v[0]))
        ys.append(float(v[1]))
        normals.append(np.array([1.0, 0.0]))
    nxt = np.roll(verts, -1, axis=0)
    for side in (-half_width, half_width):
        a, b = verts[:, 1] - side, nxt[:, 1] - side
        for i in np.flatnonzero(a * b < 0):
            t = a[i] / (a[i] - b[i])
            p = verts[i] + t * (nxt[i] - verts[i])
            d = nxt[i] - verts[i]
            inward = np.array([-d[1], d[0]]) / np.linalg.norm(d)
            if inward[0] <= 0:  # a front edge: the face meets the back ones first
                continue
            xs.append(float(p[0]))
            ys.append(side)
            normals.append(inward)
    if not xs:
        return None
    x = np.asarray(xs)
    k = int(np.argmin(x))
    near = x <= x[k] + tol
    if np.count_nonzero(near) > 1:
        y = np.asarray(ys)[near]
        yc = float(np.clip(centre[1], y.min(), y.max()))
        return float(x[k]), np.array([x[k], yc]), np.array([1.0, 0.0])
    return float(x[k]), np.array([x[k], ys[k]]), normals[k]


def simulate_push(body: PushedBody, pusher: Pusher, yaw: float, distance: float, *, step: float = 5e-4,
                  offset: float = 0.0) -> PushOutcome:
    """Push ``body`` whose outline's +x axis is at ``yaw`` [rad] from the push direction, its centre
    ``offset`` [m] to the left of the push line, with the tool point moving from ``pusher.approach`` behind
    the line's origin to ``distance`` [m] past it (the commanded push). Quasi-static, integrated in ``step``
    [m] of pusher travel (or the rolling sphere's closed form)."""
    if not (np.isfinite(yaw) and np.isfinite(distance) and np.isfinite(offset)):
        raise InvalidInputError(f"yaw, distance, offset: expected finite values, got {yaw}, {distance}, {offset}")
    if not step > 0:
        raise InvalidInputError(f"step: expected > 0 [m], got {step}")
    s0, s1 = -pusher.approach + pusher.lead, distance + pusher.lead
    if body.rolls:
        return _roll(body, pusher, distance, offset)
    centre = np.array([0.0, offset])
    psi = float(yaw)
    moved = False
    slid = 0
    steps = 0
    s = s0
    while s < s1 - 1e-12:
        s = min(s + step, s1)
        verts = centre + body.outline @ _rot(psi).T
        hit = back_contact(verts, centre, pusher.half_width)
        if hit is None or hit[0] >= s:
            continue
        x, point, normal = hit
        v, w, stick = quasi_static_twist(point - centre, normal, pusher.friction, body.c)
        pen = s - x
        centre = centre + v * pen
        psi += w * pen
        moved = True
        steps += 1
        slid += 0 if stick else 1
        again = back_contact(centre + body.outline @ _rot(psi).T, centre, pusher.half_width)
        if again is not None and again[0] < s:
            centre = centre + np.array([s - again[0], 0.0])
    return PushOutcome(float(centre[0]), float(centre[1] - offset), float(psi - yaw), moved,
                       slid / steps if steps else 0.0)


def _roll(body: PushedBody, pusher: Pusher, distance: float, offset: float) -> PushOutcome:
    """The rolling sphere (module docstring): straight along the push while the face meets it."""
    if abs(offset) > pusher.half_width + body.radius:
        return PushOutcome(0.0, 0.0, 0.0, False, 0.0)
    # the face's corner meets the sphere off the strip: contact normal through the centre
    dy = max(abs(offset) - pusher.half_width, 0.0)
    reach = np.sqrt(max(body.radius ** 2 - dy ** 2, 0.0))
    touch = -reach - pusher.lead  # the tool point at contact (sphere centre at 0)
    length = pusher.approach + distance
    end_tool = distance
    if touch >= end_tool:
        return PushOutcome(0.0, 0.0, 0.0, False, 0.0)
    mid = -pusher.approach + 0.5 * length
    release = max(touch, mid)
    tau = _min_jerk_time((release + pusher.approach) / length)
    v = pusher.speed / _MIN_JERK_PEAK * (30 * tau ** 2 - 60 * tau ** 3 + 30 * tau ** 4)
    coast = v * v / (2.0 * body.rolling_deceleration)
    travel = max(release - touch + coast, end_tool - touch)
    # off the strip the face's corner pushes along the normal through the centre, away from the push line
    direction = np.array([reach, np.sign(offset) * dy]) / body.radius if dy > 0 else np.array([1.0, 0.0])
    return PushOutcome(float(travel * direction[0]), float(travel * direction[1]), 0.0, True, 0.0)


def _min_jerk_time(fraction: float) -> float:
    """Normalised time tau in [0, 1] at which a minimum-jerk profile has covered ``fraction`` of its path."""
    f = float(np.clip(fraction, 0.0, 1.0))
    lo, hi = 0.0, 1.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if 10 * mid ** 3 - 15 * mid ** 4 + 6 * mid ** 5 < f:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@dataclass
class LimitSurfacePushModel:
    """The analytical push model as a :class:`~lfd.learn.push_effect.PushEffectModel`: ``predict(start,
    theta, distance, object_yaw=)`` gives each push's end from :func:`simulate_push`, the push passing
    through the vision start. The outcome depends only on the yaw relative to the push and the push length,
    so it is tabulated once per push length at ``yaw_samples`` yaws over the outline's symmetry (pi or 2 pi)
    and read at the nearest one. An unknown yaw (NaN, or no ``object_yaw``) takes the mean over the table.
    ``along_offset`` [m] is added to the travel along the push (0: the pure physics; :meth:`calibrated`
    measures it on training pushes)."""

    body: PushedBody
    pusher: Pusher = field(default_factory=Pusher)
    step: float = 1e-3
    yaw_samples: int = 120
    along_offset: float = 0.0
    name: str = "limit-surface"
    uses_distance: bool = True
    _tables: dict[float, np.ndarray] = field(default_factory=dict, repr=False)

    @property
    def yaw_span(self) -> float:
        """The yaw period of the outline [rad]: pi for a symmetric one, else 2 pi."""
        return np.pi if self.body.symmetric_yaw else 2 * np.pi

    def table(self, distance: float) -> np.ndarray:
        """(yaw_samples, 2) push-frame displacements (along, side) [m] of a ``distance`` [m] push at the yaws
        ``k * yaw_span / yaw_samples`` relative to the push (one row for a rolling body)."""
        key = round(float(distance), 6)
        if key not in self._tables:
            yaws = [0.0] if self.body.rolls else list(np.arange(self.yaw_samples) * self.yaw_span / self.yaw_samples)
            res = [simulate_push(self.body, self.pusher, y, key, step=self.step) for y in yaws]
            self._tables[key] = np.array([[o.along, o.side] for o in res])
        return self._tables[key]

    def displacement(self, theta: npt.ArrayLike, distance: npt.ArrayLike,
                     object_yaw: npt.ArrayLike | None = None) -> np.ndarray:
        """Push-frame displacements (N, 2) = (along, side) [m] for directions (N,) [rad, world], push lengths
        (N,) [m] and object yaws (N,) [rad, world; NaN = unknown]."""
        t = np.atleast_1d(np.asarray(theta, dtype=float))
        d = np.broadcast_to(np.asarray(distance, dtype=float), t.shape)
        yaw = np.full(len(t), np.nan) if object_yaw is None else np.broadcast_to(
            np.asarray(object_yaw, dtype=float), t.shape)
        out = np.zeros((len(t), 2))
        for i in range(len(t)):
            tab = self.table(float(d[i]))
            if len(tab) == 1 or not np.isfinite(yaw[i]):
                out[i] = tab.mean(axis=0)
            else:
                k = int(np.round(((yaw[i] - t[i]) % self.yaw_span) / self.yaw_span * len(tab))) % len(tab)
                out[i] = tab[k]
        out[:, 0] += self.along_offset
        return out

    def predict(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike, distance: npt.ArrayLike | None = None,
                object_yaw: npt.ArrayLike | None = None) -> np.ndarray:
        s, t, d, single = check_inputs(start_xy, theta, distance)
        out = from_push_frame(s, self.displacement(t, d, object_yaw), t)
        return out[0] if single else out

    def predict_std(self, start_xy: npt.ArrayLike, theta: npt.ArrayLike,
                    distance: npt.ArrayLike | None = None) -> np.ndarray | None:
        return None

    def calibrated(self, theta: npt.ArrayLike, distance: npt.ArrayLike, along: npt.ArrayLike,
                   object_yaw: npt.ArrayLike | None = None) -> LimitSurfacePushModel:
        """A copy whose ``along_offset`` is the mean of ``along`` (N,) [m] (measured travel along the push of
        training pushes) minus this physics' prediction for them: the one number the data sets."""
        pred = self.displacement(theta, distance, object_yaw)[:, 0] - self.along_offset
        a = np.asarray(along, dtype=float)
        if a.shape != pred.shape or not np.all(np.isfinite(a)):
            raise InvalidInputError(f"along: expected {len(pred)} finite travels [m], got shape {a.shape}")
        return LimitSurfacePushModel(self.body, self.pusher, self.step, self.yaw_samples,
                                     float(np.mean(a - pred)), f"{self.name}+offset", self.uses_distance,
                                     self._tables)


__all__ = [
    "GRAVITY",
    "LimitSurfacePushModel",
    "PushOutcome",
    "PushedBody",
    "Pusher",
    "back_contact",
    "box_outline",
    "ellipse_outline",
    "limit_surface_c",
    "quasi_static_twist",
    "simulate_push",
]
