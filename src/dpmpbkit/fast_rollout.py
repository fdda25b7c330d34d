"""DPMPB's open-loop rollout and its vector-Jacobian product for u, compiled with numba.

What a controller needs from the model, and nothing more: predictions of N steps for a
batch of candidate control sequences from one state, and dL/du_seq given
dL/dpredictions, by a hand-written backward pass (no weight gradients, no autograd
graph, no Python in the loop). Everything is in the model's normalised units and in
float64; it computes the same function as :meth:`dpmpbkit.model.DPMPB.rollout` (tested
against autograd). The first call compiles the kernels (a few seconds; cached on disk
next to this file afterwards).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, fastmath=True)
def _tanh_into(out, x):
    """out = tanh(x) elementwise, as 1 - 2 / (exp(2x) + 1): about 3x faster than libm tanh
    here, equal to it within 1e-15 (exp overflowing to inf gives exactly 1)."""
    flat_out, flat_x = out.reshape(-1), x.reshape(-1)
    for i in range(flat_x.shape[0]):
        flat_out[i] = 1.0 - 2.0 / (np.exp(2.0 * flat_x[i]) + 1.0)


@njit(cache=True, fastmath=True)
def _sigmoid_into(out, x):
    flat_out, flat_x = out.reshape(-1), x.reshape(-1)
    for i in range(flat_x.shape[0]):
        flat_out[i] = 1.0 / (1.0 + np.exp(-flat_x[i]))


@njit(cache=True)
def _rollout_kernel(s_n, h0, c0, u_n, p, enc_wt, enc_b, lstm_wt, lstm_b, dec_wt, dec_b,
                    enc_cache, gate_cache, dec_cache, preds, s_seq, teacher):
    """Fill preds (B, N, N_s) and the caches for candidates u_n (B, N) from s_n (N_s,).

    With ``teacher`` the input state of step k is s_seq[k] (a real trajectory) instead of
    the previous prediction."""
    b_size, n = u_n.shape
    n_s = s_n.shape[0]
    n_layers, hidden = h0.shape
    h = np.empty((n_layers, b_size, hidden))
    c = np.empty((n_layers, b_size, hidden))
    for layer in range(n_layers):
        for b in range(b_size):
            h[layer, b] = h0[layer]
            c[layer, b] = c0[layer]
    s = np.empty((b_size, n_s))
    for b in range(b_size):
        s[b] = s_n
    n_enc = len(enc_wt)
    n_dec = len(dec_wt)
    for k in range(n):
        x0 = enc_cache[0][k]
        for b in range(b_size):
            if teacher:
                x0[b, :n_s] = s_seq[k]
            else:
                x0[b, :n_s] = s[b]
            x0[b, n_s] = u_n[b, k]
            x0[b, n_s + 1:] = p
        x = x0
        for j in range(n_enc):
            y = enc_cache[j + 1][k]
            _tanh_into(y, np.dot(x, enc_wt[j]) + enc_b[j])
            x = y
        for layer in range(n_layers):
            xh = np.empty((b_size, x.shape[1] + hidden))
            xh[:, :x.shape[1]] = x
            xh[:, x.shape[1]:] = h[layer]
            a = np.dot(xh, lstm_wt[layer]) + lstm_b[layer]
            gi = gate_cache[layer, 0, k]
            gf = gate_cache[layer, 1, k]
            gg = gate_cache[layer, 2, k]
            go = gate_cache[layer, 3, k]
            tc = gate_cache[layer, 5, k]
            _sigmoid_into(gi, a[:, :hidden].copy())
            _sigmoid_into(gf, a[:, hidden:2 * hidden].copy())
            _tanh_into(gg, a[:, 2 * hidden:3 * hidden].copy())
            _sigmoid_into(go, a[:, 3 * hidden:].copy())
            gate_cache[layer, 4, k] = c[layer]
            c[layer] = gf * c[layer] + gi * gg
            _tanh_into(tc, c[layer])
            h[layer] = go * tc
            x = h[layer]
        for j in range(n_dec - 1):
            y = dec_cache[j][k]
            _tanh_into(y, np.dot(x, dec_wt[j]) + dec_b[j])
            x = y
        out = np.dot(x, dec_wt[n_dec - 1]) + dec_b[n_dec - 1]
        for b in range(b_size):
            preds[b, k] = out[b]
            s[b] = out[b]
    return h, c


@njit(cache=True)
def _vjp_kernel(row, g_pred, enc_w, lstm_w, dec_w, enc_cache, gate_cache, dec_cache, teacher):
    """(dL/du (N,), dL/dp (N_p,)) of candidate ``row``, given dL/dpred (N, N_s).

    With ``teacher`` (the inputs were real states) no gradient flows into the states."""
    n, n_s = g_pred.shape
    n_layers = gate_cache.shape[0]
    hidden = gate_cache.shape[4]
    n_enc = len(enc_w)
    n_dec = len(dec_w)
    g_u = np.empty(n)
    g_p = np.zeros(enc_w[0].shape[1] - n_s - 1)
    g_s_in = np.zeros(n_s)
    dh_next = np.zeros((n_layers, hidden))
    dc_next = np.zeros((n_layers, hidden))
    da = np.empty(4 * hidden)
    for k in range(n - 1, -1, -1):
        g = g_pred[k] + g_s_in
        g = np.dot(g, dec_w[n_dec - 1])
        for j in range(n_dec - 2, -1, -1):
            act = dec_cache[j][k, row]
            g = np.dot(g * (1.0 - act * act), dec_w[j])
        dh = g
        for layer in range(n_layers - 1, -1, -1):
            gi = gate_cache[layer, 0, k, row]
            gf = gate_cache[layer, 1, k, row]
            gg = gate_cache[layer, 2, k, row]
            go = gate_cache[layer, 3, k, row]
            c_prev = gate_cache[layer, 4, k, row]
            tc = gate_cache[layer, 5, k, row]
            dh = dh + dh_next[layer]
            dc = dh * go * (1.0 - tc * tc) + dc_next[layer]
            da[:hidden] = dc * gg * gi * (1.0 - gi)
            da[hidden:2 * hidden] = dc * c_prev * gf * (1.0 - gf)
            da[2 * hidden:3 * hidden] = dc * gi * (1.0 - gg * gg)
            da[3 * hidden:] = dh * tc * go * (1.0 - go)
            dxh = np.dot(da, lstm_w[layer])
            dc_next[layer] = dc * gf
            n_in = dxh.shape[0] - hidden
            dh_next[layer] = dxh[n_in:]
            dh = dxh[:n_in].copy()
        g = dh
        for j in range(n_enc - 1, -1, -1):
            act = enc_cache[j + 1][k, row]
            g = np.dot(g * (1.0 - act * act), enc_w[j])
        g_u[k] = g[n_s]
        g_p += g[n_s + 1:]
        if not teacher:
            g_s_in = g[:n_s].copy()
    return g_u, g_p


class RolloutEngine:
    """A compiled copy of a DPMPB's rollout (float64), for candidates of u with N_u = 1."""

    def __init__(self, model):
        from torch import nn

        if model.n_control != 1:
            raise ValueError("the compiled rollout handles N_u = 1 (theta_ref) only")
        sd = {k: v.detach().double().numpy() for k, v in model.state_dict().items()}
        names = {id(m): n for n, m in model.named_modules()}

        def linear(seq):
            layers = [m for m in seq if isinstance(m, nn.Linear)]
            w = tuple(np.ascontiguousarray(sd[f"{names[id(m)]}.weight"]) for m in layers)
            return w, tuple(np.ascontiguousarray(x.T) for x in w), tuple(sd[f"{names[id(m)]}.bias"] for m in layers)

        self.enc_w, self.enc_wt, self.enc_b = linear(model.encoder)
        self.dec_w, self.dec_wt, self.dec_b = linear(model.decoder)
        n_layers = model.params.lstm_layers
        w = tuple(np.ascontiguousarray(np.hstack([sd[f"lstm.weight_ih_l{i}"], sd[f"lstm.weight_hh_l{i}"]]))
                  for i in range(n_layers))
        self.lstm_w = w
        self.lstm_wt = tuple(np.ascontiguousarray(x.T) for x in w)
        self.lstm_b = tuple(sd[f"lstm.bias_ih_l{i}"] + sd[f"lstm.bias_hh_l{i}"] for i in range(n_layers))
        self.n_state, self.n_pb = model.n_state, model.n_pb
        self.hidden_units, self.n_layers = model.params.lstm_units, n_layers
        self._buffers: dict = {}
        self.cache = None

    def _buffers_for(self, b: int, n: int):
        key = (b, n)
        if key not in self._buffers:
            enc_units = [self.n_state + 1 + self.n_pb] + [x.shape[1] for x in self.enc_wt]
            dec_units = [x.shape[1] for x in self.dec_wt[:-1]]
            self._buffers[key] = (
                tuple(np.zeros((n, b, u)) for u in enc_units),
                np.zeros((self.n_layers, 6, n, b, self.hidden_units)),
                tuple(np.zeros((n, b, u)) for u in dec_units),
                np.zeros((b, n, self.n_state)),
            )
        return self._buffers[key]

    def rollout(self, s_n, hidden, u_n, p):
        """Predictions (B, N, N_s) from s_n (N_s,), hidden (h, c) each (layers, H), for u_n (B, N).

        Keeps what :meth:`vjp` needs until the next call. Returns (preds, (h, c) after the
        last step, each (layers, B, H)); ``preds`` is overwritten by the next call of the same size.
        """
        u_n = np.ascontiguousarray(u_n, dtype=np.float64)
        enc_cache, gate_cache, dec_cache, preds = self._buffers_for(*u_n.shape)
        s_n = np.ascontiguousarray(s_n, dtype=np.float64)
        h, c = _rollout_kernel(s_n, np.ascontiguousarray(hidden[0]),
                               np.ascontiguousarray(hidden[1]), u_n, np.ascontiguousarray(p, dtype=np.float64),
                               self.enc_wt, self.enc_b, self.lstm_wt, self.lstm_b, self.dec_wt, self.dec_b,
                               enc_cache, gate_cache, dec_cache, preds, s_n[None], False)
        self.cache = (enc_cache, gate_cache, dec_cache, False)
        return preds, (h, c)

    def sequence(self, s_seq_n, u_n, p, hidden):
        """Teacher-forced one-step predictions along a real trajectory: s_seq_n (T, N_s), u_n (T,)
        -> predictions of s_1 .. s_T (T, N_s), and the hidden state after the last step."""
        s_seq_n = np.ascontiguousarray(s_seq_n, dtype=np.float64)
        u_n = np.ascontiguousarray(np.reshape(u_n, (1, -1)), dtype=np.float64)
        enc_cache, gate_cache, dec_cache, preds = self._buffers_for(*u_n.shape)
        h, c = _rollout_kernel(s_seq_n[0], np.ascontiguousarray(hidden[0]), np.ascontiguousarray(hidden[1]), u_n,
                               np.ascontiguousarray(p, dtype=np.float64), self.enc_wt, self.enc_b, self.lstm_wt,
                               self.lstm_b, self.dec_wt, self.dec_b, enc_cache, gate_cache, dec_cache, preds,
                               s_seq_n, True)
        self.cache = (enc_cache, gate_cache, dec_cache, True)
        return preds[0], (h, c)

    def vjp_pb(self, g_pred):
        """dL/dp (N_p,) of the last :meth:`sequence` (or of row 0 of the last rollout), given dL/dpred."""
        enc_cache, gate_cache, dec_cache, teacher = self.cache
        return _vjp_kernel(0, np.ascontiguousarray(g_pred, dtype=np.float64), self.enc_w, self.lstm_w, self.dec_w,
                           enc_cache, gate_cache, dec_cache, teacher)[1]

    def vjp(self, row: int, g_pred):
        """dL/du_n (N,) of candidate ``row`` of the last :meth:`rollout`, given dL/dpred (N, N_s)."""
        enc_cache, gate_cache, dec_cache, teacher = self.cache
        return _vjp_kernel(row, np.ascontiguousarray(g_pred, dtype=np.float64), self.enc_w, self.lstm_w, self.dec_w,
                           enc_cache, gate_cache, dec_cache, teacher)[0]

    def step(self, s_n, u_n: float, p, hidden):
        """One step (s_n, u_n) -> (s_n next (N_s,), hidden), e.g. to carry the LSTM state along a real trajectory."""
        preds, (h, c) = self.rollout(s_n, hidden, np.array([[u_n]], dtype=np.float64), p)
        return preds[0, 0].copy(), (h[:, 0].copy(), c[:, 0].copy())

    def initial_hidden(self):
        z = np.zeros((self.n_layers, self.hidden_units))
        return z, z.copy()


def warm_up() -> float:
    """Compile (or load from numba's disk cache) every kernel for a DPMPB at the configured
    sizes, so that no notebook or control loop waits on a compile. Returns the seconds taken."""
    import time

    from .config import ModelParams
    from .model import DPMPB

    t0 = time.perf_counter()
    model = DPMPB(26, 1, ModelParams())
    engine = RolloutEngine(model)
    rng = np.random.default_rng(0)
    hidden = engine.initial_hidden()
    p = np.zeros(model.n_pb)
    for batch in (1, 9):
        preds, _ = engine.rollout(rng.normal(size=26), hidden, rng.normal(size=(batch, 6)), p)
        engine.vjp(0, np.ones_like(preds[0]))
    preds, _ = engine.sequence(rng.normal(size=(5, 26)), rng.normal(size=5), p, hidden)
    engine.vjp_pb(np.ones_like(preds))
    return time.perf_counter() - t0


if __name__ == "__main__":
    print(f"numba kernels of dpmpbkit.fast_rollout ready in {warm_up():.1f} s")
