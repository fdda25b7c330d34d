import copy

import numpy as np
import pytest
import torch

import dataclasses

from conftest import PARAMS
from dpmpbkit.config import ModelParams
from dpmpbkit.data import Dataset
from dpmpbkit.model import (DPMPB, OnlinePBAdapter, PBPrior, TrainedModel, TrainingDiverged, evaluate, online_adapter,
                            pb_priors, train_dpmpb)
from dpmpbkit.robot import BodyState

SMALL = ModelParams(n_pb=2, encoder_units=(32, 16), lstm_units=16, lstm_layers=2, decoder_units=(16, 32))
GAINS = (0.2, 0.5, 0.8, 1.1)


def linear_system(gain, steps, rng):
    """A damped linear system x_{t+1} = 0.7 x_t + gain * u_t (2-D state: x and a noisy copy)."""
    x, s, u = 0.0, [], []
    for _ in range(steps):
        ut = rng.uniform(-1, 1)
        s.append([x, 0.5 * x])
        u.append([ut])
        x = 0.7 * x + gain * ut
    return np.array(s), np.array(u)


def synthetic(steps=200, seed=0, gains=GAINS):
    rng = np.random.default_rng(seed)
    parts = [linear_system(g, steps, rng) for g in gains]
    s = np.concatenate([p[0] for p in parts])
    u = np.concatenate([p[1] for p in parts])
    k = np.repeat(np.arange(len(gains)), steps)
    states = [BodyState(0.0, float(g), 0.0, "Hard-Bare") for g in gains]  # the gain stands in for the offset
    none = np.zeros(len(gains), dtype=np.int64)
    return Dataset(s, u, k, k.copy(), states, none, none.copy(), "synthetic", 0.2, ("x", "half_x"))


def train_params(**changes):
    return dataclasses.replace(PARAMS.train, **changes)


def online_params(**changes):
    return dataclasses.replace(PARAMS.online, **changes)


@pytest.fixture(scope="module")
def trained():
    torch.set_num_threads(1)
    data = synthetic()
    tp = train_params(epochs=40, learning_rate=3e-3, pb_learning_rate=3e-3, batch_size=16, sequence_length=10,
                      window_stride=1, holdout_fraction=0.2, holdout_block=20, weight_decay=0.0)
    return data, tp, train_dpmpb(data, SMALL, tp, seed=0, progress=False)


def test_training_orders_the_pb_by_the_hidden_gain(trained):
    _, _, result = trained
    centred = result.pb - result.pb.mean(0)
    axis = np.linalg.svd(centred)[2][0]
    coordinate = centred @ axis
    ranks = np.argsort(np.argsort(coordinate))
    assert ranks.tolist() in ([0, 1, 2, 3], [3, 2, 1, 0])


def test_pb_helps_prediction(trained):
    data, tp, result = trained
    held = data.split(tp.holdout_fraction, tp.holdout_block)
    with_pb = evaluate(result.model, result.pb, data, held, horizon=6)
    zero_pb = evaluate(result.model, np.zeros_like(result.pb), data, held, horizon=6)
    assert with_pb["mse_1step"] < 0.5 * zero_pb["mse_1step"]
    assert with_pb["mse_1step"] < 0.05


def test_online_adapter_moves_p_from_zero_toward_the_right_state(trained):
    _, _, result = trained
    s, u = linear_system(GAINS[3], 120, np.random.default_rng(99))
    adapter = OnlinePBAdapter(result.model, np.zeros(2), online_params(n_thre=50, n_max=50, n_batch=50, n_epoch=1, learning_rate=0.05, momentum=0.9))
    start = np.linalg.norm(adapter.pb - result.pb[3])
    for st, ut in zip(s, u):
        adapter.observe(st, ut)
    end = np.linalg.norm(adapter.pb - result.pb[3])
    assert end < 0.5 * start
    assert np.argmin(np.linalg.norm(result.pb - adapter.pb, axis=1)) == 3


def test_online_update_leaves_weights_untouched_respects_thresholds_and_lowers_loss(trained):
    _, _, result = trained
    before = {k: v.clone() for k, v in result.model.state_dict().items()}
    params = online_params(n_thre=20, n_max=15, n_batch=15, n_epoch=1, learning_rate=0.05, momentum=0.9)
    adapter = OnlinePBAdapter(result.model, np.zeros(2), params)
    s, u = linear_system(GAINS[0], 60, np.random.default_rng(5))
    updated = [adapter.observe(st, ut) for st, ut in zip(s, u)]
    assert not any(updated[:20]) and all(updated[20:])  # starts once more than N_thre samples exist
    assert len(adapter.buffer) == 15  # at most N_max, the newest
    assert np.array_equal(adapter.buffer[-1][0], s[-1])
    for k, v in result.model.state_dict().items():
        assert torch.equal(v, before[k]), k
    loss_adapted = adapter.buffer_loss()
    adapter.set_pb(np.zeros(2))
    assert loss_adapted < adapter.buffer_loss()


def test_the_pb_prior_is_a_gaussian_on_the_trained_pbs(trained):
    _, _, result = trained
    prior = PBPrior.from_trained_pb(result.pb, 0.5)
    loss, grad = prior.loss_and_grad(np.asarray(result.pb, dtype=np.float64).mean(axis=0))
    assert loss == pytest.approx(0.0, abs=1e-12) and grad == pytest.approx(np.zeros(2), abs=1e-9)
    p, eps = np.array([0.3, -0.2]), 1e-6
    _, grad = prior.loss_and_grad(p)
    numeric = [(prior.loss_and_grad(p + eps * e)[0] - prior.loss_and_grad(p - eps * e)[0]) / (2 * eps) for e in np.eye(2)]
    assert grad == pytest.approx(numeric, rel=1e-5)
    assert pb_priors([result.pb], 0.0) is None  # weight 0: the paper's online p
    with pytest.raises(ValueError, match=">= 0"):
        pb_priors([result.pb], -0.1)  # not silently no prior
    with pytest.raises(ValueError, match="more trained body states than PB dimensions"):
        PBPrior.from_trained_pb(result.pb[:2], 0.5)
    with pytest.raises(ValueError, match=">= 0"):
        PBPrior.from_trained_pb(result.pb, -0.1)


def test_a_pb_prior_keeps_online_p_of_an_unseen_body_near_the_trained_pbs(trained):
    """A gain far outside the trained ones: without the prior p runs off; with it, it stays nearer the p_k."""
    _, _, result = trained
    s, u = linear_system(2.0, 120, np.random.default_rng(7))
    params = online_params(n_thre=50, n_max=50, n_batch=50, n_epoch=1, learning_rate=0.05, momentum=0.9)
    mean = np.asarray(result.pb, dtype=np.float64).mean(axis=0)
    ends = {}
    for weight in (0.0, 1.0):  # the toy's p_k lie on a line (one hidden gain): a round prior of unit precision
        prior = PBPrior(mean, np.eye(2), weight)
        adapter = online_adapter([result.model], 2, params, [prior])
        for st, ut in zip(s, u):
            adapter.observe(st, ut)
        ends[weight] = np.linalg.norm(adapter.pb - mean)
    assert ends[1.0] < 0.8 * ends[0.0]
    with pytest.raises(ValueError, match="1 models but 2 PB priors"):
        online_adapter([result.model], 2, params, [prior, prior])
    with pytest.raises(ValueError, match="makes online p diverge"):  # from the collinear p_k themselves
        online_adapter([result.model], 2, params, pb_priors([result.pb], 0.5))


def test_compiled_online_update_equals_the_autograd_one(trained):
    """The adapter on DPMPB's compiled pass gives the same p path as through autograd."""
    _, _, result = trained

    class AutogradOnly:  # the same model without rollout_engine
        def __init__(self, m):
            self.m = m
            self.s_mean, self.s_std, self.u_mean, self.u_std = m.s_mean, m.s_std, m.u_mean, m.u_std

        def forward_normalised(self, *a):
            return self.m.forward_normalised(*a)

    model = copy.deepcopy(result.model).double()
    params = online_params(n_thre=10, n_max=10, n_batch=10, n_epoch=1, learning_rate=0.05, momentum=0.9)
    fast, slow = OnlinePBAdapter(model, np.zeros(2), params), OnlinePBAdapter(AutogradOnly(model), np.zeros(2), params)
    assert fast.engine is not None and slow.engine is None
    s, u = linear_system(GAINS[1], 30, np.random.default_rng(3))
    for st, ut in zip(s, u):
        fast.observe(st, ut)
        slow.observe(st, ut)
        assert np.allclose(fast.pb, slow.pb, rtol=1e-5, atol=1e-8)  # the compiled pass is float32
    assert fast.updates == 20 and np.linalg.norm(fast.pb) > 0


def test_save_load_predicts_the_same(trained, tmp_path):
    data, tp, result = trained
    TrainedModel.from_training(result.model, "synthetic", "proposed", True, result.pb, data, 0, tp,
                               {"mse_1step": 0.1}).save(tmp_path / "m.pt")
    loaded = TrainedModel.load(tmp_path / "m.pt")
    model = loaded.model
    s = torch.as_tensor(data.s[None, :30], dtype=torch.float32)
    u = torch.as_tensor(data.u[None, :30], dtype=torch.float32)
    p = torch.as_tensor(result.pb[:1], dtype=torch.float32)
    with torch.no_grad():
        a, _ = result.model.predict_sequence(s, u, p)
        b, _ = model.predict_sequence(s, u, p)
    assert torch.equal(a, b)
    assert np.allclose(loaded.pb, result.pb) and loaded.body_states == data.body_states
    assert loaded.train_params == tp and loaded.evaluation == {"mse_1step": 0.1}
    assert np.array_equal(loaded.pb_of(BodyState(0.0, GAINS[2], 0.0, "Hard-Bare")), result.pb[2])
    assert (loaded.robot, loaded.control_period_s, loaded.state_labels) == ("synthetic", 0.2, ("x", "half_x"))
    with pytest.raises(ValueError, match="not a trained state"):  # another shoe, or another elbow, is not that state
        loaded.pb_of(BodyState(0.0, GAINS[2], 0.0, "Soft-Pink"))
    with pytest.raises(ValueError, match="not a trained state"):
        loaded.pb_of(BodyState(0.0, GAINS[2], -60.0, "Hard-Bare"))
    with pytest.raises(ValueError, match=r"trained on synthetic at a control period of 0.2 s \(5 Hz\); this run "
                                         r"drives synthetic at 0.01 s \(100 Hz\)"):
        TrainedModel.load(tmp_path / "m.pt", "synthetic", 0.01)
    with pytest.raises(ValueError, match="trained on synthetic .* this run drives humanoid"):
        TrainedModel.load(tmp_path / "m.pt", "humanoid", 0.2)


def test_shapes_and_normalisation_round_trip():
    model = DPMPB(26, 1, PARAMS.model)
    s = torch.randn(100, 26) * 5 + 3
    u = torch.randn(100, 1) * 0.1
    model.set_normalisation(s, u)
    assert torch.allclose(model.denormalise_s(model.normalise_s(s)), s, atol=1e-5)
    assert torch.allclose(model.normalise_s(s).mean(0), torch.zeros(26), atol=1e-5)
    nxt, hidden = model.step(s[:4], u[:4], torch.zeros(4, 2))
    assert nxt.shape == (4, 26) and hidden[0].shape == (2, 4, 30)
    preds, _ = model.rollout(s[:4], u[:24].reshape(4, 6, 1), torch.zeros(4, 2))
    assert preds.shape == (4, 6, 26)
    # the paper's layer sizes
    linears = [m for m in model.modules() if isinstance(m, torch.nn.Linear)]
    assert [l.out_features for l in linears] == [200, 100, 30, 30, 100, 200, 26]
    assert linears[0].in_features == 26 + 1 + 2 and model.lstm.hidden_size == 30 and model.lstm.num_layers == 2


def test_same_seed_same_model():
    data = synthetic(steps=60)
    tp = train_params(epochs=3, learning_rate=1e-3, batch_size=8, sequence_length=8, window_stride=5)
    a = train_dpmpb(data, SMALL, tp, seed=1, progress=False)
    b = train_dpmpb(data, SMALL, tp, seed=1, progress=False)
    assert np.array_equal(a.pb, b.pb)
    for (k, v), w in zip(a.model.state_dict().items(), b.model.state_dict().values()):
        assert torch.equal(v, w), k


def test_nan_in_training_is_a_clear_error():
    data = synthetic(steps=60)
    data.s[10, 0] = np.nan
    with pytest.raises(TrainingDiverged, match="epoch 1"):
        train_dpmpb(data, SMALL, train_params(epochs=2, sequence_length=8), seed=0, progress=False)


def test_open_loop_term_is_the_mse_of_the_model_fed_its_own_predictions():
    from dpmpbkit.model.training import _loss_with_open_loop

    torch.manual_seed(0)
    data = synthetic(steps=40)
    model = DPMPB(2, 1, SMALL)
    s, u = torch.as_tensor(data.s, dtype=torch.float32), torch.as_tensor(data.u, dtype=torch.float32)
    model.set_normalisation(s, u)
    s_n, u_n = model.normalise_s(s)[None, :11], model.normalise_u(u)[None, :11]
    p = torch.tensor([[0.3, -0.2]])
    with torch.no_grad():
        pred, _ = model.forward_normalised(s_n[:, :-1], u_n[:, :-1], p)
        one_step = torch.mean((pred - s_n[:, 1:]) ** 2)
        _, hidden = model.predict_sequence(s[None, :6], u[None, :6], p)  # the first L - H = 6 steps
        rolled, _ = model.rollout(s[None, 6], u[None, 6:10], p, hidden)  # H = 4 steps open loop
        open_loop = torch.mean((model.normalise_s(rolled) - s_n[:, 7:11]) ** 2)
        total = _loss_with_open_loop(model, s_n, u_n, p, 4)
    assert float(open_loop) > 1e-3  # an untrained model's rollout is off: the term is not vacuous
    assert torch.allclose(total, one_step + open_loop, rtol=1e-5, atol=1e-7)


def test_open_loop_training_lowers_the_open_loop_error(trained):
    data, tp, plain = trained
    ours = train_dpmpb(data, SMALL, tp, seed=0, open_loop_steps=6, progress=False)
    held = data.split(tp.holdout_fraction, tp.holdout_block)
    assert not np.array_equal(plain.pb, ours.pb)
    e_plain = evaluate(plain.model, plain.pb, data, held, 6)["mse_6step"]
    e_ours = evaluate(ours.model, ours.pb, data, held, 6)["mse_6step"]
    assert e_ours < e_plain
