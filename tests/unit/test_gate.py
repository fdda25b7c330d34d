"""The validity gate (ours) and the drawn body states of our design."""

import dataclasses

import numpy as np
import pytest

from conftest import PARAMS
from dpmpbkit.config import ConfigError
from dpmpbkit.control import PulseCheck, ValidityGate, response_correlation
from dpmpbkit.robot import drawn_body_states, nearest_state_index
from dpmpbkit.seeding import stream


class Scripted:
    """A controller that always wants ``u`` and predicts z_x = ``guess``."""

    def __init__(self, u, guess):
        self.u, self.guess, self.predicted, self.applied_u, self.recorded, self.acts = u, guess, None, [], [], 0

    def reset(self, z_ref):
        self.predicted = None

    def record(self, s, u):
        self.predicted = np.array([self.guess, 0.0])
        self.recorded.append(u)

    def act(self, s):
        self.predicted = np.array([self.guess, 0.0])
        self.acts += 1
        return self.u

    def applied(self, u):
        self.applied_u.append(u)


def test_the_gate_follows_a_model_that_predicts_well_and_clips_its_commands():
    inner = Scripted(u=0.04, guess=0.010)
    gate = ValidityGate(inner, threshold_m=0.015, window=3, u_min=-0.025, u_max=0.025, latch=False)
    gate.reset(np.zeros(2))
    gate.record(np.array([0.011, 0.0]), 0.0)
    assert gate.act(np.array([0.012, 0.0])) == 0.025  # clipped to the trained range
    assert inner.applied_u == [0.025] and gate.clipped_steps == 1 and gate.held_steps == 0


def test_the_gate_holds_while_the_model_misses_and_tells_the_controller():
    inner = Scripted(u=0.01, guess=0.05)  # predicts 5 cm where the robot stands at 0
    gate = ValidityGate(inner, threshold_m=0.015, window=3, u_min=-0.025, u_max=0.025, latch=False)
    gate.reset(np.zeros(2))
    for _ in range(3):
        gate.record(np.zeros(2), 0.0)
    assert gate.holding and gate.model_error_m == pytest.approx(0.05)
    assert gate.act(np.zeros(2)) == 0.0 and inner.applied_u == [0.0] and gate.held_steps == 1
    inner.guess = 0.0  # the model fits again: after the window has forgotten the misses, it acts
    for _ in range(3):
        u = gate.act(np.zeros(2))
    assert u == 0.01 and not gate.holding


def test_a_holding_gate_hands_over_to_its_fallback_which_then_runs_as_on_its_own():
    """With a fallback (the tuned PD), a gate that holds applies the PD's command, and the PD's
    commands are those it gives without the gate: it followed the standing steps too."""
    from dpmpbkit.control import PDController

    states = [np.array([z, 0.0]) for z in (0.0, 0.001, -0.002, 0.004, 0.012, 0.02, 0.005)]

    def run(controller):
        controller.reset(np.zeros(2))
        for s in states[:3]:
            controller.record(s, 0.0)
        return [controller.act(s) for s in states[3:]]

    alone = run(PDController(-0.3, 0.01, 0.2))
    inner = Scripted(u=0.02, guess=0.05)  # a model that misses: the gate holds
    gated = run(ValidityGate(inner, 0.015, 3, -0.025, 0.025, latch=True, fallback=PDController(-0.3, 0.01, 0.2)))
    assert gated == alone and any(u != 0.0 for u in alone)
    assert inner.recorded == [0.0] * 3 + alone and inner.acts == 0  # latched: it only follows what was applied
    good = Scripted(u=0.02, guess=0.0)  # a model that predicts well acts; the fallback is ignored
    acting = ValidityGate(good, 0.015, 3, -0.025, 0.025, latch=True, fallback=PDController(-0.3, 0.01, 0.2))
    assert run(acting) == [0.02] * 4


def test_the_median_keeps_a_single_surprise_from_closing_the_gate():
    inner = Scripted(u=0.01, guess=0.0)
    gate = ValidityGate(inner, threshold_m=0.015, window=5, u_min=-0.025, u_max=0.025, latch=False)
    gate.reset(np.zeros(2))
    for z in (0.0, 0.0, 0.10, 0.0):  # one push-sized jump among good predictions
        gate.record(np.array([z, 0.0]), 0.0)
    assert not gate.holding and gate.act(np.zeros(2)) == 0.01


def test_drawn_states_put_one_state_in_every_stratum_of_each_axis():
    d = PARAMS.drawn_states
    states = drawn_body_states(d, "Hard-Bare", stream(0, "drawn_states"))
    assert len(states) == d.n_states
    for values, (lo, hi) in (([s.spine_pitch_deg for s in states], d.spine_pitch_range_deg),
                             ([s.ankle_offset_deg for s in states], d.ankle_offset_range_deg)):
        strata = np.floor((np.array(values) - lo) / (hi - lo) * d.n_states).clip(0, d.n_states - 1)
        assert sorted(strata) == list(range(d.n_states))
    again = drawn_body_states(d, "Hard-Bare", stream(0, "drawn_states"))
    other = drawn_body_states(d, "Hard-Bare", stream(1, "drawn_states"))
    assert again == states and other != states


def test_lattice_placement_puts_one_state_on_every_level_of_each_axis_ends_included():
    d = dataclasses.replace(PARAMS.drawn_states, placement="lattice")
    states = drawn_body_states(d, "Hard-Bare", stream(0, "drawn_states"))
    for values, (lo, hi) in (([s.spine_pitch_deg for s in states], d.spine_pitch_range_deg),
                             ([s.ankle_offset_deg for s in states], d.ankle_offset_range_deg)):
        assert sorted(values) == pytest.approx(np.linspace(lo, hi, d.n_states), abs=0.005)
    other = drawn_body_states(d, "Hard-Bare", stream(1, "drawn_states"))
    assert other != states  # the draw is in the pairing of the levels
    with pytest.raises(ConfigError, match="placement"):
        dataclasses.replace(d, placement="corners")


def test_nearest_state():
    grid = np.array([[0.0, 0.0], [5.0, -5.0], [-5.0, 5.0]])
    assert nearest_state_index(grid, (4.0, -3.0)) == 1 and nearest_state_index(grid, (0.5, 0.5)) == 0


def test_a_latched_gate_decides_once_from_the_standing_steps():
    inner = Scripted(u=0.01, guess=0.0)
    gate = ValidityGate(inner, threshold_m=0.015, window=3, u_min=-0.025, u_max=0.025, latch=True)
    gate.reset(np.zeros(2))
    for _ in range(3):
        gate.record(np.zeros(2), 0.0)  # standing: the model fits
    assert gate.act(np.zeros(2)) == 0.01
    for _ in range(3):  # after the push its predictions miss: the latched gate keeps following it
        assert gate.act(np.array([0.10, 0.0])) == 0.01
    gate.reset(np.zeros(2))
    inner.guess, inner.acts = 0.05, 0
    for _ in range(3):
        gate.record(np.zeros(2), 0.0)
    assert gate.act(np.zeros(2)) == 0.0 and gate.act(np.zeros(2)) == 0.0
    assert inner.acts == 0 and gate.held_steps == 2  # held for the trajectory: the model optimises nothing


class Pulsed(Scripted):
    """Scripted, and a model whose predicted response to a command pulse is ``response``."""

    def __init__(self, u, response):
        super().__init__(u, guess=0.0)
        self.response, self.pulses = np.asarray(response, dtype=float), 0

    def pulse_response(self, s, pulse_rad):
        self.pulses += 1
        return self.response * pulse_rad / 0.005


REFERENCE = np.array([0.015, 0.023, -0.056, 0.031, 0.0, -0.01])  # m per 5 mrad, the shape of E9's


@pytest.mark.parametrize("response, holds", [(REFERENCE * 0.5, False), (np.roll(REFERENCE, 1), True),
                                             (-REFERENCE, True)])
def test_the_pulse_criterion_holds_a_model_whose_response_to_a_command_has_the_wrong_shape(response, holds):
    inner = Pulsed(u=0.01, response=response)
    gate = ValidityGate(inner, threshold_m=0.015, window=3, u_min=-0.025, u_max=0.025, latch=True,
                        pulse=PulseCheck(REFERENCE, 0.005, 0.8))
    gate.reset(np.zeros(2))
    gate.record(np.zeros(2), 0.0)  # the standing fit is perfect: only the pulse decides
    us = [gate.act(np.zeros(2)) for _ in range(4)]
    assert us == ([0.0] * 4 if holds else [0.01] * 4)
    assert inner.pulses == 1  # checked once per trajectory, at its first act
    assert gate.pulse_correlations == [pytest.approx(response_correlation(response, REFERENCE))]
    gate.reset(np.zeros(2))
    gate.act(np.zeros(2))
    assert inner.pulses == 2


def test_a_flat_response_correlates_with_nothing():
    assert response_correlation(np.zeros(6), REFERENCE) == -1.0
    assert response_correlation(REFERENCE, 2 * REFERENCE) == pytest.approx(1.0)


def test_the_controllers_pulse_response_is_its_models_rollout_difference():
    import torch

    from dpmpbkit.config import ModelParams
    from dpmpbkit.control import GradientBalanceController
    from dpmpbkit.model import DPMPB
    from dpmpbkit.robot import STATE_LAYOUT
    from dpmpbkit.robot.layout import N_STATE

    torch.manual_seed(0)
    n_s = N_STATE
    model = DPMPB(n_s, 1, ModelParams(n_pb=2, encoder_units=(16,), lstm_units=8, lstm_layers=1, decoder_units=(16,)))
    model.set_normalisation(torch.randn(50, n_s) * 0.1, torch.randn(50, 1) * 0.01)
    model.eval()
    pb = np.array([0.2, -0.1])
    c = GradientBalanceController(model, pb, PARAMS.control, STATE_LAYOUT)
    c.reset(np.zeros(2))
    s = np.zeros(n_s)
    got = c.pulse_response(s, 0.005)
    with torch.no_grad():
        u = torch.zeros(2, PARAMS.control.n_step, 1)
        u[0, 0, 0], u[1, 0, 0] = 0.005, -0.005
        preds, _ = model.rollout(torch.zeros(2, n_s), u, torch.as_tensor(pb, dtype=torch.float32)[None].expand(2, -1))
    want = (preds[0, :, 0] - preds[1, :, 0]).double().numpy() / 2
    assert np.abs(want).max() > 1e-6
    np.testing.assert_allclose(got, want, rtol=1e-3, atol=1e-7)


def _small_controller():
    import torch

    from dpmpbkit.config import ModelParams
    from dpmpbkit.control import GradientBalanceController
    from dpmpbkit.model import DPMPB
    from dpmpbkit.robot import STATE_LAYOUT
    from dpmpbkit.robot.layout import N_STATE

    torch.manual_seed(1)
    model = DPMPB(N_STATE, 1, ModelParams(n_pb=2, encoder_units=(16,), lstm_units=8, lstm_layers=1,
                                          decoder_units=(16,)))
    model.set_normalisation(torch.randn(50, N_STATE) * 0.1, torch.randn(50, 1) * 0.01)
    model.eval()
    return lambda: GradientBalanceController(model, np.array([0.2, -0.1]), PARAMS.control, STATE_LAYOUT)


def test_the_gate_checks_the_pulse_from_the_lstm_state_of_the_reference():
    """The pulse response the gate judges is the one the reference is made of: after the
    standing steps, from the LSTM state at the first state of the trajectory."""
    make = _small_controller()
    rng = np.random.default_rng(0)
    states = [rng.normal(size=make().s_mean.shape) * 0.05 for _ in range(4)]
    alone = make()
    alone.reset(np.zeros(2))
    for s in states[:3]:
        alone.record(s, 0.0)
    want = alone.pulse_response(states[3], 0.005)
    gate = ValidityGate(make(), 1.0, 3, -0.025, 0.025, latch=True, pulse=PulseCheck(want, 0.005, 0.8))
    gate.reset(np.zeros(2))
    for s in states[:3]:
        gate.record(s, 0.0)
    gate.act(states[3])
    assert gate.pulse_correlations == [pytest.approx(1.0)]


def test_a_held_model_follows_the_applied_commands_as_if_it_had_acted():
    """Holding for the trajectory, the model skips its optimisation; its LSTM state (and so
    its predictions) is what it would be had it chosen and been overruled every step."""
    make = _small_controller()
    rng = np.random.default_rng(2)
    states = [rng.normal(size=make().s_mean.shape) * 0.05 for _ in range(8)]
    held = ValidityGate(make(), 0.0, 3, -0.025, 0.025, latch=True)  # threshold 0: any error holds
    acting = ValidityGate(make(), 0.0, 3, -0.025, 0.025, latch=False)  # decides anew every step: acts, is overruled
    for gate in (held, acting):
        gate.reset(np.zeros(2))
        for s in states[:3]:
            gate.record(s, 0.0)
        assert [gate.act(s) for s in states[3:]] == [0.0] * 5 and gate.held_steps == 5
    np.testing.assert_array_equal(held.controller.predicted, acting.controller.predicted)
    for a, b in zip(held.controller.hidden, acting.controller.hidden):
        np.testing.assert_array_equal(a, b)
