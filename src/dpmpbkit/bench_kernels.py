"""``python -m dpmpbkit bench kernels``: the ideas inside the compiled rollout, each against
what it replaced: the matrix products of one 9-candidate rollout by BLAS (float64, float32)
and by the hand-written kernel, and tanh by libm and by the rational function. One thread
(``dpmpbkit.bench`` sets it before numpy loads)."""

from __future__ import annotations

import time

import numpy as np


def bench_kernels(params, repeats: int = 300) -> dict:
    """Microseconds of the products of one rollout (9 candidates x N_step steps at the paper's
    sizes) and of tanh over as many numbers as that rollout's layers produce."""
    from numba import njit

    from .model import DPMPB, RolloutEngine
    from .model import kernels as fr

    @njit(cache=False)
    def blas_products(xs, ws, steps, reps):
        for _ in range(reps):
            for _ in range(steps):
                for i in range(len(ws)):
                    np.dot(xs[i], ws[i])

    @njit(cache=False, fastmath=True, error_model="numpy")
    def hand_products(xs, ws, ys, steps, reps):
        for _ in range(reps):
            for _ in range(steps):
                for i in range(len(ws)):
                    fr._accumulate(xs[i], ws[i], ys[i])

    @njit(cache=False, fastmath=True, error_model="numpy")
    def tanh_libm(x, out, reps):
        for _ in range(reps):
            for i in range(x.shape[0]):
                out[i] = np.tanh(x[i])

    @njit(cache=False, fastmath=True, error_model="numpy")
    def tanh_exp(x, out, reps):
        for _ in range(reps):
            for i in range(x.shape[0]):
                out[i] = 1.0 - 2.0 / (np.exp(2.0 * x[i]) + 1.0)

    @njit(cache=False, fastmath=True, error_model="numpy")
    def tanh_rational(x, out, reps):
        for _ in range(reps):
            for i in range(x.shape[0]):
                out[i] = fr._tanh(x[i])

    rng = np.random.default_rng(0)
    engine = RolloutEngine(DPMPB(26, 1, params.model))
    padded = list(engine.enc_w) + list(engine.lstm_w) + list(engine.dec_w)
    m = params.model
    exact = [(26 + 1 + m.n_pb, m.encoder_units[0]), *zip(m.encoder_units, m.encoder_units[1:]),
             *[(n + m.lstm_units, 4 * m.lstm_units) for n in (m.encoder_units[-1], *[m.lstm_units] * (m.lstm_layers - 1))],
             (m.lstm_units, m.decoder_units[0]), *zip(m.decoder_units, m.decoder_units[1:]), (m.decoder_units[-1], 26)]
    batch, steps = params.control.n_batch - 1, params.control.n_step

    def timed(fn, *args):
        fn(*args, 1)
        t0 = time.perf_counter()
        fn(*args, repeats)
        return (time.perf_counter() - t0) / repeats * 1e6

    result = {}
    for dtype in (np.float64, np.float32):
        xs = tuple(rng.normal(size=(batch, a)).astype(dtype) for a, _ in exact)
        ws = tuple(rng.normal(size=(a, b)).astype(dtype) for a, b in exact)
        result[f"products_blas_{np.dtype(dtype).name}_us"] = timed(blas_products, xs, ws, steps)
    xs = tuple(rng.normal(size=(batch, w.shape[0])).astype(np.float32) for w in padded)
    ys = tuple(np.zeros((batch, w.shape[1]), dtype=np.float32) for w in padded)
    result["products_hand_float32_us"] = timed(hand_products, xs, tuple(padded), ys, steps)
    n_tanh = batch * steps * (sum(m.encoder_units) + sum(m.decoder_units) + 5 * m.lstm_units * m.lstm_layers)
    x64 = rng.normal(scale=2.0, size=n_tanh)
    for name, fn, x in (("tanh_libm_float64_us", tanh_libm, x64), ("tanh_exp_float64_us", tanh_exp, x64),
                        ("tanh_libm_float32_us", tanh_libm, x64.astype(np.float32)),
                        ("tanh_rational_float32_us", tanh_rational, x64.astype(np.float32))):
        result[name] = timed(fn, x, np.empty_like(x))
    result["tanh_count"] = n_tanh
    result["macs_exact"] = batch * steps * sum(a * b for a, b in exact)
    result["macs_padded"] = batch * steps * sum(w.size for w in padded)
    return result


def print_kernels(params) -> None:
    """Run :func:`bench_kernels` and print its figures."""
    r = bench_kernels(params)
    print(f"inside one rollout of {params.control.n_batch - 1} candidates x {params.control.n_step} steps "
          f"(one thread; microseconds)")
    print(f"  products, BLAS float64  {r['products_blas_float64_us']:8.0f}   ({r['macs_exact'] / 1e6:.2f} M "
          "multiply-adds)")
    print(f"  products, BLAS float32  {r['products_blas_float32_us']:8.0f}")
    print(f"  products, ours float32  {r['products_hand_float32_us']:8.0f}   ({r['macs_padded'] / 1e6:.2f} M, "
          "padded to 8 lanes)")
    print(f"  tanh, libm float64      {r['tanh_libm_float64_us']:8.0f}   ({r['tanh_count']} numbers)")
    print(f"  tanh via exp, float64   {r['tanh_exp_float64_us']:8.0f}")
    print(f"  tanh, libm float32      {r['tanh_libm_float32_us']:8.0f}")
    print(f"  tanh, ours float32      {r['tanh_rational_float32_us']:8.0f}   (rational, vectorised)")
