"""The Katana tabletop scene: block catalogue, marked spots, random layouts, top-down reachability.

Frames: positions are in the **world** frame [m] unless a name says ``_base`` (Katana base frame, see
:mod:`lfd.sim.katana_kinematics`). The table top is z = 0; a block's position is its body origin, the centre
of its bounding box, so a block resting upright sits at ``z = height / 2``. Yaws are rotations about
the vertical [rad].

Top-down grasp convention: with the tool at ``top_down_rotation(yaw)`` the fingers close along
``(-sin yaw, cos yaw, 0)``. A block with yaw ``b`` is grasped across its local y extent with tool yaw
``b + offset`` for offset 0 (or pi); ``BlockInfo.grasp_yaw_offsets`` lists the offsets that give a
grasp across a flat pair of faces that fits the fingers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lfd.errors import InvalidInputError, SceneError
from lfd.sim.cell import Cell
from lfd.sim.katana_kinematics import base_to_world, top_down_candidates, world_to_base
from lfd.validation import check_array

#: Distance from the tool point to the finger tips along the approach axis [m].
TOOL_TO_FINGERTIP = 0.0118
#: Length of the finger pads along the approach axis, measured up from the finger tips [m].
PAD_LENGTH = 0.038


@dataclass(frozen=True)
class BlockInfo:
    """A toy block of the Katana cell.

    Attributes:
        name: body name in the MJCF.
        shape: ``box``, ``cylinder`` or ``prism`` (triangular "roof", ridge along local y on top).
        size: full extents (x, y, z) of the bounding box in the block frame [m].
        grasp_yaw_offsets: tool yaw minus block yaw [rad] giving a flat, fitting top-down grasp.
        grasp_height: tool-point height above the block's bottom for a top-down grasp [m].
        colour: colour name (the material) for perception.
        rotation_symmetric: any yaw offset works (cylinder).
    """

    name: str
    shape: str
    size: tuple[float, float, float]
    grasp_yaw_offsets: tuple[float, ...]
    grasp_height: float
    colour: str
    rotation_symmetric: bool = False

    @property
    def height(self) -> float:
        """Height of the block resting upright [m]."""
        return self.size[2]

    @property
    def rest_z(self) -> float:
        """Body-origin height of the block resting upright on the table [m, world]."""
        return self.size[2] / 2.0

    @property
    def footprint_radius(self) -> float:
        """Radius of the circle enclosing the block's footprint [m]."""
        return float(np.hypot(self.size[0], self.size[1]) / 2.0) if not self.rotation_symmetric \
            else self.size[0] / 2.0

    @property
    def grasp_width(self) -> float:
        """Extent between the fingers for offset 0 (local y) [m]."""
        return self.size[1]


_Q = np.pi / 2.0
BLOCKS: dict[str, BlockInfo] = {
    b.name: b for b in (
        BlockInfo("block_cube", "box", (0.045, 0.045, 0.045), (0.0, _Q, np.pi, -_Q), 0.030, "red"),
        BlockInfo("block_cylinder", "cylinder", (0.045, 0.045, 0.045), (0.0,), 0.030, "yellow",
                  rotation_symmetric=True),
        BlockInfo("block_prism", "prism", (0.05, 0.045, 0.035), (0.0, np.pi), 0.016, "green"),
        BlockInfo("block_brick", "box", (0.10, 0.045, 0.03), (0.0, np.pi), 0.016, "blue"),
        BlockInfo("block_small_cube", "box", (0.03, 0.03, 0.03), (0.0, _Q, np.pi, -_Q), 0.016, "purple"),
    )
}
#: Block names in a stacking order that builds the full tower (widest, flat bottoms first; roof on top).
TOWER_ORDER = ("block_brick", "block_cube", "block_cylinder", "block_small_cube", "block_prism")
#: Top-down reach annulus for blocks on the table, radius from the base axis [m] (margins inside the
#: closed-form limit 0.15-0.32 m at grasp height, and clear of the pedestal).
REACH_R_MIN = 0.17
REACH_R_MAX = 0.28
#: Tool height [m, world] for the wrist-camera capture over the cross: a 4.5 cm block fills about a
#: third of a 640 x 480 ``katana_wrist`` image.
CAPTURE_HEIGHT = 0.10
#: Lowest safe tool height [m, world] for joint-space moves between spots: fingers clear the
#: pedestal top (0.12 m) when the arm swings round it.
TRANSIT_HEIGHT = 0.16


def block_info(name: str) -> BlockInfo:
    """Catalogue entry of a block; raises :class:`SceneError` listing the valid names."""
    if name not in BLOCKS:
        raise SceneError(f"block '{name}' does not exist. Available block names: {sorted(BLOCKS)}")
    return BLOCKS[name]


def capture_cross_position(cell: Cell) -> np.ndarray:
    """World position (3,) [m] of the image-capture cross (site ``capture_cross``, on the table)."""
    return cell.site_pose("capture_cross")[0]


def tower_spot_position(cell: Cell) -> np.ndarray:
    """World position (3,) [m] of the tower spot (site ``tower_spot``, on the table)."""
    return cell.site_pose("tower_spot")[0]


def capture_tool_position(cell: Cell, height: float = CAPTURE_HEIGHT) -> np.ndarray:
    """World tool position (3,) [m] for the wrist-camera capture, ``height`` above the cross."""
    return capture_cross_position(cell) + np.array([0.0, 0.0, height])


def radial_yaw(cell: Cell, position: npt.ArrayLike) -> float:
    """World tool yaw [rad] whose fingers open tangentially at ``position`` [m, world] (bearing of the
    point seen from the base axis): the fingers then stay clear of the pedestal. Use it to place
    blocks on the tower spot."""
    p = world_to_base(cell, check_array(position, "position", (3,)))
    return float(np.arctan2(p[1], p[0]))


def transit_height(name: str, support_z: float = 0.0, clearance: float = 0.03) -> float:
    """Tool height [m, world] for carrying ``name`` over a support at ``support_z`` (e.g. the tower
    top): at least :data:`TRANSIT_HEIGHT`, and the block's bottom ``clearance`` above the support."""
    return max(TRANSIT_HEIGHT, support_z + block_info(name).grasp_height + clearance)


def grasp_tool_height(name: str, support_z: float = 0.0) -> float:
    """World z [m] of the tool point for a top-down grasp of ``name`` resting on ``support_z``."""
    return support_z + block_info(name).grasp_height


def grasp_yaw(name: str, block_yaw: float) -> float:
    """Tool yaw [rad] for a top-down grasp of block ``name`` lying at ``block_yaw`` (first offset)."""
    return float(block_yaw + block_info(name).grasp_yaw_offsets[0])


def top_down_reachable(cell: Cell, position: npt.ArrayLike, yaw: float | None = None,
                       approach_height: float = 0.05) -> bool:
    """True if the tool can point straight down at ``position`` [m, world] and at ``approach_height``
    [m] above it (closed-form IK within joint limits). ``yaw`` [rad, world] None = any yaw (J5 spans
    almost a full turn, and a grasp is symmetric under yaw + pi)."""
    pos = check_array(position, "position", (3,))
    for dz in (0.0, approach_height):
        p_base = world_to_base(cell, pos + np.array([0.0, 0.0, dz]))
        yaws = [0.0, np.pi / 2] if yaw is None else [float(yaw)]
        if not any(top_down_candidates(p_base, y, symmetric=True) for y in yaws):
            return False
    return True


def block_reachable(cell: Cell, name: str, position: npt.ArrayLike, yaw: float,
                    support_z: float = 0.0, approach_height: float = 0.05) -> bool:
    """True if block ``name`` with body origin at ``position`` [m, world] (xy used) and ``yaw`` can be
    grasped top-down from ``support_z`` with some listed grasp yaw, including the approach above it."""
    info = block_info(name)
    pos = check_array(position, "position", (3,))
    tool = np.array([pos[0], pos[1], grasp_tool_height(name, support_z)])
    offsets = (0.0,) if info.rotation_symmetric else info.grasp_yaw_offsets
    return any(top_down_reachable(cell, tool, yaw + off, approach_height) for off in offsets)


def random_block_layout(
    rng: np.random.Generator,
    cell: Cell,
    names: tuple[str, ...] | list[str] | None = None,
    *,
    r_min: float = REACH_R_MIN,
    r_max: float = REACH_R_MAX,
    angle_range: tuple[float, float] = (-1.9, 1.9),
    gap: float = 0.02,
    avoid_spots: bool = True,
    spot_clearance: float = 0.06,
    max_tries: int = 2000,
) -> dict[str, tuple[np.ndarray, float]]:
    """Random non-overlapping resting poses for blocks inside the top-down reach annulus.

    Args:
        rng: seeded generator (``np.random.default_rng(seed)``).
        cell: the Katana cell (for the base pose and the marked spots).
        names: blocks to place (default: all of :data:`BLOCKS`).
        r_min, r_max: radius range [m] from the base axis for block centres.
        angle_range: bearing range [rad] in the base frame (0 = straight ahead, +x).
        gap: minimum free distance between footprint circles [m].
        avoid_spots: keep blocks off the capture cross and the tower spot.
        spot_clearance: free distance [m] between a footprint and a spot centre.

    Returns:
        ``{name: (position (3,) [m, world], yaw [rad])}``; every pose passes :func:`block_reachable`.

    Raises:
        InvalidInputError: if the blocks do not fit after ``max_tries`` samples.
    """
    names = list(BLOCKS) if names is None else list(names)
    for n in names:
        block_info(n)
    if not 0 < r_min < r_max:
        raise InvalidInputError(f"need 0 < r_min < r_max, got {r_min}, {r_max}")

    spots = [capture_cross_position(cell)[:2], tower_spot_position(cell)[:2]] if avoid_spots else []
    placed: dict[str, tuple[np.ndarray, float]] = {}
    tries = 0
    for n in names:
        info = block_info(n)
        while True:
            tries += 1
            if tries > max_tries:
                raise InvalidInputError(f"could not place {names} without overlap in {max_tries} tries; "
                                        "widen the annulus or place fewer blocks")
            r = float(np.sqrt(rng.uniform(r_min ** 2, r_max ** 2)))
            a = float(rng.uniform(*angle_range))
            pos = base_to_world(cell, np.array([r * np.cos(a), r * np.sin(a), 0.0]))
            pos[2] = info.rest_z
            yaw = float(rng.uniform(-np.pi, np.pi))
            rad = info.footprint_radius
            if any(np.linalg.norm(pos[:2] - s) < rad + spot_clearance for s in spots):
                continue
            if any(np.linalg.norm(pos[:2] - p[:2]) < rad + block_info(m).footprint_radius + gap
                   for m, (p, _) in placed.items()):
                continue
            if not block_reachable(cell, n, pos, yaw):
                continue
            placed[n] = (pos, yaw)
            break
    return placed


def apply_layout(cell: Cell, layout: dict[str, tuple[np.ndarray, float]]) -> None:
    """Put blocks at rest at the given ``{name: (position [m, world], yaw [rad])}``."""
    for name, (pos, yaw) in layout.items():
        cell.set_object_pose(name, pos, yaw)


def tower_heights(order: tuple[str, ...] = TOWER_ORDER) -> list[float]:
    """Support height [m] under each block of a tower built in ``order`` (0 for the first)."""
    out, z = [], 0.0
    for n in order:
        out.append(z)
        z += block_info(n).height
    return out


__all__ = [
    "BLOCKS",
    "CAPTURE_HEIGHT",
    "TRANSIT_HEIGHT",
    "PAD_LENGTH",
    "REACH_R_MAX",
    "REACH_R_MIN",
    "TOOL_TO_FINGERTIP",
    "TOWER_ORDER",
    "BlockInfo",
    "apply_layout",
    "block_info",
    "block_reachable",
    "capture_cross_position",
    "capture_tool_position",
    "grasp_tool_height",
    "grasp_yaw",
    "radial_yaw",
    "random_block_layout",
    "top_down_reachable",
    "tower_heights",
    "tower_spot_position",
    "transit_height",
]
