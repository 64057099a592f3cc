"""Gymnasium environments of lfd. Importing this package registers ``lfd/UR10Push-v0``::

    import gymnasium as gym
    import lfd.envs  # noqa: F401  (registers the ids)

    env = gym.make("lfd/UR10Push-v0", object="brick", surface="wood", max_pushes=10)
"""

from __future__ import annotations

import gymnasium as gym

from lfd.envs.ur10_push import ENV_ID, UR10PushEnv, goal_distance

if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="lfd.envs.ur10_push:UR10PushEnv")

__all__ = ["ENV_ID", "UR10PushEnv", "goal_distance"]
