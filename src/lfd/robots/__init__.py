"""Arms: descriptions (`ArmSpec`), live state (`Arm`), IK through mink, and the two arms of the cells."""

from lfd.robots.arm import Arm
from lfd.robots.ik import IKResult, IKSolver, top_down_rotation
from lfd.robots.katana import KATANA
from lfd.robots.spec import ArmSpec
from lfd.robots.ur10 import UR10, UR10IKSolver

__all__ = [
    "Arm",
    "ArmSpec",
    "IKResult",
    "IKSolver",
    "KATANA",
    "UR10",
    "UR10IKSolver",
    "top_down_rotation",
]
