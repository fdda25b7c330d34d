"""Data collection on the simulated robot (experiment E1; paper section II-B).

For each body state the robot is stood up, then driven for ``steps_per_state`` control
steps by a collection policy. A sample at step t is (s_t, u_t): the state observed, then
the command applied for the following 0.2 s. A fall ends a *segment*: the robot is stood
up again in the same body state, the policy commands standing again (its c and d go on),
and a new segment starts. A transition (s_t, u_t) -> s_{t+1} is kept for training only if
both samples lie in the same segment, so no transition crosses a reset.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .config import Params
from .io import read_npz, write_npz
from .policies import make_policy
from .sim import N_STATE, BodyState, Humanoid, STATE_LABELS


@dataclass
class Dataset:
    """Collected samples of several body states.

    Arrays have one row per sample: ``s`` (T, 26), ``u`` (T, 1), ``state_index`` (T,),
    ``segment`` (T,), a running id that changes at every body state and every fall.
    ``body_states`` lists the states, ``state_index`` points into it.
    """

    s: np.ndarray
    u: np.ndarray
    state_index: np.ndarray
    segment: np.ndarray
    body_states: list[BodyState]
    falls: np.ndarray  # falls per body state

    def transition_mask(self) -> np.ndarray:
        """True at t where (s_t, u_t) -> s_{t+1} is a valid transition (same segment)."""
        mask = np.zeros(len(self.s), dtype=bool)
        mask[:-1] = self.segment[:-1] == self.segment[1:]
        return mask

    def save(self, path: str | Path) -> None:
        """Write the dataset as .npz atomically (no half-written file is ever left behind)."""
        arrays = dict(
            s=self.s,
            u=self.u,
            state_index=self.state_index,
            segment=self.segment,
            falls=self.falls,
            state_labels=np.array(STATE_LABELS),
            spine_pitch_deg=np.array([b.spine_pitch_deg for b in self.body_states]),
            ankle_offset_deg=np.array([b.ankle_offset_deg for b in self.body_states]),
            elbow_pitch_deg=np.array([b.elbow_pitch_deg for b in self.body_states]),
            shoe=np.array([b.shoe for b in self.body_states]),
        )
        write_npz(path, arrays)

    @classmethod
    def load(cls, path: str | Path) -> "Dataset":
        z = read_npz(path, "collected data", "collect")
        states = [
            BodyState(float(sp), float(off), float(el), str(sh))
            for sp, off, el, sh in zip(z["spine_pitch_deg"], z["ankle_offset_deg"], z["elbow_pitch_deg"], z["shoe"])
        ]
        return cls(z["s"], z["u"], z["state_index"], z["segment"], states, z["falls"])


def sim_body_states(params: Params) -> list[BodyState]:
    """The grid of E1: every (spine pitch, ankle offset) pair, on the collection shoe."""
    c = params.collect
    return [BodyState(sp, off, 0.0, c.shoe) for sp in c.spine_pitch_deg for off in c.ankle_offset_deg]


def state_seed(seed: int, *keys: int) -> np.random.SeedSequence:
    """An independent, reproducible seed for one (method, body state, ...) combination."""
    return np.random.SeedSequence([seed, *keys])


def collect(
    method: str,
    body_states: list[BodyState],
    params: Params,
    method_key: int,
    progress: bool = True,
) -> Dataset:
    """Collect ``steps_per_state`` samples in each body state with the named policy."""
    from tqdm.auto import tqdm

    steps = params.collect.steps_per_state
    n = steps * len(body_states)
    s = np.empty((n, N_STATE))
    u = np.empty((n, 1))
    state_index = np.empty(n, dtype=np.int64)
    segment = np.empty(n, dtype=np.int64)
    falls = np.zeros(len(body_states), dtype=np.int64)
    seg = -1
    bar = tqdm(total=n, desc=f"collect {method}", disable=not progress, unit="step")
    for k, body in enumerate(body_states):
        seeds = state_seed(params.seed, method_key, k).spawn(2)
        robot = Humanoid(params.robot, params.shoes, body, seed=int(seeds[0].generate_state(1)[0]))
        policy = make_policy(method, params.collect, seed=int(seeds[1].generate_state(1)[0]))
        obs = robot.reset()
        new_segment = True
        for t in range(steps):
            i = k * steps + t
            if new_segment:
                seg, new_segment = seg + 1, False
            theta = policy.next()
            s[i], u[i, 0], state_index[i], segment[i] = obs, theta, k, seg
            obs = robot.step(theta)
            if robot.fallen:
                falls[k] += 1
                new_segment = True
                policy.restart_command()
                obs = robot.reset()
            bar.update(1)
    bar.close()
    return Dataset(s, u, state_index, segment, list(body_states), falls)
