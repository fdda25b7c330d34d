"""``python -m dpmpbkit bench train``: where one training step of DPMPB spends its time.

One step of :func:`dpmpbkit.model.train_dpmpb` on a window batch of the pipeline's data (or
a short collection when the pipeline has not run), one thread, split into the forward pass
(the teacher-forced prediction; with ``open_loop_steps``, also the open-loop rollout), the
backward pass and AdamW; and the multiply-adds of one step, so that the time can be read
against what the core could do (issue: training at the speed of the hardware).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np


def forward_macs(model) -> int:
    """Multiply-adds of one forward step of one sample (FC layers and the LSTM's gates)."""
    from torch import nn

    macs = sum(m.in_features * m.out_features for m in model.modules() if isinstance(m, nn.Linear))
    lstm = model.lstm
    for layer in range(lstm.num_layers):
        inputs = lstm.input_size if layer == 0 else lstm.hidden_size
        macs += 4 * lstm.hidden_size * (inputs + lstm.hidden_size)
    return macs


def _data(params):
    from .data import Dataset

    path = Path("data/collect/proposed.npz")
    if path.exists():
        return Dataset.load(path), str(path)
    from .loops import collect
    from .robot import humanoid_kind, sim_body_states

    return (collect("proposed", sim_body_states(params.collect)[:2], humanoid_kind(params.robot, params.shoes),
                    params.collect, params.seed, 0, progress=False), "a short collection (2 body states)")


def bench_train_step(params, steps: int = 150, data=None) -> dict:
    """Median ms of each part of one training step, for a run without and with the open-loop term
    (on ``data``, default the pipeline's Proposed collection)."""
    import torch

    from .model.dpmpb import DPMPB
    from .model.training import _loss_with_open_loop, _windows

    torch.set_num_threads(1)  # as the training stage runs
    data, source = _data(params) if data is None else (data, "given")
    tp = params.train
    s = torch.as_tensor(data.s, dtype=torch.float32)
    u = torch.as_tensor(data.u, dtype=torch.float32)
    model = DPMPB(s.shape[1], u.shape[1], params.model)
    model.set_normalisation(s, u)
    s_n, u_n = model.normalise_s(s), model.normalise_u(u)
    pb = torch.zeros(data.n_states, params.model.n_pb, requires_grad=True)
    opt = torch.optim.AdamW([{"params": list(model.parameters()), "lr": tp.learning_rate, "weight_decay": 0.0},
                             {"params": [pb], "lr": tp.pb_learning_rate, "weight_decay": 0.0}])
    held = data.split(tp.holdout_fraction, tp.holdout_block)
    starts = torch.as_tensor(_windows(data.segments(~held), tp.sequence_length, tp.window_stride))
    offsets = torch.arange(tp.sequence_length + 1)
    k_idx = torch.as_tensor(data.state_index)
    gen = torch.Generator().manual_seed(0)
    open_loop = max([r.open_loop_steps for r in params.train_runs.values()], default=0)
    out = {"data": source, "batch": tp.batch_size, "sequence_length": tp.sequence_length,
           "forward_macs_per_sample_step": forward_macs(model), "runs": {}}
    for name, steps_ol in (("plain", 0), (f"open_loop_{open_loop}", open_loop)):
        parts = []
        for i in range(steps + 20):
            idx = starts[torch.randint(len(starts), (tp.batch_size,), generator=gen)][:, None] + offsets
            t0 = time.perf_counter()
            if steps_ol:
                loss = _loss_with_open_loop(model, s_n[idx], u_n[idx], pb[k_idx[idx[:, 0]]], steps_ol)
            else:
                pred, _ = model.forward_normalised(s_n[idx[:, :-1]], u_n[idx[:, :-1]], pb[k_idx[idx[:, 0]]])
                loss = torch.mean((pred - s_n[idx[:, 1:]]) ** 2)
            t1 = time.perf_counter()
            opt.zero_grad()
            loss.backward()
            t2 = time.perf_counter()
            opt.step()
            loss.item()
            t3 = time.perf_counter()
            if i >= 20:  # after the warm-up
                parts.append((t1 - t0, t2 - t1, t3 - t2))
        ms = np.median(np.array(parts), axis=0) * 1e3
        sample_steps = tp.batch_size * (tp.sequence_length + steps_ol)
        macs = 3 * out["forward_macs_per_sample_step"] * sample_steps  # forward + backward (about twice the forward)
        out["runs"][name] = {"forward_ms": float(ms[0]), "backward_ms": float(ms[1]), "adamw_ms": float(ms[2]),
                             "step_ms": float(ms.sum()), "gflops": float(2 * macs / (ms.sum() * 1e-3) / 1e9)}
    return out


def print_train_step(params) -> dict:
    """Print :func:`bench_train_step`'s figures; return them."""
    r = bench_train_step(params)
    print(f"one DPMPB training step, one thread (batch {r['batch']} windows x {r['sequence_length']} steps; "
          f"{r['forward_macs_per_sample_step'] / 1e3:.0f} k multiply-adds per sample and step forward; "
          f"data: {r['data']})")
    for name, m in r["runs"].items():
        print(f"  {name:<16} forward {m['forward_ms']:6.2f} ms, backward {m['backward_ms']:6.2f} ms, "
              f"AdamW {m['adamw_ms']:5.2f} ms: {m['step_ms']:6.2f} ms a step ({m['gflops']:.1f} GFLOP/s)")
    return r
