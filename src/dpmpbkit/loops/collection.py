"""Data collection on the simulated robot (experiment E1; paper section II-B).

For each body state the robot is stood up, then driven for ``steps_per_state`` control
steps by a collection policy. A fall ends a *segment*: the robot is stood up again in the
same body state, the policy commands standing again (its c and d go on), and a new
segment starts (see :class:`dpmpbkit.data.Dataset`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..config import CollectParams, DrawnStatesParams
from ..control import make_policy
from ..data import Dataset
from ..robot import BodyState, PlantKind, RobotFellError
from ..seeding import child_seeds, collect_stream, stream, stream_seed
from .driver import drive

MAX_REDRAWS = 20  # redraws of one drawn state that cannot stand before the collection is refused


def stands(plant: PlantKind, body: BodyState, steps: int, seed: int) -> bool:
    """Whether the robot stands up in ``body`` and stays up for ``steps`` control periods at theta_ref = 0
    (as before a push: :func:`dpmpbkit.loops.push_test` refuses a body state that does not)."""
    robot = plant(body, seed)
    try:
        robot.reset()
    except RobotFellError:
        return False
    for _ in range(steps):
        robot.step(0.0)
        if robot.fallen:
            return False
    return True


def standing_drawn_states(states: list[BodyState], drawn: DrawnStatesParams, plant: PlantKind,
                          seed: int) -> tuple[list[BodyState], list[dict]]:
    """``states`` (drawn by :func:`dpmpbkit.robot.drawn_body_states`) with each one that cannot stand
    (:func:`stands`, ``drawn.standing_check_steps``) redrawn inside the same strata of both axes, so the
    Latin hypercube keeps one state per stratum. Returns the states and one record per redraw
    (the state refused, the one kept, the attempts). With ``placement: lattice`` there is nothing
    to redraw: a state that cannot stand is a ValueError, as is one still falling after MAX_REDRAWS."""
    n = drawn.n_states
    ranges = (drawn.spine_pitch_range_deg, drawn.ankle_offset_range_deg)
    kept, redraws = [], []
    for k, body in enumerate(states):
        candidate, attempt = body, 0
        while not stands(plant, candidate, drawn.standing_check_steps, stream_seed(seed, "drawn_standing", k, attempt)):
            if drawn.placement == "lattice":
                raise ValueError(f"drawn training state {candidate.name} cannot stand, and lattice placement has no "
                                 "other value in its stratum: narrow drawn_states' ranges or use placement stratum")
            attempt += 1
            if attempt > MAX_REDRAWS:
                raise ValueError(f"drawn training state {k} ({body.name}): no state of its strata stood in "
                                 f"{MAX_REDRAWS} redraws; narrow drawn_states' ranges")
            rng = np.random.default_rng(stream(seed, "drawn_redraw", k, attempt))
            values = []
            for (lo, hi), v in zip(ranges, (body.spine_pitch_deg, body.ankle_offset_deg)):
                stratum = min(n - 1, int((v - lo) / (hi - lo) * n))
                values.append(float(np.round(lo + (stratum + rng.uniform()) / n * (hi - lo), 2)))
            candidate = dataclasses.replace(body, spine_pitch_deg=values[0], ankle_offset_deg=values[1])
        if attempt:
            redraws.append({"drawn": [body.spine_pitch_deg, body.ankle_offset_deg],
                            "kept": [candidate.spine_pitch_deg, candidate.ankle_offset_deg], "attempts": attempt})
        kept.append(candidate)
    return kept, redraws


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
