"""The one loop that drives the robot: collection, online adaptation and push tests all run it."""

from __future__ import annotations

from typing import Callable

import numpy as np


def drive(robot, obs: np.ndarray, steps: int, command: Callable[[np.ndarray], float],
          on_sample: Callable[[int, np.ndarray, float], None] | None = None,
          on_fall: Callable[[int], None] | None = None, stand_up: bool = True):
    """Drive ``robot`` for ``steps`` control steps, starting from the observation ``obs``.

    Every step: ``u = command(obs)``, ``on_sample(t, obs, u)``, then the robot holds u
    for one control period. After a fall, ``on_fall(t)``; then with ``stand_up`` the
    robot is stood up again in its body state and the loop goes on, without it the loop
    ends. Returns (the last observation, the step of the first fall or -1).
    """
    first_fall = -1
    for t in range(steps):
        u = command(obs)
        if on_sample is not None:
            on_sample(t, obs, u)
        obs = robot.step(u)
        if robot.fallen:
            first_fall = t if first_fall < 0 else first_fall
            if on_fall is not None:
                on_fall(t)
            if not stand_up:
                break
            obs = robot.reset()
    return obs, first_fall
