"""Training of DPMPB: the weights W and one parametric bias p_k per body state, together.

Paper section II-C: every p_k starts at 0 and is optimised with W by the mean squared
error of next-state prediction (Adam). Ours (``open_loop_steps`` = H > 0): the loss adds
the mean squared error of an H-step open-loop rollout (the model fed its own predictions
and the recorded commands) over the last H steps of each window, the prediction the
balance controller optimises through. Interleaved blocks (``holdout_fraction`` of
every body state's samples) are held out for evaluation. Training works on windows of
``sequence_length`` transitions that never cross a segment boundary (a reset).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import torch

from ..config import ModelParams, TrainParams
from ..data import Dataset
from .dpmpb import DPMPB


class TrainingDiverged(RuntimeError):
    """The loss became NaN or infinite."""


@dataclass
class TrainResult:
    model: DPMPB
    pb: np.ndarray  # (K, N_p), the trained p_k
    curve: list[dict] = field(default_factory=list)  # one row per epoch


def _windows(runs: list[np.ndarray], length: int, stride: int) -> np.ndarray:
    """Start indices of windows of ``length + 1`` samples inside one run, every ``stride`` steps."""
    starts = [r[0] + np.arange(0, len(r) - length, stride) for r in runs if len(r) > length]
    return np.concatenate(starts) if starts else np.zeros(0, dtype=np.int64)


def _loss_with_open_loop(model: DPMPB, s_n, u_n, p, steps: int):
    """1-step teacher-forced MSE over windows s_n (B, L + 1, N_s), u_n (B, L + 1, N_u), plus the
    MSE of a ``steps``-step open-loop rollout from step L - steps with the recorded commands."""
    length = s_n.shape[1] - 1
    start = length - steps
    pred_a, hidden = model.forward_normalised(s_n[:, :start], u_n[:, :start], p)
    pred_b, _ = model.forward_normalised(s_n[:, start:length], u_n[:, start:length], p, hidden)
    loss = torch.mean((torch.cat([pred_a, pred_b], dim=1) - s_n[:, 1:]) ** 2)
    x, rollout = s_n[:, start], []
    for k in range(steps):
        y, hidden = model.forward_normalised(x[:, None], u_n[:, start + k, None], p, hidden)
        x = y[:, 0]
        rollout.append(x)
    return loss + torch.mean((torch.stack(rollout, dim=1) - s_n[:, start + 1:]) ** 2)


class AutogradStep:
    """One step of :func:`train_dpmpb` in PyTorch (autograd and torch.optim.AdamW): the reference
    the compiled trainer (:class:`dpmpbkit.model.compiled_training.CompiledStep`) is checked against."""

    def __init__(self, model: DPMPB, pb: np.ndarray, learn_pb: bool, learning_rate: float, pb_learning_rate: float,
                 weight_decay: float):
        self.model = model
        self.pb_t = torch.tensor(pb, dtype=torch.float32, requires_grad=learn_pb)
        # Decoupled weight decay (AdamW) on W only; p has its own learning rate and no decay.
        groups = [{"params": list(model.parameters()), "lr": learning_rate, "weight_decay": weight_decay}]
        if learn_pb:
            groups.append({"params": [self.pb_t], "lr": pb_learning_rate, "weight_decay": 0.0})
        self.opt = torch.optim.AdamW(groups)

    @property
    def pb(self) -> np.ndarray:
        return self.pb_t.detach().numpy()

    def loss(self, s_win, u_win, p_win, steps: int):
        s_win, u_win = torch.as_tensor(s_win), torch.as_tensor(u_win)
        if steps:
            return _loss_with_open_loop(self.model, s_win, u_win, p_win, steps)
        pred, _ = self.model.forward_normalised(s_win[:, :-1], u_win[:, :-1], p_win)
        return torch.mean((pred - s_win[:, 1:]) ** 2)

    def step(self, s_win, u_win, state_of_window: np.ndarray, steps: int) -> float:
        loss = self.loss(s_win, u_win, self.pb_t[torch.as_tensor(state_of_window)], steps)
        if torch.isfinite(loss):
            self.opt.zero_grad()
            loss.backward()
            self.opt.step()
        return loss.item()

    @torch.no_grad()
    def holdout_mse(self, s_win, u_win, state_of_window: np.ndarray) -> float:
        return self.loss(s_win, u_win, self.pb_t[torch.as_tensor(state_of_window)], 0).item()

    def finish(self) -> None:
        """Leave the trained W in ``self.model`` (it is trained in place)."""


def training_step(trainer: str, model: DPMPB, pb: np.ndarray, learn_pb: bool, train_params: TrainParams):
    """The step object of ``trainer`` ("compiled" or "autograd", ``train.trainer``) for ``model``
    and the initial p_k ``pb``: ``.step(s_win, u_win, state_of_window, steps) -> loss``,
    ``.holdout_mse(...)``, ``.pb``, ``.finish()`` (W into ``model``)."""
    args = (model, pb, learn_pb, train_params.learning_rate, train_params.pb_learning_rate, train_params.weight_decay)
    if trainer == "autograd":
        return AutogradStep(*args)
    from .compiled_training import CompiledStep

    return CompiledStep(*args)


def train_dpmpb(
    data: Dataset,
    model_params: ModelParams,
    train_params: TrainParams,
    seed: int,
    learn_pb: bool = True,
    open_loop_steps: int = 0,
    progress: bool = True,
) -> TrainResult:
    """Train a DPMPB on ``data``; with ``learn_pb=False`` every p stays 0 (the no-PB baseline);
    ``open_loop_steps`` > 0 adds the open-loop term (ours, module docstring). ``train.trainer``
    chooses the compiled kernels or PyTorch's autograd for the same loss and AdamW."""
    from tqdm import tqdm  # text bars (CLI); notebooks pass progress=False

    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    held = data.split(train_params.holdout_fraction, train_params.holdout_block)
    train_runs = data.segments(~held)
    L = train_params.sequence_length
    starts = _windows(train_runs, L, train_params.window_stride)
    if len(starts) == 0:
        raise ValueError(f"no training window of {L + 1} samples inside one segment; lower train.sequence_length")
    if open_loop_steps >= L:
        raise ValueError(f"open_loop_steps {open_loop_steps} must be below train.sequence_length {L}")

    s = torch.as_tensor(data.s, dtype=torch.float32)
    u = torch.as_tensor(data.u, dtype=torch.float32)
    model = DPMPB(s.shape[1], u.shape[1], model_params)
    train_mask = torch.as_tensor(~held)
    model.set_normalisation(s[train_mask], u[train_mask])
    s_n, u_n = model.normalise_s(s).numpy(), model.normalise_u(u).numpy()
    k_idx = np.asarray(data.state_index)
    trainer = training_step(train_params.trainer, model, np.zeros((data.n_states, model_params.n_pb)), learn_pb,
                            train_params)
    offsets = np.arange(L + 1)
    starts_t = torch.as_tensor(starts)
    held_idx = _windows(data.segments(held), L, L)[:, None] + offsets
    curve = []
    bar = tqdm(range(train_params.epochs), desc="train", disable=not progress)
    for epoch in bar:
        order = starts_t[torch.randperm(len(starts_t), generator=gen)].numpy()
        total, count = 0.0, 0
        for b in range(0, len(order), train_params.batch_size):
            idx = order[b : b + train_params.batch_size, None] + offsets  # (B, L + 1)
            loss = trainer.step(s_n[idx], u_n[idx], k_idx[idx[:, 0]], open_loop_steps)
            if not math.isfinite(loss):
                raise TrainingDiverged(f"training loss became {loss} at epoch {epoch + 1}; lower train.learning_rate")
            total += loss * len(idx)
            count += len(idx)
        row = {"epoch": epoch + 1, "train_mse": total / count}
        if len(held_idx):
            row["holdout_mse"] = trainer.holdout_mse(s_n[held_idx], u_n[held_idx], k_idx[held_idx[:, 0]])
        curve.append(row)
        bar.set_postfix(mse=f"{total / count:.4f}")
    trainer.finish()
    model.eval()
    return TrainResult(model, np.array(trainer.pb, dtype=np.float32), curve)


def evaluate(model: DPMPB, pb: np.ndarray, data: Dataset, held: np.ndarray, horizon: int) -> dict:
    """1-step (teacher-forced) and ``horizon``-step open-loop MSE on the transitions inside ``held``
    (a mask, e.g. ``data.split(...)``), in normalised units.

    The LSTM state is carried along each real segment from its start, so a held-out
    prediction sees the true past, as a controller on the robot would. Runs in the model's
    compiled rollout engine (the function of :meth:`DPMPB.step` and :meth:`DPMPB.rollout`).
    """
    engine = model.rollout_engine()
    with torch.no_grad():
        s_n = model.normalise_s(torch.as_tensor(data.s, dtype=torch.float32)).numpy()
        u_n = model.normalise_u(torch.as_tensor(data.u, dtype=torch.float32)).numpy()[:, 0]
    err1, errn = [], []
    for run in data.segments():
        if not held[run].any():
            continue
        p = np.asarray(pb[data.state_index[run[0]]], dtype=np.float32)
        hidden = engine.initial_hidden()
        for j, i in enumerate(run[:-1]):
            if held[i] and held[run[j + 1]]:
                if j + horizon < len(run):
                    preds, _ = engine.rollout(s_n[i], hidden, u_n[run[j : j + horizon]][None], p)
                    errn.append(float(np.mean((preds[0] - s_n[run[j + 1 : j + 1 + horizon]]) ** 2)))
                nxt, hidden = engine.step(s_n[i], u_n[i], p, hidden)
                err1.append(float(np.mean((nxt - s_n[run[j + 1]]) ** 2)))
            else:
                _, hidden = engine.step(s_n[i], u_n[i], p, hidden)
    return {
        "mse_1step": float(np.mean(err1)) if err1 else math.nan,
        f"mse_{horizon}step": float(np.mean(errn)) if errn else math.nan,
    }
