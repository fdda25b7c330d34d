"""DPMPB's open-loop rollout and its vector-Jacobian products, compiled with numba.

What a controller or an online adapter needs from the model, and nothing more:
predictions of N steps for a batch of candidate control sequences from one state, and
dL/du_seq given dL/dpredictions (a hand-written backward pass: no weight gradients, no
autograd graph, no Python in the loop); and teacher-forced predictions along a real
trajectory with dL/dp. It computes the same function as :meth:`dpmpbkit.model.DPMPB.rollout`
(tested against autograd), in the model's normalised units.

Why it is fast (each measured by ``python -m dpmpbkit.bench control``; see README):

* float32, like the model itself: twice the numbers per AVX register of float64;
* every layer's units padded to a multiple of 8 with zero weights (exact: a padded unit
  stays 0), so every product is a whole number of registers wide;
* one hand-written matrix product (:func:`_accumulate`) that reuses each weight it loads
  for 3 rows (candidates) x 4 inputs, instead of BLAS, which is slow for 9-row products;
* tanh and the sigmoid as one rational function (:func:`_tanh`) that the compiler
  vectorises, instead of a libm call per number;
* teacher-forced passes (online PB update) run each feed-forward layer over the whole
  trajectory as one product; only the LSTM's recurrent part steps in time.

The first call compiles the kernels (about 20 s); they are cached on disk next to this
file, so later processes load them in well under a second (``python -m dpmpbkit compile``
compiles them, and the controller's, ahead, as ``make`` does).
"""

from __future__ import annotations

import numpy as np
from numba import njit

F32 = np.float32

# tanh(x) = x P(x^2) / Q(x^2) on |x| <= 9 (tanh(+-9) is 1 in float32), P of degree 6 and Q
# of degree 3 in x^2. Fitted by us for minimal relative error (Loeb's iteration with
# Lawson's reweighting on 40 000 Chebyshev points; max relative error 6.6e-9 in exact
# arithmetic, 3.5e-7 absolute when evaluated in float32; tests/test_model.py checks it).
_TANH_CLAMP = F32(9.0)
_P0, _P1, _P2, _P3, _P4, _P5, _P6 = (F32(c) for c in (
    0.999999993397347, 0.13084014150544315, 0.003103960713577982, 1.1154354590870914e-05,
    -2.022540812636083e-08, 5.278032311062789e-11, -8.488913399455543e-14))
_Q0, _Q1, _Q2, _Q3 = (F32(c) for c in (1.0, 0.46417341255551864, 0.02449519637988955, 0.0002546151731012692))
_HALF, _ONE = F32(0.5), F32(1.0)

LANES = 8  # float32 numbers per AVX register: every width is padded to a multiple of this


def padded(n: int) -> int:
    """n rounded up to a whole number of registers."""
    return -(-n // LANES) * LANES


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _tanh(x):
    x = min(max(x, -_TANH_CLAMP), _TANH_CLAMP)
    t = x * x
    p = ((((((_P6 * t + _P5) * t + _P4) * t + _P3) * t + _P2) * t + _P1) * t + _P0)
    q = ((_Q3 * t + _Q2) * t + _Q1) * t + _Q0
    return x * p / q


@njit(cache=True, fastmath=True, error_model="numpy", inline="always")
def _sigmoid(x):
    return _HALF + _HALF * _tanh(_HALF * x)


@njit(cache=True, fastmath=True, error_model="numpy")
def tanh32(x):
    """The kernels' tanh, elementwise, on a float32 array (to test its accuracy)."""
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        out[i] = _tanh(x[i])
    return out


@njit(cache=True, fastmath=True, error_model="numpy")
def _accumulate(x, w, y):
    """y += x @ w for x (R, n_in), w (n_in, n_out), y (R, n_out); n_in a multiple of 4.

    Rows go in threes and inputs in fours, so each weight loaded serves 12 products and
    each y loaded 12 additions; the loop over outputs is what the compiler vectorises.
    """
    n_rows, n_in = x.shape
    n_out = w.shape[1]
    r = 0
    while r + 3 <= n_rows:
        for i in range(0, n_in, 4):
            a0, a1, a2, a3 = x[r, i], x[r, i + 1], x[r, i + 2], x[r, i + 3]
            b0, b1, b2, b3 = x[r + 1, i], x[r + 1, i + 1], x[r + 1, i + 2], x[r + 1, i + 3]
            c0, c1, c2, c3 = x[r + 2, i], x[r + 2, i + 1], x[r + 2, i + 2], x[r + 2, i + 3]
            for j in range(n_out):
                w0, w1, w2, w3 = w[i, j], w[i + 1, j], w[i + 2, j], w[i + 3, j]
                y[r, j] += a0 * w0 + a1 * w1 + a2 * w2 + a3 * w3
                y[r + 1, j] += b0 * w0 + b1 * w1 + b2 * w2 + b3 * w3
                y[r + 2, j] += c0 * w0 + c1 * w1 + c2 * w2 + c3 * w3
        r += 3
    while r < n_rows:
        for i in range(0, n_in, 4):
            a0, a1, a2, a3 = x[r, i], x[r, i + 1], x[r, i + 2], x[r, i + 3]
            for j in range(n_out):
                y[r, j] += a0 * w[i, j] + a1 * w[i + 1, j] + a2 * w[i + 2, j] + a3 * w[i + 3, j]
        r += 1


@njit(cache=True, fastmath=True, error_model="numpy")
def _dense(x, w, b, y, activate):
    """y = tanh(x @ w + b) (or without tanh)."""
    for r in range(y.shape[0]):
        y[r] = b
    _accumulate(x, w, y)
    if activate:
        for r in range(y.shape[0]):
            for j in range(y.shape[1]):
                y[r, j] = _tanh(y[r, j])


@njit(cache=True, fastmath=True, error_model="numpy")
def _back_dense(g, w_t, act, activated, out):
    """out = (g * (1 - act^2)) @ w^T, the gradient at a tanh layer's input (not ``activated``:
    a linear layer, g @ w^T; g is overwritten)."""
    if activated:
        for r in range(g.shape[0]):
            for j in range(g.shape[1]):
                g[r, j] *= _ONE - act[r, j] * act[r, j]
    out[:] = 0
    _accumulate(g, w_t, out)


@njit(cache=True, fastmath=True, error_model="numpy")
def _lstm_gates(a, c, gates, k, hidden):
    """From pre-activations a (R, 4H) and cell c (R, H): fill gates[:, k] = (i, f, g, o, c_prev,
    tanh c) and update c in place; returns nothing (h = o * tanh c is gates[3] * gates[5])."""
    for r in range(a.shape[0]):
        for j in range(hidden):
            gi = _sigmoid(a[r, j])
            gf = _sigmoid(a[r, hidden + j])
            gg = _tanh(a[r, 2 * hidden + j])
            go = _sigmoid(a[r, 3 * hidden + j])
            c_prev = c[r, j]
            c_new = gf * c_prev + gi * gg
            gates[0, k, r, j] = gi
            gates[1, k, r, j] = gf
            gates[2, k, r, j] = gg
            gates[3, k, r, j] = go
            gates[4, k, r, j] = c_prev
            gates[5, k, r, j] = _tanh(c_new)
            c[r, j] = c_new


@njit(cache=True, fastmath=True, error_model="numpy")
def _back_lstm_gates(dh, dc, gates, k, row, da):
    """One LSTM cell backward for one row: from dL/dh and dL/dc (H,) after step k, fill
    da (1, 4H) = dL/d(pre-activations) and leave dL/dc_prev in dc."""
    hidden = dh.shape[0]
    for j in range(hidden):
        gi, gf, gg = gates[0, k, row, j], gates[1, k, row, j], gates[2, k, row, j]
        go, c_prev, tc = gates[3, k, row, j], gates[4, k, row, j], gates[5, k, row, j]
        dcj = dh[j] * go * (_ONE - tc * tc) + dc[j]
        da[0, j] = dcj * gg * gi * (_ONE - gi)
        da[0, hidden + j] = dcj * c_prev * gf * (_ONE - gf)
        da[0, 2 * hidden + j] = dcj * gi * (_ONE - gg * gg)
        da[0, 3 * hidden + j] = dh[j] * tc * go * (_ONE - go)
        dc[j] = dcj * gf


@njit(cache=True, fastmath=True, error_model="numpy")
def _rollout_kernel(s_n, h0, c0, u_n, p, n_state, enc_w, enc_b, lstm_w, lstm_b, dec_w, dec_b,
                    enc_cache, lstm_in, gate_cache, dec_cache, preds):
    """Open loop from s_n (N_s,) for candidates u_n (B, N): fill preds (B, N, padded N_s) and
    the caches the backward pass needs; returns (h, c) after the last step, each (layers, B, H)."""
    b_size, n = u_n.shape
    n_layers, hidden = h0.shape
    n_pb = p.shape[0]
    h = np.empty((n_layers, b_size, hidden), dtype=np.float32)
    c = np.empty((n_layers, b_size, hidden), dtype=np.float32)
    for layer in range(n_layers):
        for b in range(b_size):
            h[layer, b] = h0[layer]
            c[layer, b] = c0[layer]
    n_enc, n_dec = len(enc_w), len(dec_w)
    a = np.empty((b_size, 4 * hidden), dtype=np.float32)
    out = np.empty((b_size, preds.shape[2]), dtype=np.float32)
    for k in range(n):
        x0 = enc_cache[0][k]
        x0[:] = 0
        for b in range(b_size):
            src = s_n if k == 0 else preds[b, k - 1]
            for j in range(n_state):
                x0[b, j] = src[j]
            x0[b, n_state] = u_n[b, k]
            for j in range(n_pb):
                x0[b, n_state + 1 + j] = p[j]
        for j in range(n_enc):
            _dense(enc_cache[j][k], enc_w[j], enc_b[j], enc_cache[j + 1][k], True)
        x = enc_cache[n_enc][k]
        for layer in range(n_layers):
            xh = lstm_in[layer][k]
            n_in = x.shape[1]
            for b in range(b_size):
                for j in range(n_in):
                    xh[b, j] = x[b, j]
                for j in range(hidden):
                    xh[b, n_in + j] = h[layer, b, j]
            _dense(xh, lstm_w[layer], lstm_b[layer], a, False)
            _lstm_gates(a, c[layer], gate_cache[layer], k, hidden)
            for b in range(b_size):
                for j in range(hidden):
                    h[layer, b, j] = gate_cache[layer, 3, k, b, j] * gate_cache[layer, 5, k, b, j]
            x = h[layer]
        dec_cache[0][k][:] = x
        for j in range(n_dec - 1):
            _dense(dec_cache[j][k], dec_w[j], dec_b[j], dec_cache[j + 1][k], True)
        _dense(dec_cache[n_dec - 1][k], dec_w[n_dec - 1], dec_b[n_dec - 1], out, False)
        for b in range(b_size):
            preds[b, k] = out[b]
    return h, c


@njit(cache=True, fastmath=True, error_model="numpy")
def _rollout_vjp_kernel(row, g_pred, n_state, n_pb, enc_wt, lstm_wt, dec_wt, enc_cache, gate_cache, dec_cache):
    """dL/du (N,) of candidate ``row`` of the last rollout, given dL/dpred (N, padded N_s)."""
    n = g_pred.shape[0]
    n_layers, hidden = gate_cache.shape[0], gate_cache.shape[4]
    n_enc, n_dec = len(enc_wt), len(dec_wt)
    g_u = np.empty(n, dtype=np.float32)
    g_p = np.zeros(n_pb, dtype=np.float32)
    g_s_in = np.zeros(g_pred.shape[1], dtype=np.float32)
    dh_next = np.zeros((n_layers, hidden), dtype=np.float32)
    dc = np.zeros((n_layers, hidden), dtype=np.float32)
    da = np.empty((1, 4 * hidden), dtype=np.float32)
    for k in range(n - 1, -1, -1):
        g = np.empty((1, g_pred.shape[1]), dtype=np.float32)
        g[0] = g_pred[k] + g_s_in
        for j in range(n_dec - 1, -1, -1):
            out = np.empty((1, dec_wt[j].shape[1]), dtype=np.float32)
            _back_dense(g, dec_wt[j], dec_cache[min(j + 1, n_dec - 1)][k][row:row + 1], j < n_dec - 1, out)
            g = out
        dh = g[0]
        for layer in range(n_layers - 1, -1, -1):
            dh_total = dh + dh_next[layer]
            _back_lstm_gates(dh_total, dc[layer], gate_cache[layer], k, row, da)
            dxh = np.zeros((1, lstm_wt[layer].shape[1]), dtype=np.float32)
            _accumulate(da, lstm_wt[layer], dxh)
            n_in = dxh.shape[1] - hidden
            dh_next[layer] = dxh[0, n_in:]
            dh = dxh[0, :n_in].copy()
        g = dh.reshape((1, -1))
        for j in range(n_enc - 1, -1, -1):
            out = np.empty((1, enc_wt[j].shape[1]), dtype=np.float32)
            _back_dense(g, enc_wt[j], enc_cache[j + 1][k][row:row + 1], True, out)
            g = out
        g_u[k] = g[0, n_state]
        for j in range(n_pb):
            g_p[j] += g[0, n_state + 1 + j]
        g_s_in[:n_state] = g[0, :n_state]
    return g_u, g_p


@njit(cache=True, fastmath=True, error_model="numpy")
def _sequence_kernel(s_seq, u_seq, p, h0, c0, enc_w, enc_b, lstm_w, lstm_b, dec_w, dec_b,
                     enc_cache, gate_cache, dec_cache, preds):
    """Teacher-forced: the input of step k is the real (s_seq[k], u_seq[k]). Every feed-forward
    layer runs over all T steps as one product; fills preds (T, padded N_s) and the caches."""
    t_len, n_state = s_seq.shape
    n_layers, hidden = h0.shape
    n_pb = p.shape[0]
    n_enc, n_dec = len(enc_w), len(dec_w)
    x0 = enc_cache[0]
    x0[:] = 0
    for k in range(t_len):
        for j in range(n_state):
            x0[k, j] = s_seq[k, j]
        x0[k, n_state] = u_seq[k]
        for j in range(n_pb):
            x0[k, n_state + 1 + j] = p[j]
    for j in range(n_enc):
        _dense(enc_cache[j], enc_w[j], enc_b[j], enc_cache[j + 1], True)
    x = enc_cache[n_enc]
    h_out = np.empty((n_layers, hidden), dtype=np.float32)
    c_out = np.empty((n_layers, hidden), dtype=np.float32)
    for layer in range(n_layers):
        n_in = x.shape[1]
        w = lstm_w[layer]
        a_all = np.empty((t_len, 4 * hidden), dtype=np.float32)
        _dense(x, w[:n_in], lstm_b[layer], a_all, False)
        h_seq = np.empty((t_len, hidden), dtype=np.float32)
        h = h0[layer:layer + 1].copy()
        c = c0[layer:layer + 1].copy()
        for k in range(t_len):
            a = a_all[k:k + 1]
            _accumulate(h, w[n_in:], a)
            _lstm_gates(a, c, gate_cache[layer], k, hidden)
            for j in range(hidden):
                h[0, j] = gate_cache[layer, 3, k, 0, j] * gate_cache[layer, 5, k, 0, j]
            h_seq[k] = h[0]
        h_out[layer] = h[0]
        c_out[layer] = c[0]
        x = h_seq
    dec_cache[0][:] = x
    for j in range(n_dec - 1):
        _dense(dec_cache[j], dec_w[j], dec_b[j], dec_cache[j + 1], True)
    _dense(dec_cache[n_dec - 1], dec_w[n_dec - 1], dec_b[n_dec - 1], preds, False)
    return h_out, c_out


@njit(cache=True, fastmath=True, error_model="numpy")
def _sequence_vjp_pb_kernel(g_pred, n_state, n_pb, enc_wt, lstm_wih_t, lstm_whh_t, dec_wt, enc_cache, gate_cache,
                            dec_cache):
    """dL/dp (N_p,) of the last teacher-forced pass, given dL/dpred (T, padded N_s)."""
    t_len = g_pred.shape[0]
    n_layers, hidden = gate_cache.shape[0], gate_cache.shape[4]
    n_enc, n_dec = len(enc_wt), len(dec_wt)
    g = g_pred.copy()
    for j in range(n_dec - 1, -1, -1):
        out = np.empty((t_len, dec_wt[j].shape[1]), dtype=np.float32)
        _back_dense(g, dec_wt[j], dec_cache[min(j + 1, n_dec - 1)], j < n_dec - 1, out)
        g = out
    da = np.empty((1, 4 * hidden), dtype=np.float32)
    for layer in range(n_layers - 1, -1, -1):
        da_all = np.empty((t_len, 4 * hidden), dtype=np.float32)
        dh_next = np.zeros((1, hidden), dtype=np.float32)
        dc = np.zeros(hidden, dtype=np.float32)
        for k in range(t_len - 1, -1, -1):
            dh = g[k] + dh_next[0]
            _back_lstm_gates(dh, dc, gate_cache[layer], k, 0, da)
            da_all[k] = da[0]
            dh_next[:] = 0
            _accumulate(da, lstm_whh_t[layer], dh_next)
        out = np.zeros((t_len, lstm_wih_t[layer].shape[1]), dtype=np.float32)
        _accumulate(da_all, lstm_wih_t[layer], out)
        g = out
    for j in range(n_enc - 1, 0, -1):
        out = np.empty((t_len, enc_wt[j].shape[1]), dtype=np.float32)
        _back_dense(g, enc_wt[j], enc_cache[j + 1], True, out)
        g = out
    # The first layer: of its input only p's columns are needed (sum over the steps first).
    act = enc_cache[1]
    g_pre = np.zeros(g.shape[1])
    for k in range(t_len):
        for o in range(g.shape[1]):
            g_pre[o] += g[k, o] * (_ONE - act[k, o] * act[k, o])
    g_p = np.zeros(n_pb)
    w_t = enc_wt[0]
    for m in range(n_pb):
        for o in range(g.shape[1]):
            g_p[m] += g_pre[o] * w_t[o, n_state + 1 + m]
    return g_p
