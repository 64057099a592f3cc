"""Fixed boxes on the push table (the minigolf obstacles): seeded layouts and their MJCF geoms.

World frame as in :mod:`lfd.sim.ur10_scene`. An obstacle is an upright box resting on the table with a random
yaw; its half sides are drawn from :data:`HALF_SIDE_RANGE` and its height from :data:`HEIGHT_RANGE`, its
centre uniformly over the pushable region (:data:`CENTRE_RADIUS` of the table centre, clear of the arm's
axis), each at least :data:`MIN_GAP` from the others. The boxes are added to the cell through ``MjSpec``
only when asked for (:func:`lfd.sim.ur10_scene.load_push_cell`), so the study's scene without them is
unchanged. Their colour (a neutral grey, :data:`OBSTACLE_RGBA`) passes none of the objects' colour filters.

A layout must leave the object room (:func:`layout_room_reason`): the object's start and goal (when known)
at least ``object radius + clearance`` from every box and joined by free table (a flood fill on a 1 cm
grid); otherwise the next draw from the same seed replaces it and the redraw is logged
(:attr:`ObstacleLayout.redraws`, and the ``lfd.sim.obstacles`` logger).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError
from lfd.plan.obstacle_clearance import Footprint, footprint_distance

LOG = logging.getLogger(__name__)

#: half side lengths of an obstacle [m] (so sides of 6 to 14 cm)
HALF_SIDE_RANGE = (0.03, 0.07)
#: obstacle heights [m] (below the vision's 10 cm pass-through, above every push's tool height)
HEIGHT_RANGE = (0.04, 0.08)
#: obstacle centres lie within this of the table centre [m]
CENTRE_RADIUS = 0.5
#: and at least this far from the arm's vertical axis [m]
MIN_ARM_CENTRE = 0.32
#: smallest gap between two obstacles' footprints [m] (room for the smallest object between them)
MIN_GAP = 0.10
#: most obstacles one layout can hold
MAX_OBSTACLES = 6
OBSTACLE_RGBA = (0.55, 0.55, 0.55, 1.0)
#: friction of the obstacles (sliding, torsional, rolling): the wood surface's
OBSTACLE_FRICTION = (0.4, 0.005, 0.001)
#: grid step of the room check's flood fill [m]
ROOM_GRID_M = 0.01
#: layouts drawn at most before the seed is given up
MAX_DRAWS = 200


@dataclass(frozen=True)
class ObstacleBox:
    """One fixed box: ``name`` (its geom's), centre (x, y) [m, world], half sides (2,) [m], height [m], yaw [rad]."""

    name: str
    centre: tuple[float, float]
    half: tuple[float, float]
    height: float
    yaw: float

    def footprint(self) -> Footprint:
        """Its true footprint on the table (for scoring and tests; never for a decision)."""
        return Footprint(self.centre, self.half, self.yaw, self.height)

    def as_dict(self) -> dict[str, object]:
        return {"name": self.name, "centre": list(self.centre), "half": list(self.half), "height": self.height,
                "yaw": self.yaw}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ObstacleBox:
        """The box of :meth:`as_dict` (as stored in a dataset's ``obstacle_layout``)."""
        c, h = d["centre"], d["half"]
        return cls(str(d["name"]), (float(c[0]), float(c[1])), (float(h[0]), float(h[1])), float(d["height"]),
                   float(d["yaw"]))


@dataclass(frozen=True)
class ObstacleLayout:
    """A seeded layout: the boxes, and why earlier draws from the seed were refused (one line each)."""

    boxes: tuple[ObstacleBox, ...]
    seed: int
    redraws: tuple[str, ...] = field(default_factory=tuple)

    def footprints(self) -> tuple[Footprint, ...]:
        return tuple(b.footprint() for b in self.boxes)

    def as_dict(self) -> dict[str, object]:
        return {"seed": self.seed, "boxes": [b.as_dict() for b in self.boxes], "redraws": list(self.redraws)}

    @classmethod
    def from_dict(cls, d: dict[str, Any] | str) -> ObstacleLayout:
        """The layout of :meth:`as_dict` (or its JSON text, as a dataset stores it).

        Raises:
            InvalidInputError: not such a layout."""
        import json

        try:
            raw = json.loads(d) if isinstance(d, str) else d
            return cls(tuple(ObstacleBox.from_dict(b) for b in raw["boxes"]), int(raw["seed"]),
                       tuple(str(r) for r in raw.get("redraws", [])))
        except (ValueError, KeyError, TypeError, IndexError) as exc:
            raise InvalidInputError(f"not an obstacle layout ({exc}); expected the JSON of "
                                    "ObstacleLayout.as_dict()") from None


def draw_boxes(rng: np.random.Generator, n: int,
               through: tuple[npt.ArrayLike, npt.ArrayLike] | None = None) -> tuple[ObstacleBox, ...]:
    """``n`` boxes with centres over the obstacle region, none nearer than :data:`MIN_GAP` to another.
    ``through``: (a, b) (2,) each [m, world]: the first box's centre lies on the segment a-b (40 to 60 % of
    the way), so that the straight line from a to b crosses it."""
    from lfd.sim.ur10_scene import ARM_AXIS_XY

    boxes: list[ObstacleBox] = []
    for _ in range(10_000):
        if len(boxes) == n:
            break
        r = CENTRE_RADIUS * np.sqrt(rng.uniform())
        a = rng.uniform(-np.pi, np.pi)
        xy = np.array([r * np.cos(a), r * np.sin(a)])
        if through is not None and not boxes:
            pa, pb = (np.asarray(v, dtype=float).reshape(2) for v in through)
            xy = pa + rng.uniform(0.4, 0.6) * (pb - pa)
        half = rng.uniform(*HALF_SIDE_RANGE, size=2)
        height = float(rng.uniform(*HEIGHT_RANGE))
        yaw = float(rng.uniform(0.0, np.pi / 2))
        if np.linalg.norm(xy - ARM_AXIS_XY) < MIN_ARM_CENTRE:
            continue
        box = ObstacleBox(f"obstacle_{len(boxes)}", (float(xy[0]), float(xy[1])), (float(half[0]), float(half[1])),
                          height, yaw)
        if boxes and _gap(box, boxes) < MIN_GAP:
            continue
        boxes.append(box)
    if len(boxes) < n:
        on = "" if through is None else ", the first on the line between the start and the goal"
        raise InvalidInputError(f"cannot place {n} obstacles at least {MIN_GAP} m apart with centres at least "
                                f"{MIN_ARM_CENTRE} m from the arm's axis{on}; expected at most {MAX_OBSTACLES} "
                                "obstacles and a line that keeps off the arm")
    return tuple(boxes)


def _gap(box: ObstacleBox, others: Sequence[ObstacleBox]) -> float:
    """Smallest distance [m] between ``box``'s footprint and the others' (corner-to-footprint both ways)."""
    fb = [o.footprint() for o in others]
    d1 = float(footprint_distance(box.footprint().corners(), fb).min())
    d2 = min(float(footprint_distance(f.corners(), [box.footprint()]).min()) for f in fb)
    return min(d1, d2)


def layout_room_reason(boxes: Sequence[ObstacleBox], object_radius: float, points: Sequence[npt.ArrayLike] = (),
                       *, clearance: float = 0.02) -> str:
    """Why ``boxes`` leave the object no room (``""`` if they do): one of ``points`` (its start, its goal;
    (2,) [m, world]) nearer than ``object_radius + clearance`` [m] to a box, or not joined to the others by
    table where the object's centre keeps that band from every box and stays in the pushable region."""
    from lfd.sim.ur10_scene import ARM_AXIS_XY, MIN_ARM_DISTANCE, PUSHABLE_RADIUS, TABLE_CENTRE

    fps = [b.footprint() for b in boxes]
    band = object_radius + clearance
    pts = [np.asarray(p, dtype=float).reshape(2) for p in points]
    for p in pts:
        d = float(footprint_distance(p[None], fps)[0])
        if d < band:
            return f"({p[0]:.3f}, {p[1]:.3f}) is {d * 100:.1f} cm from an obstacle (needs {band * 100:.1f} cm)"
    if len(pts) < 2:
        return ""
    from scipy.ndimage import label

    g = np.arange(-0.6, 0.6 + 1e-9, ROOM_GRID_M)
    xx, yy = np.meshgrid(g, g, indexing="ij")
    grid = np.column_stack([xx.ravel(), yy.ravel()])
    free = footprint_distance(grid, fps) >= band
    free &= (np.linalg.norm(grid - TABLE_CENTRE, axis=1) <= PUSHABLE_RADIUS) & \
        (np.linalg.norm(grid - ARM_AXIS_XY, axis=1) >= MIN_ARM_DISTANCE)
    labels, _ = label(free.reshape(xx.shape))

    def label_of(p: np.ndarray) -> int:
        i, j = (int(round((v + 0.6) / ROOM_GRID_M)) for v in p)
        return int(labels[min(max(i, 0), len(g) - 1), min(max(j, 0), len(g) - 1)])

    first = label_of(pts[0])
    for p in pts[1:]:
        if first == 0 or label_of(p) != first:
            return f"no free table joins ({pts[0][0]:.3f}, {pts[0][1]:.3f}) and ({p[0]:.3f}, {p[1]:.3f})"
    return ""


def draw_layout(seed: int, n: int, object_radius: float, points: Sequence[npt.ArrayLike] = (), *,
                clearance: float = 0.02, crossing: bool = False) -> ObstacleLayout:
    """The layout of ``n`` boxes for ``seed``: the first draw that leaves the object room
    (:func:`layout_room_reason` with ``points``); every refused draw is logged and kept in ``redraws``.
    ``crossing``: the first box sits on the straight line between the first two ``points`` (see
    :func:`draw_boxes`)."""
    if not 0 <= n <= MAX_OBSTACLES:
        raise InvalidInputError(f"obstacles: expected an integer 0 to {MAX_OBSTACLES}, got {n}")
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(24,)))
    redraws: list[str] = []
    for k in range(MAX_DRAWS):
        boxes = draw_boxes(rng, n, (points[0], points[1]) if crossing and len(points) >= 2 else None)
        why = layout_room_reason(boxes, object_radius, points, clearance=clearance)
        if not why:
            return ObstacleLayout(boxes, seed, tuple(redraws))
        redraws.append(f"draw {k}: {why}")
        LOG.info("obstacle layout of seed %d redrawn: %s", seed, why)
    raise InvalidInputError(f"no layout of {n} obstacles from seed {seed} leaves the object room in {MAX_DRAWS} "
                            f"draws (last: {redraws[-1]}); try fewer obstacles or another seed")


def add_obstacle_geoms(spec: object, boxes: Sequence[ObstacleBox]) -> None:
    """Add ``boxes`` to an ``mujoco.MjSpec``'s world body as fixed box geoms resting on the table."""
    import mujoco

    for b in boxes:
        spec.worldbody.add_geom(  # type: ignore[attr-defined]
            name=b.name, type=mujoco.mjtGeom.mjGEOM_BOX, size=[b.half[0], b.half[1], b.height / 2],
            pos=[b.centre[0], b.centre[1], b.height / 2], quat=[np.cos(b.yaw / 2), 0.0, 0.0, np.sin(b.yaw / 2)],
            rgba=list(OBSTACLE_RGBA), friction=list(OBSTACLE_FRICTION))


def obstacle_contacts(cell: object, boxes: Sequence[ObstacleBox], bodies: Sequence[str]) -> int:
    """Active contacts between the boxes and the geoms of ``bodies`` (and their subtrees): ground truth,
    for scoring only (call inside ``cell.scoring()``)."""
    if not boxes:
        return 0
    ob = {cell.geom_id(b.name) for b in boxes}  # type: ignore[attr-defined]
    other = cell.body_geoms(list(bodies))  # type: ignore[attr-defined]
    return len(cell.contacts_between(ob, other))  # type: ignore[attr-defined]


def obstacle_gap(cell: object, boxes: Sequence[ObstacleBox], body: str, distmax: float = 0.05) -> float:
    """The smallest distance [m] between the geoms of ``body`` and the boxes (``distmax`` if farther or no
    boxes; 0 when touching): ground truth, for scoring only (call inside ``cell.scoring()``)."""
    import mujoco

    if not boxes:
        return float(distmax)
    m, d = cell.model, cell.data  # type: ignore[attr-defined]
    mine = sorted(cell.body_geoms([body]))  # type: ignore[attr-defined]
    best = float(distmax)
    for b in boxes:
        g = cell.geom_id(b.name)  # type: ignore[attr-defined]
        for k in mine:
            best = min(best, float(mujoco.mj_geomDistance(m, d, k, g, distmax, None)))
    return max(best, 0.0)


__all__ = [
    "CENTRE_RADIUS",
    "HALF_SIDE_RANGE",
    "HEIGHT_RANGE",
    "MAX_OBSTACLES",
    "MIN_GAP",
    "OBSTACLE_RGBA",
    "ObstacleBox",
    "ObstacleLayout",
    "add_obstacle_geoms",
    "draw_boxes",
    "draw_layout",
    "layout_room_reason",
    "obstacle_contacts",
    "obstacle_gap",
]
