"""``python -m dpmpbkit bench train``: where one training step of DPMPB spends its time, with
PyTorch's autograd and with the compiled trainer, side by side.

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


def _time_parts(trainer, name: str, s_win, u_win, k_win, steps: int) -> tuple[float, ...]:
    """Seconds of (forward, backward, AdamW) of one step of ``trainer`` (compiled: forward and
    backward are one kernel call, reported as the backward with forward 0)."""
    import torch

    t0 = time.perf_counter()
    if name == "autograd":
        loss = trainer.loss(s_win, u_win, trainer.pb_t[torch.as_tensor(k_win)], steps)
        t1 = time.perf_counter()
        trainer.opt.zero_grad()
        loss.backward()
        t2 = time.perf_counter()
        trainer.opt.step()
        loss.item()
    else:
        t1 = t0
        trainer.loss_and_gradient(s_win, u_win, trainer.pb[k_win], steps)
        t2 = time.perf_counter()
        trainer.update(k_win)
    return t1 - t0, t2 - t1, time.perf_counter() - t2


def _products(step, batch: int, length: int) -> tuple[list, list]:
    """The matrix products of one plain compiled step, on random arrays of their shapes: (x, w, y)
    of y += x @ w (forward: every layer over the B x L rows, the LSTM's recurrent part per time
    step; backward: each input's gradient) and (x, g, dw) of dw += x^T @ g (each weight's gradient)."""
    rng = np.random.default_rng(0)
    rand = lambda *shape: rng.random(shape, dtype=np.float32)  # noqa: E731
    rows = batch * length
    nn, tn = [], []
    for w in [w for k in ("enc_w", "wih", "dec_w") for w in step.w[k]]:
        x, g = rand(rows, w.shape[0]), rand(rows, w.shape[1])
        nn += [(x, w, np.zeros_like(g)), (g, np.ascontiguousarray(w.T), np.zeros_like(x))]
        tn.append((x, g, np.zeros_like(w)))
    for w in step.w["whh"]:  # per time step: h @ W_hh forward, da @ W_hh^T backward; the gradient over all rows
        h, da, w_t = rand(batch, w.shape[0]), rand(batch, w.shape[1]), np.ascontiguousarray(w.T)
        nn += [(h, w, np.zeros_like(da)), (da, w_t, np.zeros_like(h))] * length
        tn.append((rand(rows, w.shape[0]), rand(rows, w.shape[1]), np.zeros_like(w)))
    return nn, tn


def products_timer(step, batch: int, length: int):
    """A function that runs only the matrix products one plain compiled step does (:func:`_products`)
    and returns its seconds, by the same kernels, all in one compiled call: the floor that the rest
    of a step (tanh, the gates, AdamW, Python) sits on."""
    from numba import njit
    from numba.typed import List

    from .model.kernels import _accumulate
    from .model.train_kernels import _accumulate_tn

    @njit(cache=False)
    def run(nn_a, nn_b, nn_c, tn_a, tn_b, tn_c):
        for i in range(len(nn_a)):
            _accumulate(nn_a[i], nn_b[i], nn_c[i])
        for i in range(len(tn_a)):
            _accumulate_tn(tn_a[i], tn_b[i], tn_c[i])

    lists = [List(t[i] for t in group) for group in _products(step, batch, length) for i in range(3)]
    run(*lists)  # compiles

    def seconds() -> float:
        t0 = time.perf_counter()
        run(*lists)
        return time.perf_counter() - t0
    return seconds


def blas_products_timer(step, batch: int, length: int):
    """As :func:`products_timer`, the same products through numpy's BLAS (one thread, each product
    written, not added, one call each): what a trainer built on BLAS would pay for them."""
    from threadpoolctl import threadpool_limits

    nn, tn = _products(step, batch, length)
    tn = [(np.asarray(x).T, g, dw) for x, g, dw in tn]

    def seconds() -> float:
        with threadpool_limits(1):
            t0 = time.perf_counter()
            for x, w, y in nn + tn:
                np.matmul(x, w, out=y)
            return time.perf_counter() - t0
    return seconds


def core_gemm_gflops(size: int = 1024, repeats: int = 3) -> float:
    """GFLOP/s of a float32 (size x size) @ (size x size) product on one thread, the best of
    numpy's BLAS and PyTorch's (MKL), median of ``repeats``: what one core does at its best, the
    ceiling of any trainer's matrix products (a training step's are far smaller)."""
    import torch
    from threadpoolctl import threadpool_limits

    rng = np.random.default_rng(0)
    a, b = rng.random((size, size), dtype=np.float32), rng.random((size, size), dtype=np.float32)
    c = np.empty_like(a)
    ta, tb, tc = torch.from_numpy(a), torch.from_numpy(b), torch.from_numpy(c)
    best = 0.0
    with threadpool_limits(1):
        for product in (lambda: np.matmul(a, b, out=c), lambda: torch.mm(ta, tb, out=tc)):
            product()  # warm
            times = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                product()
                times.append(time.perf_counter() - t0)
            best = max(best, 2 * size ** 3 / float(np.median(times)) / 1e9)
    return best


def least_macs(model) -> int:
    """Multiply-adds per sample and step that any trainer of this loss must do: the forward pass,
    every weight's gradient, and every layer's input gradient but the input layer's (whose
    inputs are data; only p's few columns need it, left out here): a lower bound."""
    first = next(m for m in model.encoder.modules() if hasattr(m, "in_features"))
    return 3 * forward_macs(model) - first.in_features * first.out_features


BLOCK = 25  # steps of one trainer before the other's: each runs as in training, warm, and a drift hits both


def bench_train_step(params, steps: int = 150, data=None) -> dict:
    """Median ms of each part of one training step, today's autograd trainer and the compiled one
    side by side (in alternate blocks of the same batches, so that a change of the machine's speed hits both), for a
    run without and with the open-loop term (on ``data``, default the pipeline's Proposed collection)."""
    import torch

    from .model.dpmpb import DPMPB
    from .model.training import _windows, training_step

    torch.set_num_threads(1)  # as the training stage runs
    data, source = _data(params) if data is None else (data, "given")
    tp = params.train
    s = torch.as_tensor(data.s, dtype=torch.float32)
    u = torch.as_tensor(data.u, dtype=torch.float32)
    torch.manual_seed(0)
    model = DPMPB(s.shape[1], u.shape[1], params.model)
    model.set_normalisation(s, u)
    s_n, u_n = model.normalise_s(s).numpy(), model.normalise_u(u).numpy()
    pb = np.zeros((data.n_states, params.model.n_pb))
    trainers = {name: training_step(name, model, pb, True, tp) for name in ("autograd", "compiled")}
    held = data.split(tp.holdout_fraction, tp.holdout_block)
    starts = _windows(data.segments(~held), tp.sequence_length, tp.window_stride)
    offsets = np.arange(tp.sequence_length + 1)
    k_idx = np.asarray(data.state_index)
    rng = np.random.default_rng(0)
    open_loop = max([r.open_loop_steps for r in params.train_runs.values()], default=0)
    out = {"data": source, "batch": tp.batch_size, "sequence_length": tp.sequence_length,
           "forward_macs_per_sample_step": forward_macs(model), "runs": {}}
    # between the blocks, the products alone and the core's GEMM peak: a change of the machine's speed hits them too
    products_alone, peaks = products_timer(trainers["compiled"], tp.batch_size, tp.sequence_length), []
    by_blas = blas_products_timer(trainers["compiled"], tp.batch_size, tp.sequence_length)
    product_s: list[float] = []
    blas_s: list[float] = []
    for run, steps_ol in (("plain", 0), (f"open_loop_{open_loop}", open_loop)):
        parts: dict[str, list] = {name: [] for name in trainers}
        for block in range(-1, -(-steps // BLOCK)):  # block -1: the warm-up
            peaks.append(core_gemm_gflops())
            product_s += [products_alone() for _ in range(3)]
            blas_s += [by_blas() for _ in range(3)]
            batches = [starts[rng.integers(len(starts), size=tp.batch_size)][:, None] + offsets for _ in range(BLOCK)]
            for name, trainer in trainers.items():
                for idx in batches:
                    t = _time_parts(trainer, name, s_n[idx], u_n[idx], k_idx[idx[:, 0]], steps_ol)
                    if block >= 0:
                        parts[name].append(t)
        sample_steps = tp.batch_size * (tp.sequence_length + steps_ol)
        macs = 3 * out["forward_macs_per_sample_step"] * sample_steps  # forward + backward (about twice the forward)
        out["runs"][run] = {}
        for name, times in parts.items():
            ms = np.median(np.array(times), axis=0) * 1e3
            step_ms = float(np.median(np.sum(times, axis=1)) * 1e3)
            out["runs"][run][name] = {"forward_ms": float(ms[0]), "backward_ms": float(ms[1]), "adamw_ms": float(ms[2]),
                                      "step_ms": step_ms, "gflops": float(2 * macs / (step_ms * 1e-3) / 1e9)}
        out["runs"][run]["speedup"] = out["runs"][run]["autograd"]["step_ms"] / out["runs"][run]["compiled"]["step_ms"]
    products = float(np.median(product_s) * 1e3)
    plain = out["runs"]["plain"]
    flop = 2 * 3 * out["forward_macs_per_sample_step"] * tp.batch_size * tp.sequence_length  # a plain step's
    target_ms = plain["autograd"]["step_ms"] / 5
    out["products"] = {"plain_ms": products, "gflops": flop / (products * 1e-3) / 1e9,
                       "speedup_bound": plain["autograd"]["step_ms"] / products,
                       "target_ms": target_ms, "target_gflops": flop / (target_ms * 1e-3) / 1e9}
    peak = float(np.median(peaks))
    least_ms = 2 * least_macs(model) * tp.batch_size * tp.sequence_length / (peak * 1e9) * 1e3
    blas_ms = float(np.median(blas_s) * 1e3)
    out["core"] = {"gemm_gflops": peak, "least_plain_ms": least_ms, "blas_products_ms": blas_ms,
                   "blas_speedup_bound": plain["autograd"]["step_ms"] / blas_ms,
                   "speedup_bound": plain["autograd"]["step_ms"] / least_ms,
                   "target_over_peak": out["products"]["target_gflops"] / peak}
    return out


def print_train_step(params) -> dict:
    """Print :func:`bench_train_step`'s figures; return them."""
    r = bench_train_step(params)
    print(f"one DPMPB training step, one thread (batch {r['batch']} windows x {r['sequence_length']} steps; "
          f"{r['forward_macs_per_sample_step'] / 1e3:.0f} k multiply-adds per sample and step forward; "
          f"data: {r['data']}); autograd and compiled in alternate blocks of {BLOCK} steps")
    for run, by in r["runs"].items():
        for name in ("autograd", "compiled"):
            m = by[name]
            print(f"  {run:<12} {name:<9} forward {m['forward_ms']:6.2f} ms, backward {m['backward_ms']:6.2f} ms, "
                  f"AdamW {m['adamw_ms']:5.2f} ms: {m['step_ms']:6.2f} ms a step ({1e3 / m['step_ms']:5.0f} steps/s, "
                  f"{m['gflops']:.1f} GFLOP/s)")
        print(f"  {run:<12} compiled / autograd: {by['speedup']:.2f} x faster")
    q = r["products"]
    print(f"  the matrix products alone of a plain step: {q['plain_ms']:.2f} ms ({q['gflops']:.0f} GFLOP/s); 5 x autograd "
          f"would be {q['target_ms']:.2f} ms a step ({q['target_gflops']:.0f} GFLOP/s); products-only bound "
          f"{q['speedup_bound']:.2f} x")
    c = r["core"]
    print(f"  this core's float32 GEMM peak (1024^3, one thread, best of numpy's BLAS and PyTorch's): "
          f"{c['gemm_gflops']:.0f} GFLOP/s; at that rate a plain step's least work takes {c['least_plain_ms']:.2f} ms: "
          f"at most {c['speedup_bound']:.2f} x the autograd step on one core (5 x needs "
          f"{c['target_over_peak']:.2f} x the peak)")
    print(f"  the same products through numpy's BLAS: {c['blas_products_ms']:.2f} ms, so a BLAS-built step could be at "
          f"most {c['blas_speedup_bound']:.2f} x the autograd step")
    return r
