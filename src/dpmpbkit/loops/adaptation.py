"""Online adaptation of p on the robot (E4, E6, E8; paper section II-D)."""

from __future__ import annotations

import numpy as np

from ..config import CollectParams
from ..control import make_policy
from ..robot import BodyState, PlantKind
from ..seeding import child_seeds
from .driver import drive


def adapt_online(adapter, body: BodyState, seed: int, steps: int, plant: PlantKind,
                 collect: CollectParams, policy: str = "proposed"):
    """Move ``plant`` in ``body`` as during collection for ``steps`` control steps and let
    ``adapter`` (e.g. :class:`dpmpbkit.model.OnlinePBAdapter`: ``observe(s, u)``, ``pb``,
    ``last_loss``, ``reset_buffer()``) adapt p from its current value.

    Returns the p after every control step (steps + 1, N_p), starting with the adapter's
    p, the buffer loss after every update, and the falls (after a fall the robot is stood
    up again and the buffer emptied, so no transition crosses the reset).
    """
    robot_seed, command_seed = child_seeds(seed, 2)
    robot = plant(body, robot_seed)
    command = make_policy(policy, collect, seed=command_seed)
    path, losses, falls = [adapter.pb], [], [0]

    def on_sample(t, obs, theta):
        if adapter.observe(obs, theta):
            losses.append(adapter.last_loss)
        path.append(adapter.pb)

    def on_fall(t):
        falls[0] += 1
        command.restart_command()
        adapter.reset_buffer()

    drive(robot, robot.reset(), steps, lambda obs: command.next(), on_sample, on_fall)
    return np.array(path), np.array(losses), falls[0]


def online_end_points(make_adapter, body: BodyState, seeds, steps: int, plant: PlantKind,
                      collect: CollectParams):
    """Adapt p in ``body`` once per seed of ``seeds``, each time by a fresh adapter from
    ``make_adapter()``, for ``steps`` control steps (:func:`adapt_online`): the end points of
    p (len(seeds), N_p) and the falls of all the adaptations."""
    ends, falls = [], 0
    for seed in seeds:
        path, _, fell = adapt_online(make_adapter(), body, seed, steps, plant, collect)
        ends.append(path[-1])
        falls += fell
    return np.array(ends), falls
