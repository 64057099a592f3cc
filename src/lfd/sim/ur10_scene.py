"""The UR-10 push cell's objects, table surfaces and pushable region (the study's chapter 3).

World frame: origin at the centre of the table top, z up, table top at z = 0. The table is
2 m x 2 m with 5 cm walls on its edge (inner faces at +-0.98 m). The arm hangs above
``(0, 0.06)``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError
from lfd.sim.cell import Cell
from lfd.sim.transforms import quat_to_matrix
from lfd.validation import check_choice

# ---------------------------------------------------------------- colour filters and objects


@dataclass(frozen=True)
class RGBFilter:
    """The study's per-object colour pass-through: strict bounds on 0-255 channels (None = no bound)."""

    r_min: int | None = None
    r_max: int | None = None
    g_min: int | None = None
    g_max: int | None = None
    b_min: int | None = None
    b_max: int | None = None

    def mask(self, rgb: npt.ArrayLike) -> np.ndarray:
        """Boolean mask (...,) of the pixels/points whose RGB (..., 3) passes the filter."""
        c = np.asarray(rgb)
        if c.shape[-1] != 3:
            raise InvalidInputError(f"rgb: expected shape (..., 3), got {c.shape}")
        c = c.astype(np.int32)
        ok = np.ones(c.shape[:-1], dtype=bool)
        for ch, lo, hi in ((0, self.r_min, self.r_max), (1, self.g_min, self.g_max), (2, self.b_min, self.b_max)):
            if lo is not None:
                ok &= c[..., ch] > lo
            if hi is not None:
                ok &= c[..., ch] < hi
        return ok


@dataclass(frozen=True)
class PushObject:
    """One of the study's objects in the cell.

    Attributes:
        name: body name (free joint) in the MJCF.
        rgb_filter: the study's colour filter for it.
        radius: horizontal radius of its footprint [m] (half the longest side for the brick).
        height: total height [m].
        rest_z: z of the body origin when resting upright on the table [m] (includes penetration).
        push_z: good tool (``ur10_tcp``) height for the study's 45 deg push [m]: the finger pads hit
            the object below its centre of mass, the tips stay > 1 cm above the table.
        vision_top: the top of the vision's pass-through box above the table [m] (0.10 for the study's
            objects; above the top of a taller one, or its centre and its toppling are misjudged).
    """

    name: str
    rgb_filter: RGBFilter
    radius: float
    height: float
    rest_z: float
    push_z: float
    vision_top: float = 0.10


#: The objects and their RGB filters: the study's three (Figure 9 of the study) and two new ones.
OBJECTS: dict[str, PushObject] = {
    "ball": PushObject("ball", RGBFilter(r_min=60, g_max=75, b_max=20), radius=0.035, height=0.07,
                       rest_z=0.034831, push_z=0.03),
    "duck": PushObject("duck", RGBFilter(r_max=75, g_max=75, b_min=75), radius=0.057, height=0.102,
                       rest_z=-0.000007, push_z=0.03),
    "brick": PushObject("brick", RGBFilter(r_min=100, g_min=100, b_max=75), radius=0.045, height=0.056,
                        rest_z=-0.000108, push_z=0.025),
    # not in the study (pushing objects no model has seen): a tall can that can topple, a low grippy slab
    "can": PushObject("can", RGBFilter(r_max=80, g_min=90, b_max=100), radius=0.03, height=0.14,
                      rest_z=-0.000073, push_z=0.03, vision_top=0.16),
    "slab": PushObject("slab", RGBFilter(r_max=60, g_min=90, b_min=120), radius=0.07, height=0.04,
                       rest_z=-0.000108, push_z=0.022),
}
#: The study's objects (the others are new to it).
STUDY_OBJECTS = ("ball", "duck", "brick")


def get_object(name: str) -> PushObject:
    """Catalogue entry of an object; raises :class:`InvalidInputError` listing the valid names."""
    return OBJECTS[check_choice(name, sorted(OBJECTS), "object")]


# ---------------------------------------------------------------- table surfaces


@dataclass(frozen=True)
class Surface:
    """Contact and look of a table half: MuJoCo friction (sliding, torsional, rolling) and RGBA.

    MuJoCo uses the element-wise maximum of the two geoms' friction, so the objects carry lower
    values than both surfaces: the surface decides. The rolling term stops the ball (condim 6).
    """

    name: str
    friction: tuple[float, float, float]
    rgba: tuple[float, float, float, float]


SURFACES: dict[str, Surface] = {
    "wood": Surface("wood", (0.4, 0.005, 0.001), (0.72, 0.58, 0.45, 1.0)),
    "rubber": Surface("rubber", (1.0, 0.01, 0.004), (0.17, 0.17, 0.17, 1.0)),
}

TABLE_HALVES = ("table_half_a", "table_half_b")


def _surface(name: str) -> Surface:
    return SURFACES[check_choice(name, sorted(SURFACES), "surface")]


def set_table_halves(cell: Cell, half_a: str, half_b: str) -> None:
    """Set each table half (``table_half_a`` at x < 0, ``table_half_b`` at x > 0) to a surface."""
    for geom, surf in zip(TABLE_HALVES, (_surface(half_a), _surface(half_b)), strict=True):
        g = cell.geom_id(geom)
        cell.model.geom_friction[g] = surf.friction
        cell.model.geom_rgba[g] = surf.rgba


def set_table_surface(cell: Cell, surface: str) -> None:
    """Make the whole table ``wood`` or ``rubber`` (the study flipped both halves for a dataset).

    Changes the model at run time (friction and colour); takes effect at the next step/render.
    """
    set_table_halves(cell, surface, surface)


def table_surface(cell: Cell) -> tuple[str, str]:
    """Current surface names of (half a, half b), matched by friction."""
    out = []
    for geom in TABLE_HALVES:
        f = cell.model.geom_friction[cell.geom_id(geom)]
        name = min(SURFACES, key=lambda s: float(np.abs(np.asarray(SURFACES[s].friction) - f).sum()))
        out.append(name)
    return out[0], out[1]


# ---------------------------------------------------------------- regions

#: The table's centre (world xy) and the study's limit for pushes around it [m].
TABLE_CENTRE = np.array([0.0, 0.0])
PUSHABLE_RADIUS = 0.6
#: The arm's vertical axis (world xy) [m]: objects closer than this to it cannot be pushed with the
#: study's 45 deg tool (the wrist would have to pass through the arm).
ARM_AXIS_XY = np.array([0.0, 0.06])
MIN_ARM_DISTANCE = 0.25
#: Inner faces of the perimeter walls [m] (|x|, |y| below this are on the table).
WALL_INNER = 0.98


def in_pushable_region(xy: npt.ArrayLike, margin: float = 0.0) -> bool:
    """True if world point ``xy`` (2,) [m] is within :data:`PUSHABLE_RADIUS` - ``margin`` of the
    table centre and at least :data:`MIN_ARM_DISTANCE` + ``margin`` from the arm's axis."""
    p = np.asarray(xy, dtype=float)[:2]
    return bool(np.linalg.norm(p - TABLE_CENTRE) <= PUSHABLE_RADIUS - margin
                and np.linalg.norm(p - ARM_AXIS_XY) >= MIN_ARM_DISTANCE + margin)


def random_object_position(rng: np.random.Generator, name: str = "brick", *, margin: float = 0.1,
                           avoid: npt.ArrayLike | None = None, clearance: float = 0.15,
                           accept: Callable[[np.ndarray], bool] | None = None) -> np.ndarray:
    """A resting position (3,) [m, world] for object ``name``, uniform over the pushable region
    shrunk by ``margin`` (default 0.1 m: room for a 10 cm push), at least ``clearance`` from each
    xy in ``avoid`` (n, 2), and where ``accept`` (xy (2,) [m, world] -> bool; e.g. clear of the sensed
    obstacles) holds. Without ``accept`` the draws are the same as before it existed."""
    obj = get_object(name)
    others = np.zeros((0, 2)) if avoid is None else np.asarray(avoid, dtype=float).reshape(-1, 2)
    for _ in range(10_000):
        r = (PUSHABLE_RADIUS - margin) * np.sqrt(rng.uniform())
        a = rng.uniform(-np.pi, np.pi)
        xy = TABLE_CENTRE + r * np.array([np.cos(a), np.sin(a)])
        if not in_pushable_region(xy, margin=0.0) or np.linalg.norm(xy - ARM_AXIS_XY) < MIN_ARM_DISTANCE + margin:
            continue
        if others.size and np.min(np.linalg.norm(others - xy, axis=1)) < clearance:
            continue
        if accept is not None and not accept(xy):
            continue
        return np.array([xy[0], xy[1], obj.rest_z])
    raise InvalidInputError("no free position in the pushable region; reduce margin or clearance")


# ---------------------------------------------------------------- object state


def object_on_table(cell: Cell, name: str) -> bool:
    """True if the object is on the table top inside the walls (not fallen off, not on a wall)."""
    obj = get_object(name)
    p = cell.body_pose(name).position
    inside = bool(np.all(np.abs(p[:2]) <= WALL_INNER))
    return inside and -0.02 <= p[2] <= obj.height + 0.02


def object_tilt(cell: Cell, name: str) -> float:
    """Angle [rad] between the object's up axis and the world z (0 = upright; the duck tips over)."""
    r = quat_to_matrix(cell.body_pose(name).quat)
    return float(np.arccos(np.clip(r[2, 2], -1.0, 1.0)))


def object_upright(cell: Cell, name: str, max_tilt: float = np.deg2rad(30.0)) -> bool:
    """True if the object stands on its base (tilt below ``max_tilt`` [rad]); the ball always is."""
    return name == "ball" or object_tilt(cell, name) <= max_tilt


def object_in_reach(cell: Cell, name: str, margin: float = 0.0) -> bool:
    """On the table, upright and inside the pushable region (shrunk by ``margin`` [m])."""
    return (object_on_table(cell, name) and object_upright(cell, name)
            and in_pushable_region(cell.body_pose(name).position[:2], margin))


#: Parking spots for objects not used in a dataset: table corners, outside the pushable region
#: and away from the depth cameras' view of the centre.
PARKING = {"ball": (0.82, -0.55), "duck": (-0.82, -0.55), "brick": (-0.82, 0.6), "can": (0.82, 0.6),
           "slab": (0.82, 0.0)}


#: The MJCF of the objects that are not in the study (added to the cell only when one of them is chosen).
NEW_OBJECTS_FILE = "ur10/new_objects.xml"


def load_push_cell(object_name: str, obstacles: Sequence[Any] = ()) -> Cell:
    """The push cell for ``object_name``: the study's scene as it is for the study's objects; for a new one,
    the same scene with the new objects (:data:`NEW_OBJECTS_FILE`) added at their parking spots, so that the
    study's scene and the results made in it do not change. ``obstacles``: fixed boxes
    (:class:`lfd.sim.obstacles.ObstacleBox`) added to the table (none: the scene as it is).

    Raises:
        InvalidInputError: an unknown object. SceneError: the new objects' file is missing or does not fit.
    """
    import warnings

    import mujoco

    from lfd.errors import SceneError
    from lfd.paths import assets_dir
    from lfd.sim.obstacles import add_obstacle_geoms

    get_object(object_name)
    cell = Cell.load("ur10")
    if object_name in STUDY_OBJECTS and not obstacles:
        return cell
    extra = assets_dir() / NEW_OBJECTS_FILE
    try:
        spec = cell.spec()
        # No prefix: the bodies keep their names (the model is never saved). MuJoCo warns about that through
        # Python and through its own handler, which would write MUJOCO_LOG.TXT into the working folder.
        muted: list[str] = []
        previous_handler = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(muted.append)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                if object_name not in STUDY_OBJECTS:
                    child = mujoco.MjSpec.from_file(str(extra))
                    home = [float(v) for v in cell.model.key_qpos[0]]
                    frame = spec.worldbody.add_frame()
                    added = [name for name in OBJECTS if name not in STUDY_OBJECTS]
                    for name in added:  # the home keyframe: every added body at rest at its parking spot
                        home += [*PARKING[name], OBJECTS[name].rest_z, 1.0, 0.0, 0.0, 0.0]
                    spec.keys[0].qpos = home
                    for name in added:
                        frame.attach_body(child.body(name), "", "")
                add_obstacle_geoms(spec, obstacles)
                model = spec.compile()
        finally:
            mujoco.set_mju_user_warning(previous_handler)
    except (ValueError, AttributeError) as exc:
        raise SceneError(f"cannot add the new objects of {extra} or the obstacles to the push cell: {exc}") from exc
    out = Cell(model, None, "ur10")
    out.path = cell.path  # Cell.spec() (the IK's kinematic model) reads the study's file: the arm is the same
    return out


def park_objects(cell: Cell, keep: str | None = None) -> None:
    """Move every object but ``keep`` to its parking spot near a wall, upright and at rest."""
    for name in OBJECTS:
        if name != keep and name in cell.object_names:
            obj = OBJECTS[name]
            x, y = PARKING[name]
            cell.set_object_pose(name, [x, y, obj.rest_z], 0.0)


def reset_object(cell: Cell, name: str, rng: np.random.Generator, *, margin: float = 0.1,
                 accept: Callable[[np.ndarray], bool] | None = None) -> np.ndarray:
    """Teleport object ``name`` to a random pushable position with a random yaw, upright, at rest
    (the automatic reset when it left the reachable region; ``accept`` as in
    :func:`random_object_position`). Returns the new position (3,) [m]."""
    avoid = [cell.body_pose(o).position[:2] for o in OBJECTS if o != name and o in cell.object_names]
    pos = random_object_position(rng, name, margin=margin, avoid=avoid, accept=accept)
    cell.set_object_pose(name, pos, float(rng.uniform(-np.pi, np.pi)))
    return pos


def ensure_reachable(cell: Cell, name: str, rng: np.random.Generator, *, margin: float = 0.05) -> bool:
    """Reset ``name`` (see :func:`reset_object`) if it is off the table, tipped over, or outside
    the pushable region shrunk by ``margin``. Returns True if it was reset."""
    if object_in_reach(cell, name, margin):
        return False
    reset_object(cell, name, rng)
    return True


__all__ = [
    "NEW_OBJECTS_FILE",
    "STUDY_OBJECTS",
    "load_push_cell",
    "ARM_AXIS_XY",
    "MIN_ARM_DISTANCE",
    "OBJECTS",
    "PARKING",
    "PUSHABLE_RADIUS",
    "SURFACES",
    "TABLE_CENTRE",
    "TABLE_HALVES",
    "WALL_INNER",
    "PushObject",
    "RGBFilter",
    "Surface",
    "ensure_reachable",
    "get_object",
    "in_pushable_region",
    "object_in_reach",
    "object_on_table",
    "object_tilt",
    "object_upright",
    "park_objects",
    "random_object_position",
    "reset_object",
    "set_table_halves",
    "set_table_surface",
    "table_surface",
]
