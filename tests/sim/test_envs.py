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


def test_the_action_is_normalised_and_mapped_to_the_collection_bounds():
    env = BalanceEnv(SHORT)
    low, high = PARAMS.collect.theta_min_rad, PARAMS.collect.theta_max_rad
    assert (env.action_space.low[0], env.action_space.high[0]) == (-1.0, 1.0)
    assert env.theta_ref_of(np.float32([-1.0])) == pytest.approx(low)
    assert env.theta_ref_of(np.float32([1.0])) == pytest.approx(high)
    assert env.theta_ref_of(np.float32([0.0])) == pytest.approx(0.5 * (low + high))
    assert env.theta_ref_of(env.action_of(0.01)) == pytest.approx(0.01, abs=1e-8)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.float32([0.5]))
    assert info["theta_ref"] == pytest.approx(low + 0.75 * (high - low))


def test_observations_lie_in_honest_bounds_and_the_normalised_variant_in_minus_one_one():
    raw, scaled = BalanceEnv(SHORT), BalanceEnv(SHORT, normalize_obs=True)
    obs, _ = raw.reset(seed=1)
    obs_n, _ = scaled.reset(seed=1)
    space = raw.observation_space
    f_max = PARAMS.robot.muscle_max_tension_n
    assert space.high[2] < 1.01 * f_max and space.low[2] < 0 < space.low[14] < obs[14] < space.high[14] < 1.0
    assert abs(space.high[0]) < 0.3  # the ZMP within the feet's reach, not 1 m
    assert space.contains(obs) and scaled.observation_space.contains(obs_n)
    assert np.allclose(obs_n, 2 * (obs - space.low) / (space.high - space.low) - 1, atol=1e-5)
    assert 0.05 < np.abs(obs_n).mean() < 0.95  # the normalised readings use the range


def test_gym_make_with_the_module_form_and_the_spec_has_the_episode_length():
    env = gym.make("dpmpbkit.envs:dpmpbkit/Balance-v0", params=SHORT, max_episode_steps=SHORT.push.steps)
    assert gym.spec(ENV_ID).max_episode_steps == PARAMS.push.steps
    assert env.spec.max_episode_steps == SHORT.push.steps
    env.close()


def test_stable_baselines3_checks_the_env_without_a_warning_and_ppo_runs_on_it():
    import warnings

    from stable_baselines3 import PPO
    from stable_baselines3.common.env_checker import check_env as sb3_check_env
    from stable_baselines3.common.monitor import Monitor

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any warning of SB3's checker fails the test
        sb3_check_env(BalanceEnv(SHORT, normalize_obs=True))
    env = Monitor(gym.make(ENV_ID, params=SHORT, normalize_obs=True, max_episode_steps=SHORT.push.steps))
    model = PPO("MlpPolicy", env, n_steps=256, batch_size=64, n_epochs=2, seed=0, device="cpu", verbose=0)
    model.learn(total_timesteps=1024)
    returns, lengths = env.get_episode_rewards(), env.get_episode_lengths()
    assert len(returns) >= 1024 // SHORT.push.steps - 1 and np.all(np.isfinite(returns))
    assert all(1 <= n <= SHORT.push.steps for n in lengths) and all(r <= 0 for r in returns)
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(action)


def test_the_studys_designs_act_in_the_env_through_design_agent():
    from conftest import ROOT
    from dpmpbkit import controllers
    from dpmpbkit.envs import DesignAgent

    def episode(factory, seed=2):
        env = BalanceEnv(SHORT)
        agent = DesignAgent(env, factory)
        obs, info = env.reset(seed=seed)
        agent.reset(info)
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(agent.act(info))
            total += reward
            done = terminated or truncated
        return total, info

    none, _ = episode(controllers.load("none", PARAMS).factory())
    zeros = BalanceEnv(SHORT)
    zeros.reset(seed=2)
    held = sum(zeros.step(np.zeros(1, dtype=np.float32))[1] for _ in range(SHORT.push.steps))
    assert none == pytest.approx(held, rel=1e-9)
    pd = controllers.load("pd_tuned", PARAMS, control_setup_path=ROOT / "metrics" / "control_setup.json")
    ret, info = episode(pd.factory())
    assert np.isfinite(ret) and not info["fell"] and info["theta_ref"] != 0.0


def test_the_myoleg_env_passes_both_checkers_and_refuses_what_myoleg_cannot_be():
    import warnings

    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    from dpmpbkit.envs import MYOLEG_ENV_ID

    short = dataclasses.replace(PARAMS, myoleg_study=dataclasses.replace(
        PARAMS.myoleg_study, push=dataclasses.replace(PARAMS.myoleg_study.push, steps=4, standing_steps=2)))
    env = gym.make(MYOLEG_ENV_ID, params=short, normalize_obs=True, max_episode_steps=4)
    assert env.spec.max_episode_steps == 4 and gym.spec(MYOLEG_ENV_ID).max_episode_steps == PARAMS.myoleg_study.push.steps
    check_env(env.unwrapped)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(env.unwrapped)
    obs, info = env.reset(seed=0, options={"spine_deg": 5.0, "offset_deg": -1.0})
    assert obs.shape == (26,) and info["body_state"] == "spine+5_offset-1_Barefoot"
    obs, reward, terminated, truncated, info = env.step(env.unwrapped.action_of(0.0))
    assert -0.05 < reward <= 0 and not terminated
    with pytest.raises(ValueError, match="torso lean 12"):
        env.reset(options={"spine_deg": 12.0})
    with pytest.raises(ValueError, match="ankle offset 3"):
        env.reset(options={"offset_deg": 3.0})
    with pytest.raises(ValueError, match="one floor"):
        env.reset(options={"shoe": "Hard-Bare"})
    with pytest.raises(ValueError, match="no such link"):
        env.reset(options={"link": "chest"})
    env.close()
