"""Motion primitives executed by the position servos in simulation."""

from lfd.control.motion import MotionResult, actuate_gripper, move_straight, move_to_joints, plan_straight, wait

__all__ = [
    "MotionResult",
    "actuate_gripper",
    "move_straight",
    "move_to_joints",
    "plan_straight",
    "wait",
]
