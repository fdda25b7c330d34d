"""Balance controllers: the paper's gradient-based controller through DPMPB, and baselines.

Every controller has the same small interface, so an experiment can run any of them on
any robot that gives observations s and takes a command u = theta_ref:

* ``reset(z_ref)`` -- start a new trajectory; ``z_ref`` is the standing ZMP (m, 2 values);
* ``record(s, u)`` -- the command ``u`` was applied at state ``s`` by someone else
  (e.g. while standing before a push), so a controller with memory can follow along;
* ``act(s) -> u`` -- choose the command for the state ``s`` and remember it as applied.

:class:`GradientBalanceController` is paper section II-E. It talks to the model only
through its normalisation statistics and ``rollout_engine()`` (a compiled rollout with
dL/du); :class:`ReferenceGradientController` only through ``initial_hidden``, ``step``,
``rollout`` and the normalisation. Any model with that API can be used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .config import ControlParams


@dataclass(frozen=True)
class StateLayout:
    """Where z (ZMP), f (muscle tension) and l (muscle length) sit in the state vector s."""

    zmp: slice
    tension: slice
    length: slice


def learning_rates(n_batch: int, gamma_max: float) -> np.ndarray:
    """The N^control_batch learning rates dividing [0, gamma_max] exponentially.

    gamma_i = gamma_max * (2^i - 1) / (2^(N-1) - 1), i = 0 .. N-1: 0 (keep the current
    u_seq), then doubling gaps up to gamma_max. For N = 10, gamma_max = 0.1:
    0, 0.000196, 0.000587, 0.00137, 0.00293, 0.00606, 0.0123, 0.0249, 0.0499, 0.1.
    """
    if n_batch < 2:
        return np.array([gamma_max], dtype=float)
    i = np.arange(n_batch)
    return gamma_max * (2.0**i - 1) / (2.0 ** (n_batch - 1) - 1)


@njit(cache=True, error_model="numpy")
def _distance(pred, row, start, stop, ref):
    """||pred[row, :, start:stop] - ref|| over all N predicted steps."""
    total = 0.0
    for k in range(pred.shape[1]):
        for j in range(start, stop):
            d = np.float64(pred[row, k, j]) - ref[j - start]
            total += d * d
    return np.sqrt(total)


@njit(cache=True, error_model="numpy")
def _change(pred, row, start, stop):
    """||x_[3:N] - x_[2:N-1]|| (paper's 1-based steps) of x = pred[row, :, start:stop]."""
    total = 0.0
    for k in range(2, pred.shape[1]):
        for j in range(start, stop):
            d = np.float64(pred[row, k, j]) - np.float64(pred[row, k - 1, j])
            total += d * d
    return np.sqrt(total)


@njit(cache=True, error_model="numpy")
def _u_norm(u, row, u_offset):
    total = 0.0
    for k in range(u.shape[1]):
        total += (u[row, k] + u_offset) ** 2
    return np.sqrt(total)


@njit(cache=True, error_model="numpy")
def _losses(pred, u, z_ref, parts, weights, u_offset, out):
    """The loss L (see :meth:`GradientBalanceController.loss`) of every row of pred (B, N, N_s)
    and u (B, N) into out (B,); parts = [[start, stop]] of z, f and l; weights = (C_f, C_l, C_u)."""
    for b in range(pred.shape[0]):
        total = _distance(pred, b, parts[0, 0], parts[0, 1], z_ref)
        for i in range(2):
            if weights[i] != 0.0:
                total += weights[i] * _change(pred, b, parts[i + 1, 0], parts[i + 1, 1])
        if weights[2] != 0.0:
            total += weights[2] * _u_norm(u, b, u_offset)
        out[b] = total


@njit(cache=True, error_model="numpy")
def _loss_gradient(pred, row, u, z_ref, parts, weights, u_offset):
    """dL/dpred (N, N_s) and the direct dL/du (N,) of row ``row``; a norm of 0 gives 0."""
    n, n_s = pred.shape[1], pred.shape[2]
    g = np.zeros((n, n_s))
    start, stop = parts[0, 0], parts[0, 1]
    norm = _distance(pred, row, start, stop, z_ref)
    if norm > 0:
        for k in range(n):
            for j in range(start, stop):
                g[k, j] = (np.float64(pred[row, k, j]) - z_ref[j - start]) / norm
    for i in range(2):
        start, stop = parts[i + 1, 0], parts[i + 1, 1]
        norm = _change(pred, row, start, stop) if weights[i] != 0.0 else 0.0
        if norm > 0:
            for k in range(2, n):
                for j in range(start, stop):
                    d = weights[i] * (np.float64(pred[row, k, j]) - np.float64(pred[row, k - 1, j])) / norm
                    g[k, j] += d
                    g[k - 1, j] -= d
    g_u = np.zeros(n)
    norm = _u_norm(u, row, u_offset) if weights[2] != 0.0 else 0.0
    if norm > 0:
        for k in range(n):
            g_u[k] = weights[2] * (u[row, k] + u_offset) / norm
    return g, g_u


class GradientBalanceController:
    """Paper section II-E: optimise u_seq by back-propagation through DPMPB unrolled N_step steps.

    At every step: u_seq^init = previous solution shifted by one with its last term
    repeated; then N^control_epoch times: gradient dL/du_seq at the current u_seq, one
    candidate u_seq - gamma_i dL/du_seq per learning rate gamma_i (see
    :func:`learning_rates`; gamma_0 = 0 keeps the current u_seq), the loss of every
    candidate, keep the best. The first term of the result is applied.

    Units: the loss is computed on the model's normalised s (each sensor divided by its
    standard deviation in the training data), so that z, f and l weigh alike whatever
    their physical units; u_seq is optimised in units of the model's standard deviation
    of u, and the C_u term penalises u / sigma_u (theta_ref = 0 is standing). With
    Delta over the predicted sequence in the paper's indices (1-based),

        L = ||z_[1:N] - z_ref|| + C_f ||f_[3:N] - f_[2:N-1]|| + C_l ||l_[3:N] - l_[2:N-1]|| + C_u ||u_seq||

    The LSTM state is carried along the real trajectory: before each optimisation the
    model is stepped on the previous real (s, u).

    This class runs the model through its compiled float32 rollout and hand-written dL/du
    (``model.rollout_engine()``), all candidates of an epoch as one batch, with the loss
    and dL/dpred compiled too (:meth:`compiled_loss`, equal to :meth:`loss`), and reuses
    the chosen candidate's forward pass for the next gradient.
    :class:`ReferenceGradientController` is the same algorithm as the paper would
    write it (autograd, one candidate at a time), kept to check and to time against.
    """

    def __init__(self, model, pb, params: ControlParams, layout: StateLayout, u_init: float = 0.0):
        self.model = model
        self.params = params
        self.layout = layout
        self.pb = np.asarray(pb, dtype=np.float64).reshape(-1)
        self.gammas = learning_rates(params.n_batch, params.gamma_max)
        self.u_init = float(u_init)
        self.s_mean = model.s_mean.detach().double().numpy()
        self.s_std = model.s_std.detach().double().numpy()
        self.u_mean = float(model.u_mean[0])
        self.u_std = float(model.u_std[0])
        self._setup_model()
        self.reset(np.zeros(layout.zmp.stop - layout.zmp.start))

    # ------------------------------------------------------------ interface

    def reset(self, z_ref) -> None:
        """Start a new trajectory with standing ZMP ``z_ref`` (m)."""
        z_ref = np.asarray(z_ref, dtype=np.float64)
        self.z_ref_n = (z_ref - self.s_mean[self.layout.zmp]) / self.s_std[self.layout.zmp]
        self.hidden = self._initial_hidden()
        self._last = None
        self.u_seq_n = np.full(self.params.n_step, (self.u_init - self.u_mean) / self.u_std)
        self.last_loss = float("nan")
        self.last_init_loss = float("nan")

    def record(self, s, u) -> None:
        """Follow a command ``u`` applied at ``s`` by someone else (carries the LSTM state)."""
        self._carry()
        self._last = (np.asarray(s, dtype=np.float64), float(u))

    def act(self, s) -> float:
        """Choose theta_ref for the state ``s``."""
        self._carry()
        s_n = (np.asarray(s, dtype=np.float64) - self.s_mean) / self.s_std
        init = np.concatenate([self.u_seq_n[1:], self.u_seq_n[-1:]])
        self.u_seq_n, self.last_loss, self.last_init_loss = self.optimise(s_n, init)
        u = float(self.u_seq_n[0] * self.u_std + self.u_mean)
        self._last = (np.asarray(s, dtype=np.float64), u)
        return u

    def _carry(self) -> None:
        if self._last is not None:
            s, u = self._last
            self.hidden = self._step((s - self.s_mean) / self.s_std, (u - self.u_mean) / self.u_std)
            self._last = None

    # ------------------------------------------------------------ the loss

    def loss(self, pred_n, u_n):
        """L of candidates: predictions pred_n (B, N, N_s) and u_n (B, N), normalised; works on
        NumPy arrays and torch tensors alike."""
        lay, c = self.layout, self.params
        b = pred_n.shape[0]
        if isinstance(pred_n, np.ndarray):
            z_ref, norm = self.z_ref_n, lambda x: np.sqrt(np.sum(x * x, axis=-1))
        else:
            import torch

            z_ref = torch.as_tensor(self.z_ref_n, dtype=pred_n.dtype)
            norm = lambda x: torch.linalg.vector_norm(x, dim=-1)  # noqa: E731 (subgradient 0 at 0)
        total = norm((pred_n[:, :, lay.zmp] - z_ref).reshape(b, -1))
        for weight, part in ((c.c_f, lay.tension), (c.c_l, lay.length)):
            if weight:
                x = pred_n[:, :, part]
                total = total + weight * norm((x[:, 2:] - x[:, 1:-1]).reshape(b, -1))
        if c.c_u:
            total = total + c.c_u * norm(u_n + self.u_mean / self.u_std)
        return total

    # ------------------------------------------------------------ the model, compiled

    def _setup_model(self) -> None:
        self.engine = self.model.rollout_engine()
        lay, c = self.layout, self.params
        self._parts = np.array([[x.start, x.stop] for x in (lay.zmp, lay.tension, lay.length)], dtype=np.int64)
        self._weights = np.array([c.c_f, c.c_l, c.c_u], dtype=np.float64)
        self._u_offset = self.u_mean / self.u_std
        self._pb32 = self.pb.astype(np.float32)

    def _initial_hidden(self):
        return self.engine.initial_hidden()

    def _step(self, s_n, u_n):
        _, hidden = self.engine.step(s_n, u_n, self._pb32, self.hidden)
        return hidden

    def compiled_loss(self, pred_n, u_n) -> np.ndarray:
        """:meth:`loss` of candidates, compiled (what this controller runs): pred_n (B, N, N_s), u_n (B, N)."""
        out = np.empty(len(u_n))
        _losses(pred_n, np.ascontiguousarray(u_n, dtype=np.float64), self.z_ref_n, self._parts, self._weights,
                self._u_offset, out)
        return out

    def _gradient_at(self, preds, row: int, u_n) -> np.ndarray:
        """dL/du_seq of candidate ``row`` of the engine's last rollout (preds, u_n (B, N))."""
        g_pred, g_u = _loss_gradient(preds, row, u_n, self.z_ref_n, self._parts, self._weights, self._u_offset)
        return self.engine.vjp(row, g_pred) + g_u

    def gradient(self, s_n, u_n):
        """dL/du_seq (N,) and L at u_n (N,), normalised units."""
        u = np.asarray(u_n, dtype=np.float64)[None]
        preds, _ = self.engine.rollout(s_n, self.hidden, u, self._pb32)
        return self._gradient_at(preds, 0, u), float(self.compiled_loss(preds, u)[0])

    def optimise(self, s_n, u_n):
        """N^control_epoch rounds of gradient + best of N_batch learning rates; returns (u_seq, loss, initial loss).

        The candidate of gamma_0 = 0 is the current u_seq, whose loss is already known, so
        only the others are evaluated; if none of them is better, every further epoch
        would repeat the same candidates, so the rounds stop there (same result).
        """
        engine, pb = self.engine, self._pb32
        s_n = np.asarray(s_n, dtype=np.float32)
        candidates, row = np.asarray(u_n, dtype=np.float64)[None], 0
        preds, _ = engine.rollout(s_n, self.hidden, candidates, pb)
        init_loss = best_loss = float(self.compiled_loss(preds, candidates)[0])
        u_best = candidates[0]
        step_gammas = self.gammas[self.gammas > 0]
        for _ in range(self.params.n_epoch):
            grad = self._gradient_at(preds, row, candidates)
            candidates = u_best[None] - step_gammas[:, None] * grad[None]
            preds, _ = engine.rollout(s_n, self.hidden, candidates, pb)
            losses = self.compiled_loss(preds, candidates)
            row = int(np.argmin(losses))
            if not losses[row] < best_loss:
                break
            u_best, best_loss = candidates[row], float(losses[row])
        return u_best.copy(), best_loss, init_loss


class ReferenceGradientController(GradientBalanceController):
    """The same algorithm written as the paper would: eager PyTorch autograd through
    ``model.rollout``, batch 1, each learning-rate candidate evaluated on its own.

    Kept to check the fast controller against and to time it in the benchmark.
    """

    def _setup_model(self) -> None:
        import torch

        self.torch = torch
        self.dtype = self.model.s_mean.dtype
        self.pb_t = torch.as_tensor(self.pb, dtype=self.dtype)[None]

    def _initial_hidden(self):
        return tuple(h.to(self.dtype) for h in self.model.initial_hidden(1))

    def _rollout_n(self, s_n, u_n):
        """Predictions in normalised units (1, N, N_s) for u_n (N,) tensors."""
        m, torch = self.model, self.torch
        s = m.denormalise_s(torch.as_tensor(s_n, dtype=self.dtype))[None]
        u = (u_n * self.u_std + self.u_mean)[None, :, None]
        pred, _ = m.rollout(s, u, self.pb_t, self.hidden)
        return m.normalise_s(pred)

    def _step(self, s_n, u_n):
        torch, m = self.torch, self.model
        with torch.no_grad():
            s = m.denormalise_s(torch.as_tensor(s_n, dtype=self.dtype))[None]
            u = torch.tensor([[u_n * self.u_std + self.u_mean]], dtype=self.dtype)
            _, hidden = m.step(s, u, self.pb_t, self.hidden)
        return hidden

    def gradient(self, s_n, u_n):
        torch = self.torch
        u = torch.tensor(u_n, dtype=self.dtype, requires_grad=True)
        loss = self.loss(self._rollout_n(s_n, u), u[None])[0]
        (grad,) = torch.autograd.grad(loss, u)
        return grad.double().numpy(), float(loss.detach())

    def optimise(self, s_n, u_n):
        torch = self.torch
        init_loss = None
        for _ in range(self.params.n_epoch):
            grad, loss0 = self.gradient(s_n, u_n)
            if init_loss is None:
                init_loss = loss0
            best, best_loss = None, None
            for gamma in self.gammas:
                cand = u_n - gamma * grad
                with torch.no_grad():
                    c_t = torch.tensor(cand, dtype=self.dtype)
                    loss = float(self.loss(self._rollout_n(s_n, c_t), c_t[None])[0])
                if best_loss is None or loss < best_loss:
                    best, best_loss = cand, loss
            u_n = best
        return u_n, best_loss, init_loss


class HoldController:
    """None: theta_ref held at its standing value."""

    def __init__(self, u_hold: float = 0.0):
        self.u_hold = float(u_hold)

    def reset(self, z_ref) -> None:
        pass

    def record(self, s, u) -> None:
        pass

    def act(self, s) -> float:
        return self.u_hold


class PDController:
    """PD on z_x: theta_ref = u_hold - (K_P e + K_D de/dt), e = z_x - z_ref_x in metres, t in seconds.

    The minus sign makes positive gains command the ankle so as to move z_x back toward
    z_ref quasi-statically (a larger theta_ref moves the standing z_x forward).
    """

    def __init__(self, kp: float, kd: float, period_s: float, zmp_x_index: int = 0, u_hold: float = 0.0,
                 u_limit: float | None = None):
        self.kp, self.kd, self.period_s = float(kp), float(kd), float(period_s)
        self.ix, self.u_hold, self.u_limit = zmp_x_index, float(u_hold), u_limit
        self.reset(np.zeros(2))

    def reset(self, z_ref) -> None:
        self.z_ref_x = float(np.asarray(z_ref)[self.ix])
        self._prev_e = None

    def record(self, s, u) -> None:
        self._prev_e = float(s[self.ix]) - self.z_ref_x

    def act(self, s) -> float:
        e = float(s[self.ix]) - self.z_ref_x
        de = 0.0 if self._prev_e is None else (e - self._prev_e) / self.period_s
        self._prev_e = e
        u = self.u_hold - (self.kp * e + self.kd * de)
        if self.u_limit is not None:
            u = float(np.clip(u, -self.u_limit, self.u_limit))
        return u
