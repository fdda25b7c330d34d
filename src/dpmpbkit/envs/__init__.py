"""Floor 5, environments: the robot as a Gymnasium environment (:class:`BalanceEnv`),
registered as ``dpmpbkit/Balance-v0``::

    import gymnasium as gym
    import dpmpbkit.envs  # registers the environment
    env = gym.make("dpmpbkit/Balance-v0", spine_deg=2.5, offset_deg=-1.0)
    obs, info = env.reset(seed=0, options={"force_n": 20.0})

Imports config, robot and analysis."""

import gymnasium

from .balance import BalanceEnv

ENV_ID = "dpmpbkit/Balance-v0"
if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="dpmpbkit.envs.balance:BalanceEnv")

__all__ = ["BalanceEnv", "ENV_ID"]
