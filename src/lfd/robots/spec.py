"""Static description of an arm inside a cell: joint/actuator/site names, home pose, limits."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class ArmSpec:
    """What lfd needs to know about an arm in an MJCF cell.

    Conventions: the tool site's **+x axis is the approach axis** (ROS ``ee_link`` convention, so
    the UR-10 study's roll/pitch/yaw commands apply unchanged); joints are listed base to tip;
    ``actuators`` are position servos on those joints, same order. Angles in [rad], speeds [rad/s].
    """

    name: str
    joints: tuple[str, ...]
    actuators: tuple[str, ...]
    tool_site: str
    base_body: str
    home: tuple[float, ...]
    ik_seed: tuple[float, ...]
    max_velocity: tuple[float, ...]
    gripper_actuator: str | None = None
    gripper_open: float = 0.0
    gripper_closed: float = 0.0
    #: Bodies (with their subtrees) that make up the arm, for collision checks.
    arm_bodies: tuple[str, ...] = ()
    #: Bodies the arm must never touch during a motion (table, frame, walls...).
    obstacle_bodies: tuple[str, ...] = ()
    #: Posture-task weight in IK (keeps redundant arms near ``ik_seed``).
    posture_cost: float = 1e-3
    extra: dict[str, float] = field(default_factory=dict)

    @property
    def dof(self) -> int:
        """Number of arm joints (gripper excluded)."""
        return len(self.joints)


__all__ = [
    "ArmSpec",
]
