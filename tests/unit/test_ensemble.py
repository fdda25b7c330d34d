"""The ensemble of DPMPBs (ours): its controller works on the members' mean loss, each member
keeps its own LSTM state and p, and online p of each member is what it would be alone."""

import dataclasses

import numpy as np
import pytest
import torch

from conftest import PARAMS
from dpmpbkit.config import ModelParams
from dpmpbkit.control import EnsembleBalanceController, GradientBalanceController, balance_controller_factory
from dpmpbkit.model import DPMPB, EnsemblePBAdapter, OnlinePBAdapter
from dpmpbkit.robot import STATE_LAYOUT
from dpmpbkit.robot.layout import N_STATE
from dpmpbkit.stages.e9_generalisation import online_spread

SMALL = ModelParams(n_pb=2, encoder_units=(16,), lstm_units=8, lstm_layers=1, decoder_units=(16,))


def _models(n, normalisation_seed=0):
    """``n`` differently initialised small models sharing one normalisation (the same data)."""
    g = torch.Generator().manual_seed(normalisation_seed)
    s, u = torch.randn(50, N_STATE, generator=g) * 0.1, torch.randn(50, 1, generator=g) * 0.01
    models = []
    for k in range(n):
        torch.manual_seed(10 + k)
        m = DPMPB(N_STATE, 1, SMALL)
        m.set_normalisation(s, u)
        m.eval()
        models.append(m)
    return models


def _trajectory(steps, seed=3):
    rng = np.random.default_rng(seed)
    return [rng.normal(size=N_STATE) * 0.05 for _ in range(steps)]


PBS = [np.array([0.2, -0.1]), np.array([-0.3, 0.4])]


def test_an_ensemble_of_one_model_twice_acts_as_that_model():
    model = _models(1)[0]
    alone = GradientBalanceController(model, PBS[0], PARAMS.control, STATE_LAYOUT)
    twice = balance_controller_factory([model, model], [PBS[0], PBS[0]], PARAMS.control)()
    assert isinstance(twice, EnsembleBalanceController)
    states = _trajectory(8)
    for c in (alone, twice):
        c.reset(np.full(2, 0.01))
        for s in states[:3]:
            c.record(s, 0.0)
    for s in states[3:]:
        assert twice.act(s) == pytest.approx(alone.act(s), rel=1e-6, abs=1e-9)
        np.testing.assert_allclose(twice.predicted, alone.predicted, rtol=1e-6)
    np.testing.assert_allclose(twice.pulse_response(states[-1], 0.005), alone.pulse_response(states[-1], 0.005),
                               rtol=1e-6)


def test_the_ensemble_optimises_the_members_mean_loss():
    models = _models(2)
    members = [GradientBalanceController(m, p, PARAMS.control, STATE_LAYOUT) for m, p in zip(models, PBS)]
    ensemble = EnsembleBalanceController(members)
    alone = [GradientBalanceController(m, p, PARAMS.control, STATE_LAYOUT) for m, p in zip(models, PBS)]
    states = _trajectory(5)
    for c in [ensemble] + alone:
        c.reset(np.zeros(2))
        for s in states[:4]:
            c.record(s, 0.002)
        c._carry()
    np.testing.assert_allclose(ensemble.predicted, np.mean([c.predicted for c in alone], axis=0), rtol=1e-6)
    s_n = ((states[4] - ensemble.s_mean) / ensemble.s_std).astype(np.float32)
    u = np.random.default_rng(0).normal(size=(4, PARAMS.control.n_step))
    want = np.mean([c._losses(s_n, u) for c in alone], axis=0)
    np.testing.assert_allclose(ensemble._losses(s_n, u), want, rtol=1e-6)
    assert abs(alone[0]._losses(s_n, u) - alone[1]._losses(s_n, u)).max() > 1e-3  # the members differ
    grad, eps = ensemble._gradient_of(1, u), 1e-3
    for i in range(u.shape[1]):
        plus, minus = u[1:2].copy(), u[1:2].copy()
        plus[0, i] += eps
        minus[0, i] -= eps
        numeric = (ensemble._losses(s_n, plus)[0] - ensemble._losses(s_n, minus)[0]) / (2 * eps)
        assert grad[i] == pytest.approx(numeric, rel=2e-2, abs=2e-3)


def test_members_trained_on_other_data_are_refused():
    a, b = _models(1, normalisation_seed=0)[0], _models(1, normalisation_seed=1)[0]
    with pytest.raises(ValueError, match="same data"):
        balance_controller_factory([a, b], PBS, PARAMS.control)()
    with pytest.raises(ValueError, match="2 models but 1"):
        balance_controller_factory([a, b], PBS[:1], PARAMS.control)


def test_each_members_online_p_is_what_it_would_reach_alone():
    models = _models(2)
    params = dataclasses.replace(PARAMS.online, n_thre=4, n_max=4, n_batch=4, n_epoch=2, learning_rate=0.05)
    ensemble = EnsemblePBAdapter([OnlinePBAdapter(m, np.zeros(2), params) for m in models])
    alone = [OnlinePBAdapter(m, np.zeros(2), params) for m in models]
    rng = np.random.default_rng(1)
    for s in _trajectory(10):
        u = rng.uniform(-0.02, 0.02)
        updated = ensemble.observe(s, u)
        assert updated == all([a.observe(s, u) for a in alone])
    np.testing.assert_array_equal(ensemble.member_pbs(ensemble.pb), np.array([a.pb for a in alone]))
    assert np.abs(alone[0].pb - alone[1].pb).max() > 1e-4 and ensemble.pb.shape == (4,)


def test_the_online_spread_of_an_ensemble_is_its_members_mean_spread():
    ends = np.array([[0.0, 0.0, 5.0, 5.0], [3.0, 4.0, 5.0, 6.0], [0.0, 1.0, 5.0, 5.0]])  # 3 seeds x 2 members x N_p 2
    assert online_spread(ends, 2) == pytest.approx((5.0 + 1.0) / 2)
    assert online_spread(ends[:, :2], 1) == pytest.approx(5.0)


def test_online_adapter_is_the_paper_adapter_for_one_model_and_an_ensemble_for_several():
    from dpmpbkit.model import online_adapter

    models = _models(2)
    one, both = online_adapter(models[:1], 2, PARAMS.online), online_adapter(models, 2, PARAMS.online)
    assert isinstance(one, OnlinePBAdapter) and isinstance(both, EnsemblePBAdapter)
    assert both.pb.shape == (4,) and not both.pb.any()
