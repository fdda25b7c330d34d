"""The compiled trainer (model/train_kernels.py): the same loss, gradient and training as PyTorch's autograd."""

import dataclasses

import numpy as np
import pytest
import torch

from conftest import PARAMS
from dpmpbkit.config import ConfigError, ModelParams
from dpmpbkit.model import DPMPB, train_dpmpb
from dpmpbkit.model.compiled_training import CompiledStep, FlatNetwork
from dpmpbkit.model.training import _loss_with_open_loop
from test_model import synthetic

# Widths that are not multiples of 8, so that the kernels' padding is exercised too.
ODD = ModelParams(n_pb=2, encoder_units=(12, 10, 6), lstm_units=5, lstm_layers=2, decoder_units=(6, 9, 11))


def _autograd_loss_and_gradient(model, s, u, p, steps):
    model.zero_grad()
    s, u, p = torch.tensor(s), torch.tensor(u), torch.tensor(p, requires_grad=True)
    if steps:
        loss = _loss_with_open_loop(model, s, u, p, steps)
    else:
        pred, _ = model.forward_normalised(s[:, :-1], u[:, :-1], p)
        loss = torch.mean((pred - s[:, 1:]) ** 2)
    loss.backward()
    return loss.item(), {n: q.grad.numpy() for n, q in model.named_parameters()}, p.grad.numpy()


@pytest.mark.parametrize("steps", [0, 3, 7])
def test_the_compiled_gradient_is_autograds_in_float64(steps):
    torch.manual_seed(0)
    model = DPMPB(7, 2, ODD).double()
    rng = np.random.default_rng(steps)
    s, u, p = rng.normal(size=(5, 9, 7)), rng.normal(size=(5, 9, 2)), rng.normal(size=(5, 2))
    loss, grads, g_p = _autograd_loss_and_gradient(model, s, u, p, steps)
    step = CompiledStep(model, np.zeros((3, 2)), True, 1e-3, 1e-2, 0.0, dtype=np.float64)
    c_loss, c_g_p = step.loss_and_gradient(s, u, p, steps)
    assert c_loss == pytest.approx(loss, rel=1e-8)
    for name, g in grads.items():
        c_g = step.grad[step.net.index[name]]
        assert np.abs(c_g - g).max() <= 1e-5 * np.abs(g).max(), name
    assert np.abs(c_g_p - g_p).max() <= 1e-5 * np.abs(g_p).max()
    # the padded entries of theta (not any PyTorch weight) get no gradient: they stay 0
    used = np.zeros(step.net.size, dtype=bool)
    for idx in step.net.index.values():
        used[idx] = True
    assert not used.all() and np.all(step.grad[~used] == 0)


def test_the_flat_network_maps_every_weight_both_ways():
    torch.manual_seed(1)
    model = DPMPB(7, 1, ODD)
    net = FlatNetwork(model)
    other = DPMPB(7, 1, ODD)  # another initialisation
    net.write_to(other)
    for (name, a), b in zip(model.state_dict().items(), other.state_dict().values()):
        assert torch.equal(a, b), name
    assert sum(len(np.unique(i)) for i in net.index.values()) == sum(p.numel() for p in model.parameters())


def _train(trainer, open_loop_steps):
    torch.set_num_threads(1)
    tp = dataclasses.replace(PARAMS.train, trainer=trainer, epochs=8, learning_rate=3e-3, pb_learning_rate=3e-3,
                             batch_size=16, sequence_length=10, window_stride=2, holdout_fraction=0.2,
                             holdout_block=20, weight_decay=1e-4)
    return train_dpmpb(synthetic(steps=120), ODD, tp, seed=3, open_loop_steps=open_loop_steps, progress=False)


@pytest.mark.parametrize("open_loop_steps", [0, 4])
def test_compiled_training_follows_autograds(open_loop_steps):
    a, c = _train("autograd", open_loop_steps), _train("compiled", open_loop_steps)
    assert c.curve[0]["train_mse"] > 1.5 * c.curve[-1]["train_mse"]  # it learned
    for ra, rc in zip(a.curve, c.curve):  # float32, another summation order: close, not equal
        assert rc["train_mse"] == pytest.approx(ra["train_mse"], rel=1e-3)
        assert rc["holdout_mse"] == pytest.approx(ra["holdout_mse"], rel=1e-3)
    np.testing.assert_allclose(c.pb, a.pb, atol=1e-3)
    for (name, wa), wc in zip(a.model.state_dict().items(), c.model.state_dict().values()):
        np.testing.assert_allclose(wc.numpy(), wa.numpy(), atol=1e-3, err_msg=name)


def test_an_unknown_trainer_is_refused():
    with pytest.raises(ConfigError, match="trainer"):
        dataclasses.replace(PARAMS.train, trainer="jax")
