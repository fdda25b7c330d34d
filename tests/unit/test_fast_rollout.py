"""The compiled float32 rollout (dpmpbkit.model.RolloutEngine) computes DPMPB's function and
its vector-Jacobian products, whatever the layer sizes and batch sizes."""

import copy

import numpy as np
import pytest
import torch

from conftest import PARAMS
from dpmpbkit.config import ModelParams
from dpmpbkit.model import kernels as fast_rollout
from dpmpbkit.model import DPMPB

# Sizes that are no multiple of the 8 lanes anywhere (N_s = 5 too), and the paper's sizes.
ODD = ModelParams(n_pb=3, encoder_units=(20, 12), lstm_units=7, lstm_layers=2, decoder_units=(9, 13))
SIZES = [(5, ODD), (26, PARAMS.model)]


def model_of(n_state, params, seed=0):
    torch.manual_seed(seed)
    model = DPMPB(n_state, 1, params).eval()
    with torch.no_grad():  # larger weights than at initialisation, so that tanh saturates somewhere
        for w in model.parameters():
            w.mul_(2.0)
    return model


def torch_rollout(model, s, hidden, u, p):
    """Open loop in normalised units through PyTorch (float64): s (N_s,), u (B, N), p (N_p,)."""
    b = u.shape[0]
    x = s[None].expand(b, -1)
    hidden = tuple(h[:, None].expand(-1, b, -1).contiguous() for h in hidden)
    preds = []
    for k in range(u.shape[1]):
        out, hidden = model.forward_normalised(x[:, None], u[:, k:k + 1, None], p[None].expand(b, -1), hidden)
        x = out[:, 0]
        preds.append(x)
    return torch.stack(preds, 1), hidden


def test_tanh_is_accurate_odd_and_saturates():
    x = np.linspace(-12, 12, 200001, dtype=np.float32)
    y = fast_rollout.tanh32(x)
    assert np.max(np.abs(y - np.tanh(x.astype(np.float64)))) < 5e-7
    assert np.array_equal(y, -fast_rollout.tanh32(-x))
    assert np.all(np.abs(y[np.abs(x) >= 9]) == pytest.approx(1.0, abs=1e-6))


@pytest.mark.parametrize("n_state,params", SIZES)
@pytest.mark.parametrize("batch", [1, 4, 9])
def test_rollout_and_its_gradient_match_pytorch(n_state, params, batch):
    model = model_of(n_state, params)
    ref = copy.deepcopy(model).double()
    engine = model.rollout_engine()
    rng = np.random.default_rng(batch)
    s, p = rng.normal(size=n_state), rng.normal(size=params.n_pb)
    u = rng.normal(size=(batch, 6))
    h0 = (rng.normal(size=(params.lstm_layers, params.lstm_units)) * 0.5,
          rng.normal(size=(params.lstm_layers, params.lstm_units)) * 0.5)
    preds, (h, c) = engine.rollout(s, engine.hidden_of(*h0), u, p)
    u_t = torch.tensor(u, requires_grad=True)
    ref_preds, (ref_h, ref_c) = torch_rollout(ref, torch.tensor(s), tuple(map(torch.tensor, h0)), u_t, torch.tensor(p))
    assert preds.shape == (batch, 6, n_state)
    assert np.max(np.abs(preds - ref_preds.detach().numpy())) < 1e-5
    units = params.lstm_units
    assert np.max(np.abs(h[:, :, :units] - ref_h.detach().numpy())) < 1e-5
    assert np.max(np.abs(c[:, :, :units] - ref_c.detach().numpy())) < 1e-5
    assert not np.any(h[:, :, units:]) and not np.any(c[:, :, units:])  # padded units stay 0
    g_pred = rng.normal(size=(6, n_state))
    for row in {0, batch // 2, batch - 1}:
        (expected,) = torch.autograd.grad((ref_preds[row] * torch.tensor(g_pred)).sum(), u_t, retain_graph=True)
        got = engine.vjp(row, g_pred)
        assert np.max(np.abs(got - expected[row].numpy())) <= 1e-5 * np.max(np.abs(expected[row].numpy()))


@pytest.mark.parametrize("n_state,params", SIZES)
def test_teacher_forced_sequence_and_dl_dp_match_pytorch(n_state, params):
    model = model_of(n_state, params, seed=1)
    ref = copy.deepcopy(model).double()
    engine = model.rollout_engine()
    rng = np.random.default_rng(0)
    t = 23
    s, u, p = rng.normal(size=(t, n_state)), rng.normal(size=t), rng.normal(size=params.n_pb)
    preds, (h, _) = engine.sequence(s, u, p, engine.initial_hidden())
    p_t = torch.tensor(p[None], requires_grad=True)
    ref_preds, (ref_h, _) = ref.forward_normalised(torch.tensor(s)[None], torch.tensor(u)[None, :, None], p_t)
    assert np.max(np.abs(preds - ref_preds[0].detach().numpy())) < 1e-5
    assert np.max(np.abs(h[:, :params.lstm_units] - ref_h[:, 0].detach().numpy())) < 1e-5
    g_pred = rng.normal(size=(t, n_state))
    (expected,) = torch.autograd.grad((ref_preds[0] * torch.tensor(g_pred)).sum(), p_t)
    got = engine.vjp_pb(g_pred)
    assert np.max(np.abs(got - expected[0].numpy())) <= 1e-5 * np.max(np.abs(expected.numpy()))


def test_gradients_need_the_matching_forward_pass():
    engine = model_of(5, ODD).rollout_engine()
    with pytest.raises(RuntimeError, match="rollout first"):
        engine.vjp(0, np.zeros((6, 5)))
    engine.rollout(np.zeros(5), engine.initial_hidden(), np.zeros((2, 6)), np.zeros(3))
    with pytest.raises(RuntimeError, match="sequence first"):
        engine.vjp_pb(np.zeros((6, 5)))
