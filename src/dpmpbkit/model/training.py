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
    ``open_loop_steps`` > 0 adds the open-loop term (ours, module docstring)."""
    from tqdm import tqdm  # text bars (CLI); notebooks pass progress=False

    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    held = data.split(train_params.holdout_fraction, train_params.holdout_block)
    train_runs = data.segments(~held)
    L = train_params.sequence_length
    starts = _windows(train_runs, L, train_params.window_stride)
    if len(starts) == 0:
        raise ValueError(f"no training window of {L + 1} samples inside one segment; lower train.sequence_length")

    s = torch.as_tensor(data.s, dtype=torch.float32)
    u = torch.as_tensor(data.u, dtype=torch.float32)
    k_idx = torch.as_tensor(data.state_index, dtype=torch.long)
    model = DPMPB(s.shape[1], u.shape[1], model_params)
    train_mask = torch.as_tensor(~held)
    model.set_normalisation(s[train_mask], u[train_mask])
    s_n, u_n = model.normalise_s(s), model.normalise_u(u)
    pb = torch.zeros(data.n_states, model_params.n_pb, requires_grad=learn_pb)
    # Decoupled weight decay (AdamW) on W only; p has its own learning rate and no decay.
    groups = [{"params": list(model.parameters()), "lr": train_params.learning_rate,
               "weight_decay": train_params.weight_decay}]
    if learn_pb:
        groups.append({"params": [pb], "lr": train_params.pb_learning_rate, "weight_decay": 0.0})
    opt = torch.optim.AdamW(groups)
    offsets = torch.arange(L + 1)
    starts_t = torch.as_tensor(starts)
    held_starts = torch.as_tensor(_windows(data.segments(held), L, L))
    curve = []
    bar = tqdm(range(train_params.epochs), desc="train", disable=not progress)
    for epoch in bar:
        order = starts_t[torch.randperm(len(starts_t), generator=gen)]
        total, count = 0.0, 0
        for b in range(0, len(order), train_params.batch_size):
            idx = order[b : b + train_params.batch_size, None] + offsets  # (B, L + 1)
            if open_loop_steps:
                loss = _loss_with_open_loop(model, s_n[idx], u_n[idx], pb[k_idx[idx[:, 0]]], open_loop_steps)
            else:
                pred, _ = model.forward_normalised(s_n[idx[:, :-1]], u_n[idx[:, :-1]], pb[k_idx[idx[:, 0]]])
                loss = torch.mean((pred - s_n[idx[:, 1:]]) ** 2)
            if not torch.isfinite(loss):
                raise TrainingDiverged(
                    f"training loss became {loss.item()} at epoch {epoch + 1}; lower train.learning_rate"
                )
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
            count += len(idx)
        row = {"epoch": epoch + 1, "train_mse": total / count}
        if len(held_starts):
            with torch.no_grad():
                idx = held_starts[:, None] + offsets
                pred, _ = model.forward_normalised(s_n[idx[:, :-1]], u_n[idx[:, :-1]], pb[k_idx[idx[:, 0]]])
                row["holdout_mse"] = torch.mean((pred - s_n[idx[:, 1:]]) ** 2).item()
        curve.append(row)
        bar.set_postfix(mse=f"{total / count:.4f}")
    model.eval()
    return TrainResult(model, pb.detach().numpy().copy(), curve)


@torch.no_grad()
def evaluate(model: DPMPB, pb: np.ndarray, data: Dataset, held: np.ndarray, horizon: int) -> dict:
    """1-step (teacher-forced) and ``horizon``-step open-loop MSE on the transitions inside ``held``
    (a mask, e.g. ``data.split(...)``), in normalised units.

    The LSTM state is carried along each real segment from its start, so a held-out
    prediction sees the true past, as a controller on the robot would.
    """
    s = torch.as_tensor(data.s, dtype=torch.float32)
    u = torch.as_tensor(data.u, dtype=torch.float32)
    pb_t = torch.as_tensor(pb, dtype=torch.float32)
    err1, errn = [], []
    for run in data.segments():
        if not held[run].any():
            continue
        p = pb_t[data.state_index[run[0]]][None]
        hidden = model.initial_hidden(1)
        for j, i in enumerate(run[:-1]):
            if held[i] and held[run[j + 1]]:
                target = model.normalise_s(s[run[j + 1]])
                if j + horizon < len(run):
                    preds, _ = model.rollout(s[i][None], u[run[j : j + horizon]][None], p, hidden)
                    truth = model.normalise_s(s[run[j + 1 : j + 1 + horizon]])
                    errn.append(torch.mean((model.normalise_s(preds[0]) - truth) ** 2).item())
                nxt, hidden = model.step(s[i][None], u[i][None], p, hidden)
                err1.append(torch.mean((model.normalise_s(nxt[0]) - target) ** 2).item())
            else:
                _, hidden = model.step(s[i][None], u[i][None], p, hidden)
    return {
        "mse_1step": float(np.mean(err1)) if err1 else math.nan,
        f"mse_{horizon}step": float(np.mean(errn)) if errn else math.nan,
    }
