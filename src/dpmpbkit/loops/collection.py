"""Data collection on the simulated robot (experiment E1; paper section II-B).

For each body state the robot is stood up, then driven for ``steps_per_state`` control
steps by a collection policy. A fall ends a *segment*: the robot is stood up again in the
same body state, the policy commands standing again (its c and d go on), and a new
segment starts (see :class:`dpmpbkit.data.Dataset`).
"""

from __future__ import annotations

import numpy as np

from ..config import CollectParams
from ..control import make_policy
from ..data import Dataset
from ..robot import BodyState, PlantKind
from ..seeding import child_seeds, collect_stream
from .driver import drive


def collect(method: str, body_states: list[BodyState], plant: PlantKind,
            collect_params: CollectParams, seed: int, method_key: int, progress: bool = True) -> Dataset:
    """Collect ``steps_per_state`` samples on ``plant`` in each body state with the policy ``method``;
    ``method_key`` names the seed stream (:func:`dpmpbkit.seeding.collection_key`)."""
    from tqdm import tqdm  # text bars (CLI); notebooks pass progress=False

    steps = collect_params.steps_per_state
    n = steps * len(body_states)
    s = np.empty((n, len(plant.state_labels)))
    u = np.empty((n, 1))
    state_index = np.empty(n, dtype=np.int64)
    segment = np.empty(n, dtype=np.int64)
    falls = np.zeros(len(body_states), dtype=np.int64)
    diverged = np.zeros(len(body_states), dtype=np.int64)
    bar = tqdm(total=n, desc=f"collect {method}", disable=not progress, unit="step")
    state = {"segment": -1, "new": True}
    for k, body in enumerate(body_states):
        robot_seed, policy_seed = child_seeds(collect_stream(seed, method_key, k), 2)
        robot = plant(body, robot_seed)
        policy = make_policy(method, collect_params, seed=policy_seed)
        state["new"] = True

        def on_sample(t, obs, theta, k=k):
            i = k * steps + t
            if state["new"]:
                state["segment"], state["new"] = state["segment"] + 1, False
            s[i], u[i, 0], state_index[i], segment[i] = obs, theta, k, state["segment"]
            bar.update(1)

        def on_fall(t, k=k, policy=policy, robot=robot):
            (diverged if robot.diverged else falls)[k] += 1
            state["new"] = True
            policy.restart_command()

        drive(robot, robot.reset(), steps, lambda obs, policy=policy: policy.next(), on_sample, on_fall)
    bar.close()
    return Dataset(s, u, state_index, segment, list(body_states), falls, diverged, plant.name, plant.control_period_s,
                   plant.state_labels)
