import math

import numpy as np
import pytest

import dataclasses

from conftest import PARAMS
from dpmpbkit.control import GradualCollection, ProposedCollection, RandomCollection, make_policy

PAPER = dataclasses.replace(PARAMS.collect, c_diff_rad=0.002, c_init_diff_rad=0.1, theta_min_rad=-1.0, theta_max_rad=1.0, random_step_rad=1.0)


@pytest.mark.parametrize("method", ["random", "gradual", "proposed"])
@pytest.mark.parametrize("params", [PAPER, PARAMS.collect], ids=["paper", "ours"])
def test_theta_ref_stays_inside_bounds(method, params):
    policy = make_policy(method, params, seed=0)
    values = np.array([policy.next() for _ in range(2000)])
    assert values.min() >= params.theta_min_rad and values.max() <= params.theta_max_rad
    assert values.min() == params.theta_min_rad or values.max() == params.theta_max_rad  # the clip is reached


def test_proposed_step_is_zero_where_sine_vanishes():
    policy = ProposedCollection(PAPER, seed=1)
    previous = 0.0
    for c in range(1, 301):
        theta = policy.next()
        if c % PAPER.n_cnt == 0:
            assert abs(theta - previous) < 1e-12
        previous = theta


def test_proposed_step_is_bounded_by_sine_times_d():
    params = dataclasses.replace(PARAMS.collect, theta_min_rad=-100.0, theta_max_rad=100.0)  # no clipping
    policy = ProposedCollection(params, seed=2)
    previous = 0.0
    for c in range(1, 301):
        theta = policy.next()
        bound = abs(math.sin(math.pi * c / params.n_cnt)) * (params.c_init_diff_rad + c * params.c_diff_rad)
        assert abs(theta - previous) <= bound + 1e-15
        previous = theta


@pytest.mark.parametrize("cls", [GradualCollection, ProposedCollection])
def test_d_grows_by_c_diff_each_step(cls):
    policy = cls(PAPER, seed=0)
    assert policy.d == PAPER.c_init_diff_rad and policy.c == 0
    for k in range(1, 11):
        policy.next()
        assert policy.c == k
        assert policy.d == pytest.approx(PAPER.c_init_diff_rad + k * PAPER.c_diff_rad)


def test_random_does_not_grow_d_and_uses_full_step():
    policy = RandomCollection(PAPER, seed=0)
    steps = []
    prev = 0.0
    for _ in range(500):
        theta = policy.next()
        if abs(theta) < 0.999 and abs(prev) < 0.999:
            steps.append(abs(theta - prev))
        prev = theta
    assert policy.d == PAPER.c_init_diff_rad
    assert max(steps) > 0.5  # steps of Random(-1, 1), not of d = 0.1


def test_gradual_has_no_sine_gate():
    gradual = GradualCollection(PAPER, seed=5)
    proposed = ProposedCollection(PAPER, seed=5)
    for _ in range(PAPER.n_cnt - 1):
        gradual.next(), proposed.next()
    g0, p0 = gradual.theta_ref, proposed.theta_ref
    assert abs(gradual.next() - g0) > 0 and abs(proposed.next() - p0) < 1e-12


@pytest.mark.parametrize("method", ["random", "gradual", "proposed"])
def test_same_seed_same_sequence(method):
    a = make_policy(method, PAPER, seed=7)
    b = make_policy(method, PAPER, seed=7)
    c = make_policy(method, PAPER, seed=8)
    sa = [a.next() for _ in range(100)]
    assert sa == [b.next() for _ in range(100)]
    assert sa != [c.next() for _ in range(100)]


def test_restart_command_keeps_counters():
    policy = ProposedCollection(PAPER, seed=0)
    for _ in range(10):
        policy.next()
    policy.restart_command()
    assert policy.theta_ref == 0.0 and policy.c == 10


def test_unknown_method_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown collection method 'sinusoid'"):
        make_policy("sinusoid", PAPER, seed=0)
