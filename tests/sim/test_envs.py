"""The Gymnasium environment: Gymnasium's own checker, seeded determinism, falls end episodes."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import dpmpbkit.envs
from conftest import PARAMS
from dpmpbkit.envs import ENV_ID, BalanceEnv

SHORT = dataclasses.replace(PARAMS, push=dataclasses.replace(PARAMS.push, steps=6, standing_steps=2))


def test_gymnasium_check_env_passes():
    env = gym.make(ENV_ID, params=SHORT, render_mode="rgb_array")
    check_env(env.unwrapped)
    frame = env.unwrapped.render()
    assert frame.shape == (PARAMS.render.height_px, PARAMS.render.width_px, 3) and frame.std() > 0
    env.close()


def _episode(seed: int):
    env = BalanceEnv(SHORT)
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    observations, rewards = [obs], []
    while True:
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        observations.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            return np.array(observations), np.array(rewards), info


def test_a_seeded_random_episode_repeats_exactly_and_another_seed_differs():
    a, b, c = _episode(3), _episode(3), _episode(4)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])
    observations, rewards, info = a
    assert len(rewards) == SHORT.push.steps and info["E_z"] == pytest.approx(-rewards.sum())
    assert info["fell"] is False and np.all(rewards <= 0)


def test_a_fall_terminates_and_costs_the_zmp_bound_for_the_steps_left():
    from dpmpbkit.analysis.metrics import ZMP_BOUND_M

    env = BalanceEnv(SHORT)
    env.reset(seed=0, options={"force_n": 400.0})
    for t in range(SHORT.push.steps):
        _, reward, terminated, truncated, info = env.step(np.zeros(1, dtype=np.float32))
        if terminated:
            break
    assert terminated and info["fell"] and not truncated
    assert -reward == pytest.approx(ZMP_BOUND_M * (SHORT.push.steps - t))


def test_bad_options_are_named():
    env = BalanceEnv(SHORT)
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(seed=0, options={"spine": 3.0})
    with pytest.raises(ValueError, match="spine pitch 50"):
        env.reset(seed=0, options={"spine_deg": 50.0})
    assert dpmpbkit.envs.ENV_ID in gym.registry
