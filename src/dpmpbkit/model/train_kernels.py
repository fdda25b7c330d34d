"""DPMPB's forward pass over a window batch and its hand-written backward pass through time
(dL/dW and dL/dinput), compiled with numba: what the compiled trainer
(:mod:`dpmpbkit.model.compiled_training`) builds its loss and gradient from.

The network is the one of :class:`dpmpbkit.model.RolloutEngine` (every width padded to a
multiple of 8 with zero weights, which stay exactly 0 in training: their gradients are 0), but
with the weights in the layout training needs: each layer's W^T (in, out), its transpose for the
backward pass, and the LSTM's two biases kept apart as PyTorch keeps them (Adam moves each by
its own statistics). A window batch of B windows runs time-major: row ``t * B + b`` is window
b's step t, so that every feed-forward layer is one product over all B x L rows and only the
LSTM's recurrent part steps in time. The open-loop term (``steps`` = H > 0) forks from the
teacher-forced LSTM state after step L - H - 1 and runs H steps of B rows on the model's own
predictions; its gradient flows back into the teacher-forced chain at the fork.

Generic over the float type: float32 in training, float64 for the gradient check against
PyTorch's autograd (tests/unit/test_compiled_training.py).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .kernels import _accumulate, _dense, _lstm_gates

_OPTS = dict(cache=True, fastmath=True, error_model="numpy")


@njit(**_OPTS)
def _accumulate_tn(x, g, dw):
    """dw += x^T @ g for x (R, n_in), g (R, n_out), dw (n_in, n_out): a weight's gradient.

    Rows of dw go in threes and the R rows in fours, as in :func:`_accumulate`."""
    n_rows, n_in = x.shape
    n_out = g.shape[1]
    r4 = n_rows - n_rows % 4
    i = 0
    while i + 3 <= n_in:
        for r in range(0, r4, 4):
            a0, a1, a2, a3 = x[r, i], x[r + 1, i], x[r + 2, i], x[r + 3, i]
            b0, b1, b2, b3 = x[r, i + 1], x[r + 1, i + 1], x[r + 2, i + 1], x[r + 3, i + 1]
            c0, c1, c2, c3 = x[r, i + 2], x[r + 1, i + 2], x[r + 2, i + 2], x[r + 3, i + 2]
            for j in range(n_out):
                g0, g1, g2, g3 = g[r, j], g[r + 1, j], g[r + 2, j], g[r + 3, j]
                dw[i, j] += a0 * g0 + a1 * g1 + a2 * g2 + a3 * g3
                dw[i + 1, j] += b0 * g0 + b1 * g1 + b2 * g2 + b3 * g3
                dw[i + 2, j] += c0 * g0 + c1 * g1 + c2 * g2 + c3 * g3
        for r in range(r4, n_rows):
            a, b, c = x[r, i], x[r, i + 1], x[r, i + 2]
            for j in range(n_out):
                dw[i, j] += a * g[r, j]
                dw[i + 1, j] += b * g[r, j]
                dw[i + 2, j] += c * g[r, j]
        i += 3
    while i < n_in:
        for r in range(n_rows):
            a = x[r, i]
            for j in range(n_out):
                dw[i, j] += a * g[r, j]
        i += 1


@njit(**_OPTS)
def _add_column_sums(g, db):
    for r in range(g.shape[0]):
        for j in range(g.shape[1]):
            db[j] += g[r, j]


@njit(**_OPTS)
def _times_tanh_derivative(g, act):
    """g *= 1 - act^2 (from dL/d(tanh output) to dL/d(its input))."""
    for r in range(g.shape[0]):
        for j in range(g.shape[1]):
            g[r, j] *= 1.0 - act[r, j] * act[r, j]


@njit(**_OPTS)
def _back_lstm_rows(dh, dc, gates, layer, k, da):
    """LSTM cell backward of time step ``k``'s B rows: from dL/dh, dL/dc (B, H) after the step,
    fill da (B, 4H) = dL/d(pre-activations) and leave dL/dc_prev in dc."""
    hidden = dh.shape[1]
    for r in range(dh.shape[0]):
        for j in range(hidden):
            gi, gf, gg = gates[layer, 0, k, r, j], gates[layer, 1, k, r, j], gates[layer, 2, k, r, j]
            go, c_prev, tc = gates[layer, 3, k, r, j], gates[layer, 4, k, r, j], gates[layer, 5, k, r, j]
            dcj = dh[r, j] * go * (1.0 - tc * tc) + dc[r, j]
            da[r, j] = dcj * gg * gi * (1.0 - gi)
            da[r, hidden + j] = dcj * c_prev * gf * (1.0 - gf)
            da[r, 2 * hidden + j] = dcj * gi * (1.0 - gg * gg)
            da[r, 3 * hidden + j] = dh[r, j] * tc * go * (1.0 - go)
            dc[r, j] = dcj * gf


@njit(**_OPTS)
def _forward(x0, row0, n_rows, batch, h0, c0, enc_w, enc_b, wih, whh, bih, bhh, dec_w, dec_b,
             enc_act, gates, lstm_prev, lstm_out, dec_act, preds):
    """The network over rows [row0, row0 + n_rows) (n_rows / batch time steps of ``batch`` rows) from
    inputs x0 (n_rows, n_in) and the LSTM state h0, c0 (layers, batch, H); fills the caches' rows
    and returns the LSTM state after the last step."""
    rows = slice(row0, row0 + n_rows)
    x = x0
    for j in range(len(enc_w)):
        _dense(x, enc_w[j], enc_b[j], enc_act[j][rows], True)
        x = enc_act[j][rows]
    n_layers, hidden = h0.shape[0], h0.shape[2]
    h_end = np.empty_like(h0)
    c_end = np.empty_like(c0)
    a = np.empty((n_rows, 4 * hidden), dtype=x0.dtype)
    for layer in range(n_layers):
        bias = bih[layer] + bhh[layer]
        for r in range(n_rows):
            a[r] = bias
        _accumulate(x, wih[layer], a)
        h = h0[layer].copy()
        c = c0[layer].copy()
        out = lstm_out[layer]
        prev = lstm_prev[layer]
        for t in range(n_rows // batch):
            q = row0 + t * batch
            prev[q:q + batch] = h
            a_t = a[t * batch:(t + 1) * batch]
            _accumulate(h, whh[layer], a_t)
            k = q // batch  # the time step's index in the cache
            _lstm_gates(a_t, c, gates[layer], k, hidden)
            for r in range(batch):
                for j in range(hidden):
                    h[r, j] = gates[layer, 3, k, r, j] * gates[layer, 5, k, r, j]
            out[q:q + batch] = h
        h_end[layer] = h
        c_end[layer] = c
        x = out[rows]
    n_dec = len(dec_w)
    for j in range(n_dec - 1):
        _dense(x, dec_w[j], dec_b[j], dec_act[j][rows], True)
        x = dec_act[j][rows]
    _dense(x, dec_w[n_dec - 1], dec_b[n_dec - 1], preds[rows], False)
    return h_end, c_end


@njit(**_OPTS)
def _backward(g_pred, x0, row0, n_rows, batch, dh_end, dc_end, inject_t, dh_inject, dc_inject, first_column, n_pb,
              enc_w, enc_wt, wih, wih_t, whh_t, dec_w, dec_wt, enc_act, gates, lstm_prev, lstm_out, dec_act,
              g_enc_w, g_enc_b, g_wih, g_whh, g_bih, g_bhh, g_dec_w, g_dec_b, g_x0):
    """Backward of :func:`_forward` over the same rows, given dL/dpred (n_rows, padded N_s, overwritten)
    and dL/d(LSTM state after the last step) (dh_end, dc_end); dL/d(LSTM state after step
    ``inject_t``) += (dh_inject, dc_inject) (the open loop's fork; -1: none). Adds the weights'
    gradients to g_* and returns dL/d(h0, c0). ``first_column`` 0: fills g_x0 (n_rows, n_in) with
    dL/dx0; else g_x0 (batch, n_in)'s columns first_column .. + n_pb with dL/dx0 summed over the steps."""
    rows = slice(row0, row0 + n_rows)
    n_dec = len(dec_w)
    g = g_pred
    for j in range(n_dec - 1, -1, -1):
        x_in = dec_act[j - 1][rows] if j > 0 else lstm_out[len(wih) - 1][rows]
        if j < n_dec - 1:
            _times_tanh_derivative(g, dec_act[j][rows])
        _accumulate_tn(x_in, g, g_dec_w[j])
        _add_column_sums(g, g_dec_b[j])
        dx = np.zeros((n_rows, dec_w[j].shape[0]), dtype=g.dtype)
        _accumulate(g, dec_wt[j], dx)
        g = dx
    n_layers = len(wih)
    hidden = whh_t[0].shape[1]
    dh0 = np.empty_like(dh_end)
    dc0 = np.empty_like(dc_end)
    da_all = np.empty((n_rows, 4 * hidden), dtype=g.dtype)
    for layer in range(n_layers - 1, -1, -1):
        dh = dh_end[layer].copy()
        dc = dc_end[layer].copy()
        for t in range(n_rows // batch - 1, -1, -1):
            if t == inject_t:
                dh += dh_inject[layer]
                dc += dc_inject[layer]
            dh += g[t * batch:(t + 1) * batch]
            da = da_all[t * batch:(t + 1) * batch]
            _back_lstm_rows(dh, dc, gates, layer, row0 // batch + t, da)
            dh[:] = 0
            _accumulate(da, whh_t[layer], dh)
        dh0[layer] = dh
        dc0[layer] = dc
        x_in = lstm_out[layer - 1][rows] if layer > 0 else enc_act[len(enc_w) - 1][rows]
        _accumulate_tn(x_in, da_all, g_wih[layer])
        _accumulate_tn(lstm_prev[layer][rows], da_all, g_whh[layer])
        _add_column_sums(da_all, g_bih[layer])
        _add_column_sums(da_all, g_bhh[layer])
        dx = np.zeros((n_rows, wih[layer].shape[0]), dtype=g.dtype)
        _accumulate(da_all, wih_t[layer], dx)
        g = dx
    for j in range(len(enc_w) - 1, -1, -1):
        x_in = enc_act[j - 1][rows] if j > 0 else x0
        _times_tanh_derivative(g, enc_act[j][rows])
        _accumulate_tn(x_in, g, g_enc_w[j])
        _add_column_sums(g, g_enc_b[j])
        if j > 0:
            dx = np.zeros((n_rows, enc_w[j].shape[0]), dtype=g.dtype)
            _accumulate(g, enc_wt[j], dx)
            g = dx
    # The input layer. Open loop: dL/dx0 (n_rows, n_in) of every column (predictions are fed
    # back). Teacher forced: only dL/dp is needed (the rest are data), summed over the steps
    # first: g_x0 (batch, n_in) gets it in the p columns from ``first_column``.
    if first_column == 0:
        g_x0[:] = 0
        _accumulate(g, enc_wt[0], g_x0)
    else:
        g_sum = np.zeros((batch, g.shape[1]), dtype=g.dtype)
        for t in range(n_rows // batch):
            for b in range(batch):
                for o in range(g.shape[1]):
                    g_sum[b, o] += g[t * batch + b, o]
        wt = enc_wt[0]
        for b in range(batch):
            for m in range(first_column, first_column + n_pb):
                acc = 0.0
                for o in range(g.shape[1]):
                    acc += g_sum[b, o] * wt[o, m]
                g_x0[b, m] = acc
    return dh0, dc0
