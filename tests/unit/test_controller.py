"""The balance controllers: learning-rate spacing, gradients, loss never above the warm start,
closed-loop regulation of a known linear system, PD sign, and the push metrics."""

import numpy as np
import pytest
import torch
from torch import nn

import dataclasses

from conftest import PARAMS
from dpmpbkit.control import GradientBalanceController, PDController, ReferenceGradientController, learning_rates
from dpmpbkit.robot import StateLayout
from dpmpbkit.model import DPMPB

LAYOUT = StateLayout(zmp=slice(0, 2), tension=slice(2, 3), length=slice(3, 4))


class LinearToyModel(nn.Module):
    """s = (z_x, z_y, f, l); s' = A s + B u + p-shift. Same API as DPMPB (units = normalised units)."""

    def __init__(self):
        super().__init__()
        self.A = torch.tensor([[0.8, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 0.5, 0], [0, 0, 0, 1.0]])
        self.B = torch.tensor([0.5, 0.0, 1.0, 0.1])
        for name, n in (("s_mean", 4), ("u_mean", 1)):
            self.register_buffer(name, torch.zeros(n))
        for name, n in (("s_std", 4), ("u_std", 1)):
            self.register_buffer(name, torch.ones(n))

    def normalise_s(self, s):
        return (s - self.s_mean) / self.s_std

    def denormalise_s(self, s_n):
        return s_n * self.s_std + self.s_mean

    def initial_hidden(self, batch=1):
        return torch.zeros(1, batch, 1), torch.zeros(1, batch, 1)

    def step(self, s, u, p, hidden=None):
        return s @ self.A.T + u * self.B + 0.0 * p.sum(-1, keepdim=True), hidden

    def rollout(self, s, u_seq, p, hidden=None):
        out = []
        for k in range(u_seq.shape[1]):
            s, hidden = self.step(s, u_seq[:, k], p, hidden)
            out.append(s)
        return torch.stack(out, 1), hidden


def test_learning_rates_divide_the_range_exponentially():
    g = learning_rates(10, 0.1)
    assert g[0] == 0 and g[-1] == pytest.approx(0.1) and len(g) == 10
    gaps = np.diff(g)
    assert np.allclose(gaps[1:] / gaps[:-1], 2.0)


def test_gradient_matches_finite_differences():
    torch.set_default_dtype(torch.float64)
    try:
        ctrl = ReferenceGradientController(LinearToyModel(), [0.0, 0.0], dataclasses.replace(PARAMS.control, c_f=1.0, c_l=2.0, c_u=0.5), LAYOUT)
        ctrl.reset(np.array([0.0, 0.0]))
        s = np.array([0.3, 0.1, 0.2, -0.1])
        u = np.array([0.1, -0.2, 0.3, 0.05, -0.1, 0.2])
        grad, _ = ctrl.gradient(s, u)

        def loss(u):
            t = torch.tensor(u)
            return float(ctrl.loss(ctrl._rollout_n(s, t), t[None])[0])

        eps = 1e-6
        fd = np.array([(loss(u + eps * e) - loss(u - eps * e)) / (2 * eps) for e in np.eye(len(u))])
        assert np.allclose(grad, fd, rtol=1e-5, atol=1e-8)
    finally:
        torch.set_default_dtype(torch.float32)


def test_chosen_sequence_never_has_higher_loss_than_the_warm_start():
    ctrl = ReferenceGradientController(LinearToyModel(), [0.0, 0.0], PARAMS.control, LAYOUT)
    ctrl.reset(np.zeros(2))
    rng = np.random.default_rng(0)
    for _ in range(20):
        s = rng.normal(size=4).astype(np.float32)
        ctrl.act(s)
        assert ctrl.last_loss <= ctrl.last_init_loss + 1e-6


def test_controller_drives_z_to_z_ref_on_the_known_system():
    model = LinearToyModel()
    ctrl = ReferenceGradientController(model, [0.0, 0.0], dataclasses.replace(PARAMS.control, c_l=0.0, c_u=0.0, gamma_max=1.0), LAYOUT)
    z_ref = np.array([0.5, 0.0])
    ctrl.reset(z_ref)
    s = torch.tensor([[-0.5, 0.0, 0.0, 0.0]])
    for _ in range(30):
        u = ctrl.act(s[0].numpy())
        s, _ = model.step(s, torch.tensor([[u]]), torch.zeros(1, 2))
    assert abs(float(s[0, 0]) - 0.5) < 0.05


def test_pd_commands_against_the_zmp_error():
    pd = PDController(kp=0.1, kd=0.0, period_s=0.2)
    pd.reset(np.array([0.01, 0.0]))
    assert pd.act(np.array([0.03, 0.0])) == pytest.approx(-0.1 * 0.02)
    pd = PDController(kp=0.0, kd=0.1, period_s=0.2)
    pd.reset(np.zeros(2))
    pd.act(np.array([0.0, 0.0]))
    assert pd.act(np.array([0.02, 0.0])) == pytest.approx(-0.1 * 0.02 / 0.2)


def test_the_pds_filter_averages_the_last_periods_and_differences_the_averages():
    from dpmpbkit.control import pd_filter_steps

    assert [pd_filter_steps(0.066, t) for t in (0.2, 0.066, 0.02, 0.01)] == [1, 1, 3, 7]
    errors = [0.0, 0.01, 0.02, 0.04, 0.03, 0.05]
    plain, filtered = PDController(0.5, 0.1, 0.01), PDController(0.5, 0.1, 0.01, filter_steps=3)
    for pd in (plain, filtered):
        pd.reset(np.zeros(2))
        for e in errors[:-1]:
            pd.record(np.array([e, 0.0]), 0.0)
    u_plain, u_filtered = plain.act(np.array([errors[-1], 0.0])), filtered.act(np.array([errors[-1], 0.0]))
    assert u_plain == pytest.approx(-(0.5 * 0.05 + 0.1 * (0.05 - 0.03) / 0.01))
    mean_now, mean_before = np.mean(errors[3:]), np.mean(errors[:3])
    assert u_filtered == pytest.approx(-(0.5 * mean_now + 0.1 * (mean_now - mean_before) / (3 * 0.01)))
    with pytest.raises(ValueError, match="filter_steps"):
        PDController(0.5, 0.1, 0.01, filter_steps=0)
