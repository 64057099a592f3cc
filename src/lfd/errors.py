"""The exceptions lfd raises. Every error a user can cause derives from :class:`LfdError`.

The CLI turns any ``LfdError`` into a one-line message and exit code 2, never a traceback.
"""

from __future__ import annotations


class LfdError(Exception):
    """Base class of every error lfd raises on purpose."""


class InvalidInputError(LfdError, ValueError):
    """An argument has the wrong shape, type, range, or contains NaN/inf."""


class DataFileError(LfdError):
    """A file is missing, unreadable, corrupt, or does not follow the expected schema."""


class SceneError(LfdError):
    """A MuJoCo scene cannot be loaded, or a named body/camera/site does not exist."""


class UnreachableError(LfdError):
    """A target pose is outside the arm's reach (IK did not converge within tolerance)."""


class MotionError(LfdError):
    """A motion was refused or failed: collision, joint limit, timeout, object off the table."""


class GroundTruthAccessError(LfdError):
    """A decision read an object's true pose while the ground-truth fence was up (see
    :meth:`lfd.sim.cell.Cell.ground_truth_fence`): decisions must come from the robot's sensing."""


class TrainingError(LfdError):
    """A learner could not produce a valid model (e.g. too few samples, stability check failed)."""


__all__ = [
    "DataFileError",
    "GroundTruthAccessError",
    "InvalidInputError",
    "LfdError",
    "MotionError",
    "SceneError",
    "TrainingError",
    "UnreachableError",
]
