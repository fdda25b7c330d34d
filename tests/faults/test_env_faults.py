"""The Gymnasium environment's edges: no step after an episode ended, reset options under the
rules of the params.yaml keys they stand for, actions of the action space's shape only."""

import dataclasses

import numpy as np
import pytest

from conftest import PARAMS
from dpmpbkit.envs import BalanceEnv

SHORT = dataclasses.replace(PARAMS, push=dataclasses.replace(PARAMS.push, steps=3, standing_steps=1))
ZERO = np.zeros(1, dtype=np.float32)


@pytest.fixture(scope="module")
def env():
    return BalanceEnv(SHORT)


def test_step_after_truncation_or_termination_raises_until_reset(env):
    env.reset(seed=0)
    for _ in range(SHORT.push.steps):
        _, _, terminated, truncated, info = env.step(ZERO)
    assert truncated and not terminated and info["E_z"] > 0
    with pytest.raises(RuntimeError, match="episode has ended"):
        env.step(ZERO)
    env.reset(seed=0, options={"force_n": 400.0})  # a fall: terminated
    terminated = False
    while not terminated:
        _, _, terminated, truncated, _ = env.step(ZERO)
        assert not truncated
    with pytest.raises(RuntimeError, match="episode has ended"):
        env.step(ZERO)
    env.reset(seed=0)
    env.step(ZERO)  # a new episode steps again


@pytest.mark.parametrize("options, says", [
    ({"force_n": -30.0}, "reset option force_n -30.0: must be >= 0 (the rule of push.force_n)"),
    ({"force_n": float("nan")}, "reset option force_n nan: must be finite, got nan (the rule of push.force_n)"),
    ({"force_n": "30"}, "reset option force_n '30': expected a number"),
    ({"duration_s": 0.0}, "reset option duration_s 0.0: must be > 0 (the rule of push.duration_s)"),
    ({"link": "head"}, "reset option link 'head': no such link"),
    ({"push_phase_s": 100.0}, "push_phase_s 100: must be in [0, 0.6) s"),
    ({"push_phase_s": -0.1}, "push_phase_s -0.1: must be in [0, 0.6) s"),
    ({"spine_deg": "3"}, "reset option spine_deg '3': must be a finite number"),
    ({"offset_deg": float("inf")}, "reset option offset_deg inf: must be a finite number"),
    ({"spine_deg": 50.0}, "spine pitch 50 deg"),
    ({"shoe": "Flip-Flop"}, "reset options: shoe 'Flip-Flop' is not defined"),
    ({"spine": 3.0}, "unknown reset option"),
])
def test_bad_reset_options_are_named(env, options, says):
    with pytest.raises(ValueError) as caught:
        env.reset(seed=0, options=options)
    assert says in str(caught.value)


@pytest.mark.parametrize("action, says", [
    (np.zeros(3, dtype=np.float32), "shape (1,)"),
    (np.zeros((1, 1), dtype=np.float32), "shape (1,)"),
    (np.array([], dtype=np.float32), "shape (1,)"),
    ("0.01", "shape (1,)"),
    (np.array(["0.01"]), "dtype <U4"),
    (0.01, "got shape ()"),
    (np.array([np.nan], dtype=np.float32), "must be finite"),
])
def test_an_action_of_the_wrong_shape_or_kind_is_a_value_error(env, action, says):
    env.reset(seed=0)
    with pytest.raises(ValueError) as caught:
        env.step(action)
    assert says in str(caught.value) and "\n" not in str(caught.value)
    env.step(np.zeros(1, dtype=np.float64))  # the right shape in another float dtype is fine
