"""The compiled trainer: the loss of :func:`dpmpbkit.model.train_dpmpb` and its gradient for W and p
(numba kernels over :mod:`dpmpbkit.model.train_kernels`' passes), AdamW, a DPMPB's weights as one
flat vector in the kernels' layout, and one training step on it (:class:`CompiledStep`).

Faster than PyTorch's autograd on this model (``python -m dpmpbkit bench train`` measures both):
one call per step, no graph, every feed-forward layer one product over the B x L rows.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from torch import nn

from .kernels import padded
from .train_kernels import _OPTS, _backward, _forward

BETAS, EPS = (0.9, 0.999), 1e-8  # torch.optim.AdamW's defaults, which the autograd trainer uses


@njit(**_OPTS)
def _inputs(s_win, u_win, p_win, t0, n_steps, x0):
    """Time-major inputs x0 (n_steps * B, n_in) = (s_t, u_t, p) of steps t0 .. t0 + n_steps - 1."""
    n_win, _, n_state = s_win.shape
    n_control, n_pb = u_win.shape[2], p_win.shape[1]
    for t in range(n_steps):
        for b in range(n_win):
            q = t * n_win + b
            for j in range(n_state):
                x0[q, j] = s_win[b, t0 + t, j]
            for j in range(n_control):
                x0[q, n_state + j] = u_win[b, t0 + t, j]
            for j in range(n_pb):
                x0[q, n_state + n_control + j] = p_win[b, j]


@njit(**_OPTS)
def _squared_error(preds, s_win, t0, n_steps, scale, g):
    """``scale`` x the sum of squared errors of preds (time-major rows) against s_win's steps
    t0 + 1 .. t0 + n_steps; fills g with its gradient dL/dpred (``scale`` = 1 / count: a mean)."""
    n_win, _, n_state = s_win.shape
    total = 0.0
    for t in range(n_steps):
        for b in range(n_win):
            q = t * n_win + b
            for j in range(n_state):
                d = preds[q, j] - s_win[b, t0 + t + 1, j]
                total += d * d
                g[q, j] = 2.0 * scale * d
    return total * scale


@njit(**_OPTS)
def _holdout_loss(s_win, u_win, p_win, enc_w, enc_b, wih, whh, bih, bhh, dec_w, dec_b,
                 enc_act, gates, lstm_prev, lstm_out, dec_act, preds):
    """The teacher-forced MSE over windows s_win (B, L + 1, N_s), u_win (B, L + 1, N_u), p_win (B, N_p)."""
    n_win, n_steps = s_win.shape[0], s_win.shape[1] - 1
    n_rows = n_win * n_steps
    x0 = np.zeros((n_rows, enc_w[0].shape[0]), dtype=s_win.dtype)
    _inputs(s_win, u_win, p_win, 0, n_steps, x0)
    zero = np.zeros((len(wih), n_win, whh[0].shape[0]), dtype=s_win.dtype)
    _forward(x0, 0, n_rows, n_win, zero, zero, enc_w, enc_b, wih, whh, bih, bhh, dec_w, dec_b,
             enc_act, gates, lstm_prev, lstm_out, dec_act, preds)
    g = np.empty_like(preds)
    return _squared_error(preds, s_win, 0, n_steps, 1.0 / (n_rows * s_win.shape[2]), g)


@njit(**_OPTS)
def _loss_and_gradient(s_win, u_win, p_win, steps, enc_w, enc_b, wih, whh, bih, bhh, dec_w, dec_b,
                      enc_wt, wih_t, whh_t, dec_wt, tf_cache, ol_cache,
                      g_enc_w, g_enc_b, g_wih, g_whh, g_bih, g_bhh, g_dec_w, g_dec_b):
    """The loss of :func:`dpmpbkit.model.training._loss_with_open_loop` (``steps`` = H > 0) or the
    plain teacher-forced MSE (H = 0) on windows s_win (B, L + 1, N_s), u_win (B, L + 1, N_u)
    with p_win (B, N_p), all normalised. Adds dL/dW to the g_* arrays (zero them first);
    returns (loss, dL/dp_win (B, N_p)). ``tf_cache`` and ``ol_cache`` are the forward passes'
    caches (enc_act, gates, lstm_prev, lstm_out, dec_act, preds) for L * B and H * B rows."""
    n_win, n_state = s_win.shape[0], s_win.shape[2]
    length = s_win.shape[1] - 1
    n_control, n_pb = u_win.shape[2], p_win.shape[1]
    p_col = n_state + n_control
    n_input = enc_w[0].shape[0]
    n_layers, hidden = len(wih), whh[0].shape[0]
    dtype = s_win.dtype
    enc_act, gates, lstm_prev, lstm_out, dec_act, preds = tf_cache
    n_rows = length * n_win
    x0 = np.zeros((n_rows, n_input), dtype=dtype)
    _inputs(s_win, u_win, p_win, 0, length, x0)
    zero = np.zeros((n_layers, n_win, hidden), dtype=dtype)
    _forward(x0, 0, n_rows, n_win, zero, zero, enc_w, enc_b, wih, whh, bih, bhh, dec_w, dec_b,
             enc_act, gates, lstm_prev, lstm_out, dec_act, preds)
    g_tf = np.zeros_like(preds)
    loss = _squared_error(preds, s_win, 0, length, 1.0 / (n_rows * n_state), g_tf)
    g_p = np.zeros((n_win, n_pb), dtype=dtype)
    dh_fork = np.zeros((n_layers, n_win, hidden), dtype=dtype)
    dc_fork = np.zeros((n_layers, n_win, hidden), dtype=dtype)
    fork_t = -1
    if steps > 0:
        start = length - steps
        o_enc, o_gates, o_prev, o_out, o_dec, o_preds = ol_cache
        # the LSTM state after teacher-forced step start - 1: h_{start-1} and c_{start-1}
        h = np.empty((n_layers, n_win, hidden), dtype=dtype)
        c = np.empty((n_layers, n_win, hidden), dtype=dtype)
        for layer in range(n_layers):
            h[layer] = lstm_prev[layer, start * n_win:(start + 1) * n_win]
            c[layer] = gates[layer, 4, start]
        x_ol = np.zeros((steps * n_win, n_input), dtype=dtype)
        for k in range(steps):
            x_k = x_ol[k * n_win:(k + 1) * n_win]
            for b in range(n_win):
                for j in range(n_state):
                    x_k[b, j] = s_win[b, start, j] if k == 0 else o_preds[(k - 1) * n_win + b, j]
                for j in range(n_control):
                    x_k[b, n_state + j] = u_win[b, start + k, j]
                for j in range(n_pb):
                    x_k[b, p_col + j] = p_win[b, j]
            h, c = _forward(x_k, k * n_win, n_win, n_win, h, c, enc_w, enc_b, wih, whh, bih, bhh, dec_w, dec_b,
                            o_enc, o_gates, o_prev, o_out, o_dec, o_preds)
        g_ol = np.zeros_like(o_preds)
        loss += _squared_error(o_preds, s_win, start, steps, 1.0 / (steps * n_win * n_state), g_ol)
        dh = np.zeros((n_layers, n_win, hidden), dtype=dtype)
        dc = np.zeros((n_layers, n_win, hidden), dtype=dtype)
        g_x = np.zeros((n_win, n_input), dtype=dtype)
        for k in range(steps - 1, -1, -1):
            g_k = g_ol[k * n_win:(k + 1) * n_win]
            if k < steps - 1:  # step k + 1 took this step's prediction as its state
                for b in range(n_win):
                    for j in range(n_state):
                        g_k[b, j] += g_x[b, j]
            dh, dc = _backward(g_k, x_ol[k * n_win:(k + 1) * n_win], k * n_win, n_win, n_win, dh, dc, -1, dh, dc, 0, n_pb,
                               enc_w, enc_wt, wih, wih_t, whh_t, dec_w, dec_wt, o_enc, o_gates, o_prev, o_out, o_dec,
                               g_enc_w, g_enc_b, g_wih, g_whh, g_bih, g_bhh, g_dec_w, g_dec_b, g_x)
            for b in range(n_win):
                for j in range(n_pb):
                    g_p[b, j] += g_x[b, p_col + j]
        if start > 0:
            dh_fork, dc_fork, fork_t = dh, dc, start - 1
    g_x0 = np.zeros((n_win, n_input), dtype=dtype)
    _backward(g_tf, x0, 0, n_rows, n_win, zero, zero, fork_t, dh_fork, dc_fork, p_col, n_pb,
              enc_w, enc_wt, wih, wih_t, whh_t, dec_w, dec_wt, enc_act, gates, lstm_prev, lstm_out, dec_act,
              g_enc_w, g_enc_b, g_wih, g_whh, g_bih, g_bhh, g_dec_w, g_dec_b, g_x0)
    for b in range(n_win):
        for j in range(n_pb):
            g_p[b, j] += g_x0[b, p_col + j]
    return loss, g_p


@njit(**_OPTS)
def _adamw(theta, grad, m, v, lr, beta1, beta2, eps, weight_decay, step):
    """One step of AdamW (PyTorch's formula, decoupled weight decay) on flat arrays, in place."""
    bias1 = 1.0 - beta1 ** step
    root_bias2 = np.sqrt(1.0 - beta2 ** step)
    step_size = lr / bias1
    decay = 1.0 - lr * weight_decay
    for i in range(theta.shape[0]):
        gi = grad[i]
        theta[i] *= decay
        m[i] += (gi - m[i]) * (1.0 - beta1)
        v[i] = v[i] * beta2 + (1.0 - beta2) * gi * gi
        theta[i] -= step_size * m[i] / (np.sqrt(v[i]) / root_bias2 + eps)


@njit(**_OPTS)
def _transpose_into(src, dst):
    """dst[j][:] = src[j].T for tuples of matrices (the backward pass's copies of the weights)."""
    for j in range(len(src)):
        a, b = src[j], dst[j]
        for r in range(a.shape[0]):
            for q in range(a.shape[1]):
                b[q, r] = a[r, q]


class FlatNetwork:
    """A DPMPB's weights in the training kernels' padded (in, out) layout, views of one flat vector
    ``theta``; ``index[name]`` maps every PyTorch parameter onto its entries of ``theta``
    (``theta[index[name]]`` has the parameter's shape), so weights and gradients go both ways."""

    def __init__(self, model, dtype=np.float32):
        self.dtype = dtype
        self.n_state, self.n_control, self.n_pb = model.n_state, model.n_control, model.n_pb
        hidden, hid = model.params.lstm_units, padded(model.params.lstm_units)
        self.n_input = padded(model.n_state + model.n_control + model.n_pb)
        names = {id(m): n for n, m in model.named_modules()}
        shapes, index = [], {}  # (group, shape) in order; torch name -> offsets
        offset = [0]

        def slot(group, shape):
            n = int(np.prod(shape))
            shapes.append((group, shape, offset[0]))
            offsets = np.arange(offset[0], offset[0] + n).reshape(shape)
            offset[0] += n
            return offsets

        def linear(seq, group, n_in):
            for m in (m for m in seq if isinstance(m, nn.Linear)):
                n_out = padded(m.out_features)
                w = slot(group + "_w", (n_in, n_out))
                b = slot(group + "_b", (n_out,))
                name = names[id(m)]
                index[f"{name}.weight"] = w[:m.in_features, :m.out_features].T
                index[f"{name}.bias"] = b[:m.out_features]
                n_in = n_out
            return n_in

        n_in = linear(model.encoder, "enc", self.n_input)
        gates = lambda off, rows: np.concatenate([off[:rows, g * hid:g * hid + hidden].T  # noqa: E731
                                                  for g in range(4)]) if off.ndim == 2 else \
            np.concatenate([off[g * hid:g * hid + hidden] for g in range(4)])
        for layer in range(model.params.lstm_layers):
            in_units = model.lstm.input_size if layer == 0 else hidden
            index[f"lstm.weight_ih_l{layer}"] = gates(slot("wih", (n_in, 4 * hid)), in_units)
            index[f"lstm.weight_hh_l{layer}"] = gates(slot("whh", (hid, 4 * hid)), hidden)
            index[f"lstm.bias_ih_l{layer}"] = gates(slot("bih", (4 * hid,)), None)
            index[f"lstm.bias_hh_l{layer}"] = gates(slot("bhh", (4 * hid,)), None)
            n_in = hid
        linear(model.decoder, "dec", hid)
        self.shapes, self.index, self.size = shapes, index, offset[0]
        self.theta = np.zeros(self.size, dtype=dtype)
        self.load_from(model)

    def views(self, flat) -> dict[str, tuple]:
        """Per group (enc_w, enc_b, wih, whh, bih, bhh, dec_w, dec_b), the tuple of views of ``flat``."""
        out: dict[str, list] = {}
        for group, shape, off in self.shapes:
            out.setdefault(group, []).append(flat[off:off + int(np.prod(shape))].reshape(shape))
        return {k: tuple(v) for k, v in out.items()}

    def load_from(self, model) -> None:
        for name, p in model.named_parameters():
            self.theta[self.index[name]] = p.detach().numpy()

    def write_to(self, model) -> None:
        """Copy the weights back into ``model``'s parameters."""
        import torch

        with torch.no_grad():
            for name, p in model.named_parameters():
                p.copy_(torch.as_tensor(self.theta[self.index[name]], dtype=p.dtype))


class CompiledStep:
    """One step of :func:`dpmpbkit.model.train_dpmpb` in the compiled kernels: the loss of a window
    batch, its gradient for W and p (hand-written backward pass), AdamW on W and on p."""

    def __init__(self, model, pb: np.ndarray, learn_pb: bool, learning_rate: float, pb_learning_rate: float,
                 weight_decay: float, dtype=np.float32):
        self.model = model
        self.net = FlatNetwork(model, dtype)
        self.dtype = dtype
        self.grad = np.zeros_like(self.net.theta)
        self.w = self.net.views(self.net.theta)
        self.g = self.net.views(self.grad)
        self.t = {k: tuple(np.zeros(a.shape[::-1], dtype=dtype) for a in self.w[k])
                  for k in ("enc_w", "wih", "whh", "dec_w")}  # W^T^T: the backward pass's copies
        self.pb = np.array(pb, dtype=dtype)
        self.learn_pb = learn_pb
        self.lr, self.pb_lr, self.weight_decay = learning_rate, pb_learning_rate, weight_decay
        self.m, self.v = np.zeros_like(self.net.theta), np.zeros_like(self.net.theta)
        self.pb_m, self.pb_v = np.zeros_like(self.pb), np.zeros_like(self.pb)
        self.count = 0
        self._caches: dict[int, tuple] = {}

    def _cache(self, n_win: int, n_steps: int) -> tuple:
        """The forward pass's caches for ``n_steps`` time steps of ``n_win`` windows (time-major rows)."""
        key = (n_win, n_steps)
        if key not in self._caches:
            n_rows = n_win * n_steps
            z = lambda *shape: np.zeros(shape, dtype=self.dtype)  # noqa: E731
            w = self.w
            hid = w["whh"][0].shape[0]
            self._caches[key] = (tuple(z(n_rows, a.shape[1]) for a in w["enc_w"]),
                                    z(len(w["wih"]), 6, n_steps, n_win, hid),
                                    z(len(w["wih"]), n_rows, hid), z(len(w["wih"]), n_rows, hid),
                                    tuple(z(n_rows, a.shape[1]) for a in w["dec_w"][:-1]),
                                    z(n_rows, w["dec_w"][-1].shape[1]))
        return self._caches[key]

    def _weights(self) -> tuple:
        w = self.w
        return (w["enc_w"], w["enc_b"], w["wih"], w["whh"], w["bih"], w["bhh"], w["dec_w"], w["dec_b"])

    def loss_and_gradient(self, s_win, u_win, p_win, steps: int):
        """(loss, dL/dp_win (B, N_p)); dL/dW is left in ``self.grad`` (in ``theta``'s layout)."""
        for k in self.t:
            _transpose_into(self.w[k], self.t[k])
        self.grad[:] = 0
        n_win, length = s_win.shape[0], s_win.shape[1] - 1
        g = self.g
        loss, self._g_p = _loss_and_gradient(
            np.ascontiguousarray(s_win, self.dtype), np.ascontiguousarray(u_win, self.dtype),
            np.ascontiguousarray(p_win, self.dtype), steps, *self._weights(),
            self.t["enc_w"], self.t["wih"], self.t["whh"], self.t["dec_w"],
            self._cache(n_win, length), self._cache(n_win, max(steps, 1)),
            g["enc_w"], g["enc_b"], g["wih"], g["whh"], g["bih"], g["bhh"], g["dec_w"], g["dec_b"])
        return loss, self._g_p

    def step(self, s_win, u_win, state_of_window: np.ndarray, steps: int) -> float:
        """One AdamW step on windows of the body states ``state_of_window`` (B,); returns the loss."""
        loss, _ = self.loss_and_gradient(s_win, u_win, self.pb[state_of_window], steps)
        if np.isfinite(loss):
            self.update(state_of_window)
        return float(loss)

    def update(self, state_of_window: np.ndarray) -> None:
        """AdamW on W and p with the gradient of the last :meth:`loss_and_gradient`."""
        g_p = self._g_p
        self.count += 1
        b1, b2 = BETAS
        _adamw(self.net.theta, self.grad, self.m, self.v, self.lr, b1, b2, EPS, self.weight_decay, self.count)
        if self.learn_pb:
            g_pb = np.zeros_like(self.pb)
            np.add.at(g_pb, state_of_window, g_p)
            _adamw(self.pb.reshape(-1), g_pb.reshape(-1), self.pb_m.reshape(-1), self.pb_v.reshape(-1), self.pb_lr,
                     b1, b2, EPS, 0.0, self.count)

    def finish(self) -> None:
        """Copy the trained W into the PyTorch model."""
        self.net.write_to(self.model)

    def holdout_mse(self, s_win, u_win, state_of_window: np.ndarray) -> float:
        """Teacher-forced MSE of windows (no update)."""
        n_win, length = s_win.shape[0], s_win.shape[1] - 1
        return float(_holdout_loss(np.ascontiguousarray(s_win, self.dtype), np.ascontiguousarray(u_win, self.dtype),
                                     np.ascontiguousarray(self.pb[state_of_window], self.dtype), *self._weights(),
                                     *self._cache(n_win, length)))
