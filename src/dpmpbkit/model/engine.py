"""The compiled float32 copy of DPMPB's rollout that controllers and the online adapter run
(:class:`RolloutEngine`); its kernels are in :mod:`dpmpbkit.model.kernels`."""

from __future__ import annotations

import numpy as np

from .kernels import _rollout_kernel, _rollout_vjp_kernel, _sequence_kernel, _sequence_vjp_pb_kernel, padded


class RolloutEngine:
    """A compiled float32 copy of a DPMPB's rollout, for candidates of u with N_u = 1.

    Inputs may be any float arrays (float32 ones are used without a copy); predictions come
    back in float32, dL/du and dL/dp in float64.
    """

    def __init__(self, model):
        from torch import nn

        if model.n_control != 1:
            raise ValueError("the compiled rollout handles N_u = 1 (theta_ref) only")
        sd = {k: v.detach().double().numpy() for k, v in model.state_dict().items()}
        names = {id(m): n for n, m in model.named_modules()}
        self.n_state, self.n_pb = model.n_state, model.n_pb
        self.hidden_units, self.n_layers = model.params.lstm_units, model.params.lstm_layers
        hid = padded(self.hidden_units)
        self.padded_hidden = hid

        def block(w, rows, cols):
            out = np.zeros((rows, cols), dtype=np.float32)
            out[:w.shape[0], :w.shape[1]] = w
            return out

        def vector(b, n):
            out = np.zeros(n, dtype=np.float32)
            out[:b.shape[0]] = b
            return out

        def linear(seq, n_in):
            weights, biases = [], []
            for m in (m for m in seq if isinstance(m, nn.Linear)):
                w = sd[f"{names[id(m)]}.weight"].T  # (in, out)
                n_out = padded(w.shape[1])
                weights.append(block(w, n_in, n_out))
                biases.append(vector(sd[f"{names[id(m)]}.bias"], n_out))
                n_in = n_out
            return tuple(weights), tuple(np.ascontiguousarray(w.T) for w in weights), tuple(biases), n_in

        self.n_input = padded(self.n_state + 1 + self.n_pb)
        self.enc_w, self.enc_wt, self.enc_b, n_in = linear(model.encoder, self.n_input)
        lstm_w, lstm_b = [], []
        for layer in range(self.n_layers):
            w = np.zeros((n_in + hid, 4 * hid), dtype=np.float32)
            b = np.zeros(4 * hid, dtype=np.float32)
            w_ih, w_hh = sd[f"lstm.weight_ih_l{layer}"], sd[f"lstm.weight_hh_l{layer}"]
            bias = sd[f"lstm.bias_ih_l{layer}"] + sd[f"lstm.bias_hh_l{layer}"]
            h = self.hidden_units
            for gate in range(4):  # PyTorch's order i, f, g, o; each gate gets a padded block
                rows = slice(gate * h, (gate + 1) * h)
                w[:w_ih.shape[1], gate * hid:gate * hid + h] = w_ih[rows].T
                w[n_in:n_in + h, gate * hid:gate * hid + h] = w_hh[rows].T
                b[gate * hid:gate * hid + h] = bias[rows]
            lstm_w.append(w)
            lstm_b.append(b)
            n_in = hid
        self.lstm_w, self.lstm_b = tuple(lstm_w), tuple(lstm_b)
        self.lstm_wt = tuple(np.ascontiguousarray(w.T) for w in lstm_w)
        self.lstm_wih_t = tuple(np.ascontiguousarray(w[:-hid].T) for w in lstm_w)
        self.lstm_whh_t = tuple(np.ascontiguousarray(w[-hid:].T) for w in lstm_w)
        self.dec_w, self.dec_wt, self.dec_b, self.n_output = linear(model.decoder, hid)
        self._buffers: dict = {}
        self._cache = None

    def _buffers_for(self, key: tuple):
        """Caches for a rollout of (B, N) or a teacher-forced pass of ('seq', T)."""
        if key not in self._buffers:
            enc = [self.n_input] + [w.shape[1] for w in self.enc_w]
            dec = [self.padded_hidden] + [w.shape[1] for w in self.dec_w[:-1]]
            lstm_in = [w.shape[0] for w in self.lstm_w]
            z = lambda *shape: np.zeros(shape, dtype=np.float32)  # noqa: E731
            if key[0] == "seq":
                t = key[1]
                self._buffers[key] = (tuple(z(t, u) for u in enc),
                                      z(self.n_layers, 6, t, 1, self.padded_hidden),
                                      tuple(z(t, u) for u in dec), z(t, self.n_output))
            else:
                b, n = key
                self._buffers[key] = (tuple(z(n, b, u) for u in enc), tuple(z(n, b, u) for u in lstm_in),
                                      z(self.n_layers, 6, n, b, self.padded_hidden),
                                      tuple(z(n, b, u) for u in dec), z(b, n, self.n_output))
        return self._buffers[key]

    def rollout(self, s_n, hidden, u_n, p):
        """Predictions (B, N, N_s) from s_n (N_s,) and ``hidden`` (the engine's LSTM state, see
        :meth:`initial_hidden`), for u_n (B, N).

        Keeps what :meth:`vjp` needs until the next call. Returns (preds, hidden after the
        last step, one per candidate: (h, c) each (layers, B, padded H)); ``preds`` is a view
        that the next rollout of the same size overwrites.
        """
        u_n = np.ascontiguousarray(u_n, dtype=np.float32)
        enc, lstm_in, gates, dec, preds = self._buffers_for(u_n.shape)
        h, c = _rollout_kernel(np.ascontiguousarray(s_n, dtype=np.float32), hidden[0], hidden[1], u_n,
                               np.ascontiguousarray(p, dtype=np.float32), self.n_state, self.enc_w, self.enc_b,
                               self.lstm_w, self.lstm_b, self.dec_w, self.dec_b, enc, lstm_in, gates, dec, preds)
        self._cache = ("rollout", enc, gates, dec)
        return preds[:, :, :self.n_state], (h, c)

    def vjp(self, row: int, g_pred):
        """dL/du_n (N,) of candidate ``row`` of the last :meth:`rollout`, given dL/dpred (N, N_s)."""
        if self._cache is None or self._cache[0] != "rollout":
            raise RuntimeError("vjp needs a rollout first")
        _, enc, gates, dec = self._cache
        g = np.zeros((len(g_pred), self.n_output), dtype=np.float32)
        g[:, :self.n_state] = g_pred
        g_u, _ = _rollout_vjp_kernel(row, g, self.n_state, self.n_pb, self.enc_wt, self.lstm_wt, self.dec_wt,
                                     enc, gates, dec)
        return g_u.astype(np.float64)

    def sequence(self, s_seq_n, u_n, p, hidden):
        """Teacher-forced one-step predictions along a real trajectory: s_seq_n (T, N_s), u_n (T,)
        -> predictions of s_1 .. s_T (T, N_s), and the hidden state after the last step."""
        s_seq_n = np.ascontiguousarray(s_seq_n, dtype=np.float32)
        enc, gates, dec, preds = self._buffers_for(("seq", len(s_seq_n)))
        h, c = _sequence_kernel(s_seq_n, np.ascontiguousarray(np.reshape(u_n, -1), dtype=np.float32),
                                np.ascontiguousarray(p, dtype=np.float32), hidden[0], hidden[1], self.enc_w,
                                self.enc_b, self.lstm_w, self.lstm_b, self.dec_w, self.dec_b, enc, gates, dec, preds)
        self._cache = ("sequence", enc, gates, dec)
        return preds[:, :self.n_state], (h, c)

    def vjp_pb(self, g_pred):
        """dL/dp (N_p,) of the last :meth:`sequence`, given dL/dpred (T, N_s)."""
        if self._cache is None or self._cache[0] != "sequence":
            raise RuntimeError("vjp_pb needs a teacher-forced sequence first")
        _, enc, gates, dec = self._cache
        g = np.zeros((len(g_pred), self.n_output), dtype=np.float32)
        g[:, :self.n_state] = g_pred
        return _sequence_vjp_pb_kernel(g, self.n_state, self.n_pb, self.enc_wt, self.lstm_wih_t, self.lstm_whh_t,
                                       self.dec_wt, enc, gates, dec)

    def step(self, s_n, u_n: float, p, hidden):
        """One step (s_n, u_n) -> (s_n next (N_s,), hidden), e.g. to carry the LSTM state along a real trajectory."""
        preds, (h, c) = self.rollout(s_n, hidden, np.array([[u_n]], dtype=np.float32), p)
        return preds[0, 0].copy(), (h[:, 0].copy(), c[:, 0].copy())

    def initial_hidden(self):
        """The LSTM state at the start of a trajectory, in the engine's own form: (h, c), each
        (layers, padded H) float32 (the units past H stay 0)."""
        z = np.zeros((self.n_layers, self.padded_hidden), dtype=np.float32)
        return z, z.copy()

    def hidden_of(self, h, c):
        """The engine's form of a model's LSTM state (h, c), each (layers, H)."""
        hp, cp = self.initial_hidden()
        hp[:, :self.hidden_units] = h
        cp[:, :self.hidden_units] = c
        return hp, cp
