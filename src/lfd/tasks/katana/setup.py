"""One Katana set-up for every Katana pipeline: the cell, the arm, its IK, home posture, parked blocks.

Image collection, calibration collection, the perception CLI, block recognition and the tower all start
from :func:`katana_cell`: load the ``katana`` cell (optionally with :data:`UNKNOWN_BLOCK` added), bind
the arm and an IK solver, put the arm home with the gripper open, and park every block off the table.
Scene facts live in :mod:`lfd.sim.katana_scene` (block catalogue, capture height); this module only
re-exports the ones the pipelines need under their long-standing names.

Frames: world frame [m] unless stated; parking spots are far off the table, outside every camera's view.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from lfd.errors import SceneError
from lfd.sim.katana_scene import BLOCKS, CAPTURE_HEIGHT

if TYPE_CHECKING:
    from lfd.robots.arm import Arm
    from lfd.robots.ik import IKSolver
    from lfd.sim.cell import Cell

#: The five catalogue blocks of the Katana cell, in catalogue order (:data:`lfd.sim.katana_scene.BLOCKS`).
KATANA_BLOCKS: tuple[str, ...] = tuple(BLOCKS)
#: Name of the extra block added for rejection tests (never among the trained objects).
UNKNOWN_BLOCK = "block_unknown"
#: Wrist camera name.
WRIST_CAMERA = "katana_wrist"
#: Overhead camera name.
OVERHEAD_CAMERA = "overhead"


@dataclass
class KatanaSetup:
    """A ready Katana cell: ``cell``, ``arm`` (:class:`~lfd.robots.arm.Arm`), ``ik``
    (:class:`~lfd.robots.ik.IKSolver`) and the block bodies present (``blocks``, ``block_*`` free objects)."""

    cell: Cell
    arm: Arm
    ik: IKSolver
    blocks: tuple[str, ...]

    @property
    def has_unknown_block(self) -> bool:
        return UNKNOWN_BLOCK in self.blocks

    def home(self) -> None:
        """Arm at home posture (teleport: scene set-up only), gripper open."""
        set_home(self.cell, self.arm)

    def park(self, names: tuple[str, ...] | list[str] | None = None) -> None:
        """Park ``names`` (default: every block) off the table."""
        park_blocks(self.cell, self.blocks if names is None else names)


def katana_cell(*, with_unknown_block: bool = False, home: bool = True, park: bool = True) -> KatanaSetup:
    """Load the Katana cell and bind arm and IK; by default arm home and every block parked."""
    return setup_for(load_katana_cell(with_unknown_block=with_unknown_block), home=home, park=park)


def setup_for(cell: Cell, *, home: bool = True, park: bool = True) -> KatanaSetup:
    """A :class:`KatanaSetup` around an already loaded Katana ``cell``."""
    from lfd.robots.arm import Arm
    from lfd.robots.ik import IKSolver
    from lfd.robots.katana import KATANA

    setup = KatanaSetup(cell, Arm(cell, KATANA), IKSolver(cell, KATANA), tuple(scene_blocks(cell)))
    if home:
        setup.home()
    if park:
        setup.park()
    return setup


# ---------------------------------------------------------------- scene pieces
def load_katana_cell(with_unknown_block: bool = True) -> Cell:
    """The Katana cell, optionally with :data:`UNKNOWN_BLOCK` added (an orange hexagonal prism,
    0.05 m across, 0.025 m high), parked off the table."""
    import mujoco

    from lfd.sim.cell import Cell

    cell = Cell.load("katana")
    if not with_unknown_block:
        return cell
    spec = cell.spec()
    body = spec.worldbody.add_body(name=UNKNOWN_BLOCK, pos=[2.0, 0.0, -0.7])
    body.add_freejoint(name=f"{UNKNOWN_BLOCK}_free")
    ang = np.arange(6) * np.pi / 3
    r, h = 0.025, 0.0125
    verts = np.concatenate([np.stack([r * np.cos(ang), r * np.sin(ang), np.full(6, z)], axis=1)
                            for z in (-h, h)])
    spec.add_mesh(name="unknown_hex_mesh", uservert=verts.ravel().tolist())
    body.add_geom(name=f"{UNKNOWN_BLOCK}_geom", type=mujoco.mjtGeom.mjGEOM_MESH, meshname="unknown_hex_mesh",
                  rgba=[0.95, 0.5, 0.1, 1.0], density=600)
    for key in list(spec.keys):  # a keyframe's qpos would no longer match
        spec.delete(key)
    try:
        model = spec.compile()
    except ValueError as exc:
        raise SceneError(f"cannot add {UNKNOWN_BLOCK} to the katana cell: {exc}") from exc
    out = Cell(model, None, "katana", xml=spec.to_xml())
    out.path = cell.path  # keeps Cell.spec() usable for IK (from the original file; fine, objects only)
    return out


def block_rest_z(cell: Cell, name: str) -> float:
    """Body-origin height [m] of a block resting upright on the table (catalogue, else its geom's AABB)."""
    if name in BLOCKS:
        return float(BLOCKS[name].rest_z)
    b = cell.body_id(name)
    g = int(cell.model.body_geomadr[b])
    return float(cell.model.geom_aabb[g][5])  # half-height of the local AABB


def park_position(k: int) -> np.ndarray:
    """Where block ``k`` waits while not in use: off the table, outside every camera's view [m, world]."""
    return np.array([2.5 + 0.2 * k, 2.5, -0.7])


def scene_blocks(cell: Cell) -> list[str]:
    """The block bodies present in the cell (free objects named ``block_*``)."""
    return [n for n in cell.object_names if n.startswith("block_")]


def park_blocks(cell: Cell, names: tuple[str, ...] | list[str] | None = None, *,
                at_xy: tuple[tuple[float, float], ...] | None = None) -> None:
    """Park blocks out of the way (scene set-up only, at rest).

    Without ``at_xy``: the blocks ``names`` (default: every block) go to their own waiting spots off the
    table (:func:`park_position`). With ``at_xy`` (world x, y [m]): the objects ``names`` (default: every
    free object, in :attr:`~lfd.sim.cell.Cell.object_names` order) go to those spots in turn, keeping
    their height and orientation (the teaching set-ups' parking at the far edge of the table).
    """
    if at_xy is not None:
        for name, xy in zip(cell.object_names if names is None else names, at_xy, strict=False):
            pose = cell.body_pose(name)
            cell.set_object_pose(name, (xy[0], xy[1], pose.position[2]), quat=pose.quat)
        return
    order = scene_blocks(cell)
    for n in (order if names is None else names):
        cell.set_object_pose(n, park_position(order.index(n) if n in order else len(order)), 0.0)


def set_home(cell: Cell, arm: Arm) -> None:
    """Put the arm at its home posture (scene set-up) when the cell has no ``home`` keyframe; gripper open."""
    import mujoco

    if mujoco.mj_name2id(cell.model, mujoco.mjtObj.mjOBJ_KEY, "home") < 0:
        arm.teleport(arm.spec.home)
    if arm.gripper_id is not None:
        arm.set_gripper(arm.spec.gripper_open)


__all__ = [
    "CAPTURE_HEIGHT",
    "KATANA_BLOCKS",
    "OVERHEAD_CAMERA",
    "UNKNOWN_BLOCK",
    "WRIST_CAMERA",
    "KatanaSetup",
    "block_rest_z",
    "katana_cell",
    "load_katana_cell",
    "park_blocks",
    "park_position",
    "scene_blocks",
    "set_home",
    "setup_for",
]
