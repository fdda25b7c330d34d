"""The fast controller (compiled rollout, hand-written dL/du, batched candidates) makes the
same decisions as the paper-style reference (autograd, one candidate at a time)."""

import copy
import dataclasses

import numpy as np
import pytest
import torch

from conftest import collect_with, push_with, standing
from dpmpbkit.analysis.metrics import push_metrics
from dpmpbkit.control import GradientBalanceController, ReferenceGradientController
from dpmpbkit.model import train_dpmpb
from dpmpbkit.robot import STATE_LAYOUT, TENSION


@pytest.fixture(scope="module")
def trained(params):
    p = dataclasses.replace(
        params,
        robot=dataclasses.replace(params.robot, settle_s=0.5),
        collect=dataclasses.replace(params.collect, steps_per_state=40, spine_pitch_deg=(0.0,),
                                    ankle_offset_deg=(0.0, 5.0)),
        train=dataclasses.replace(params.train, epochs=5),
        push=dataclasses.replace(params.push, standing_steps=2),
    )
    data = collect_with(p, "proposed")
    torch.set_num_threads(1)
    result = train_dpmpb(data, p.model, p.train, seed=0, progress=False)
    return p, data, result


def pair(trained):
    p, data, result = trained
    fast = GradientBalanceController(result.model, result.pb[0], p.control, STATE_LAYOUT)
    ref = ReferenceGradientController(copy.deepcopy(result.model).double(), result.pb[0], p.control, STATE_LAYOUT)
    return fast, ref


def test_gradient_agrees_with_autograd(trained):
    fast, ref = pair(trained)
    _, data, _ = trained
    rng = np.random.default_rng(0)
    for i in (3, 17, 33):
        for c in (fast, ref):
            c.reset(data.s[0, :2])
            c.record(data.s[i - 1], data.u[i - 1, 0])
            c._carry()
        s_n = (data.s[i] - fast.s_mean) / fast.s_std
        u = rng.normal(size=fast.params.n_step)
        g_fast, l_fast = fast.gradient(s_n, u)
        g_ref, l_ref = ref.gradient(s_n, u)
        assert l_fast == pytest.approx(l_ref, rel=1e-6)  # the fast controller computes in float32
        assert np.max(np.abs(g_fast - g_ref)) <= 1e-5 * np.max(np.abs(g_ref))


def test_same_decisions_as_the_reference_on_recorded_states(trained):
    fast, ref = pair(trained)
    _, data, _ = trained
    for c in (fast, ref):
        c.reset(data.s[0, :2])
    for t in range(25):
        u_fast, u_ref = fast.act(data.s[t]), ref.act(data.s[t])
        assert abs(u_fast - u_ref) <= 1e-4
        assert fast.last_loss <= fast.last_init_loss + 1e-12


def test_same_push_result_as_the_reference(trained):
    p, _, result = trained
    fast, ref = pair(trained)
    recs = [push_with(p, standing(), lambda c=c: c, 30.0, trials=1, steps=6, seed=3) for c in (fast, ref)]
    a, b = (push_metrics(r, TENSION) for r in recs)
    assert a["E_z"] == pytest.approx(b["E_z"], abs=1e-6)
    assert np.allclose(recs[0].u, recs[1].u, atol=1e-6)


def test_compiled_loss_is_the_loss(trained):
    """The compiled loss the fast controller runs is :meth:`loss` as written (also with C_f)."""
    p, data, result = trained
    layout = STATE_LAYOUT
    rng = np.random.default_rng(1)
    for c_f in (0.0, 2.0):
        params = dataclasses.replace(p.control, c_f=c_f)
        ctrl = GradientBalanceController(result.model, result.pb[0], params, layout)
        ctrl.reset(data.s[0, :2])
        preds = rng.normal(size=(9, params.n_step, data.s.shape[1])).astype(np.float32)
        u = rng.normal(size=(9, params.n_step))
        assert np.allclose(ctrl.compiled_loss(preds, u), ctrl.loss(preds.astype(np.float64), u), rtol=1e-12)


def test_the_multi_rate_controller_of_one_period_is_the_papers_controller(trained):
    from dpmpbkit.control import MultiRateController

    p, data, result = trained
    fast = GradientBalanceController(result.model, result.pb[0], p.control, STATE_LAYOUT)
    multi = MultiRateController(GradientBalanceController(result.model, result.pb[0], p.control, STATE_LAYOUT), 1)
    for c in (fast, multi):
        c.reset(np.zeros(2))
        c.record(data.s[0, 0], 0.0)
    assert [fast.act(s) for s in data.s[0, 1:8]] == [multi.act(s) for s in data.s[0, 1:8]]


def test_the_multi_rate_controller_steps_its_model_once_per_model_step_on_the_mean_command(trained):
    from dpmpbkit.control import MultiRateController

    p, data, result = trained
    inner = GradientBalanceController(result.model, result.pb[0], p.control, STATE_LAYOUT)
    multi = MultiRateController(inner, 3)
    multi.reset(np.zeros(2))
    carried = []
    real_record = inner.record
    inner.record = lambda s, u: (carried.append((np.asarray(s).copy(), u)), real_record(s, u))
    states, commands = data.s[0, :10], []
    for t, s in enumerate(states):
        commands.append(multi.act(s))
    assert len(carried) == 3  # at periods 3, 6 and 9: the blocks 0-2, 3-5 and 6-8
    for b, (s, u) in enumerate(carried):
        assert np.array_equal(s, states[3 * b]) and u == pytest.approx(np.mean(commands[3 * b:3 * b + 3]))
