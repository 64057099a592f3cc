"""The push cell the environment drives: the collection's :class:`~lfd.tasks.push_collection.TrialContext`
(cell, arm, IK, home pose, the four depth cameras and their tracker), built the way ``lfd push-to`` builds
it, without image recording. A thin adapter, so the env depends on one call here, not on the
collection's configuration fields."""

from __future__ import annotations

from typing import Any


def make_push_context(object_name: str, surface: str, depth_noise_m: float = 0.002) -> Any:
    """A loaded push cell for ``object_name`` on ``surface`` (the other objects parked), depth noise
    std ``depth_noise_m`` [m]. Returns the :class:`~lfd.tasks.push_collection.TrialContext`."""
    from lfd.tasks.push_collection import CollectionConfig, TrialContext

    config = CollectionConfig(object_name, surface, 1, "", image_hz=0.0, depth_noise_m=float(depth_noise_m))
    return TrialContext(config.validate())


__all__ = ["make_push_context"]
