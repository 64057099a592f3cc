"""Simulation: MuJoCo cells (loading, object placement, stepping, cameras) and their scene catalogues
(`lfd.sim.katana_scene`, `lfd.sim.ur10_scene`)."""

from lfd.sim.camera import CameraIntrinsics
from lfd.sim.cell import CELL_FILES, BodyPose, Cell
from lfd.sim.layout import random_layout, scatter_objects

__all__ = [
    "BodyPose",
    "CELL_FILES",
    "CameraIntrinsics",
    "Cell",
    "random_layout",
    "scatter_objects",
]
