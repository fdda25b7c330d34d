"""Floor 5, environments: the robot as a Gymnasium environment (:class:`BalanceEnv`),
registered as ``dpmpbkit/Balance-v0`` (and MyoLeg's as ``dpmpbkit/MyoLegBalance-v0``, E11) when
this module is imported. Gymnasium (1.x) no longer
loads environments from package entry points; its own way to name a module to import is the
``"module:id"`` form, so either of::

    import gymnasium as gym
    env = gym.make("dpmpbkit.envs:dpmpbkit/Balance-v0", spine_deg=2.5)   # imports dpmpbkit.envs first

    import dpmpbkit.envs  # registers the environment
    env = gym.make("dpmpbkit/Balance-v0", spine_deg=2.5, offset_deg=-1.0)
    obs, info = env.reset(seed=0, options={"force_n": 20.0})

``spec.max_episode_steps`` is the study's ``push.steps`` (params.yaml): with params of another
``push.steps``, pass ``max_episode_steps=`` to ``gym.make`` as well.

Imports config, robot and analysis."""

import gymnasium

from .balance import BalanceEnv, DesignAgent, state_bounds

ENV_ID = "dpmpbkit/Balance-v0"
MYOLEG_ENV_ID = "dpmpbkit/MyoLegBalance-v0"  # E11: MyoLeg, with myoleg_study's collect and push


def _episode_steps() -> tuple[int, int]:
    from ..config import load_params

    p = load_params("params.yaml")
    return p.push.steps, p.myoleg_study.push.steps


_STEPS = _episode_steps()
for _id, _steps, _robot in ((ENV_ID, _STEPS[0], "humanoid"), (MYOLEG_ENV_ID, _STEPS[1], "myoleg")):
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point="dpmpbkit.envs.balance:BalanceEnv", max_episode_steps=_steps,
                           kwargs={"robot": _robot})

__all__ = ["BalanceEnv", "DesignAgent", "ENV_ID", "MYOLEG_ENV_ID", "state_bounds"]
