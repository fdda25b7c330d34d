"""The paper's gradient-based balance controller through DPMPB (section II-E), compiled.

It talks to the model only through its normalisation statistics and ``rollout_engine()``
(a compiled rollout with dL/du, :class:`dpmpbkit.model.RolloutEngine`): any model with
that API can be used. :class:`dpmpbkit.control.ReferenceGradientController` is the same
algorithm as the paper would write it, kept to test and to time against.
"""

from __future__ import annotations

import numpy as np

from ..config import ControlParams
from ..robot import STATE_LAYOUT, StateLayout
from .loss import learning_rates, loss_gradient, losses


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
        self.predicted = None  # the model's 1-step prediction of the state now observed (physical units)
        self.u_seq_n = np.full(self.params.n_step, (self.u_init - self.u_mean) / self.u_std)
        self.last_loss = float("nan")
        self.last_init_loss = float("nan")

    def record(self, s, u) -> None:
        """Follow a command ``u`` applied at ``s`` by someone else (carries the LSTM state)."""
        self._carry()
        self._last = (np.asarray(s, dtype=np.float64), float(u))

    def act(self, s) -> float:
        """Choose theta_ref for the state ``s``."""
        u = self.plan(s)
        self._last = (np.asarray(s, dtype=np.float64), u)
        return u

    def plan(self, s, shift: bool = True) -> float:
        """theta_ref for the state ``s`` without following it (the LSTM state stays where it is):
        the warm start is the last u_seq shifted by one model step, or with ``shift=False`` the
        last u_seq itself (a re-plan within one model step, :class:`MultiRateController`)."""
        self._carry()
        s_n = (np.asarray(s, dtype=np.float64) - self.s_mean) / self.s_std
        init = np.concatenate([self.u_seq_n[1:], self.u_seq_n[-1:]]) if shift else self.u_seq_n
        self.u_seq_n, self.last_loss, self.last_init_loss = self.optimise(s_n, init)
        return float(self.u_seq_n[0] * self.u_std + self.u_mean)

    def pulse_response(self, s, pulse_rad: float) -> np.ndarray:
        """The model's predicted response of z_x (m, N_step steps) to a one-step pulse of
        ``pulse_rad`` in theta_ref at ``s`` (otherwise standing, theta_ref = 0), from the LSTM
        state of the real trajectory so far: half the difference of the +pulse and -pulse rollouts."""
        self._carry()
        s_n = (np.asarray(s, dtype=np.float64) - self.s_mean) / self.s_std
        u_n = np.full((2, self.params.n_step), -self.u_mean / self.u_std)
        u_n[:, 0] += np.array([pulse_rad, -pulse_rad]) / self.u_std
        preds, _ = self.engine.rollout(s_n.astype(np.float32), self.hidden, u_n, self._pb32)
        ix = self.layout.zmp.start
        return (preds[0, :, ix].astype(np.float64) - preds[1, :, ix].astype(np.float64)) / 2.0 * self.s_std[ix]

    def applied(self, u: float) -> None:
        """The command actually applied after :meth:`act` was ``u`` (e.g. held or clipped by a
        :class:`~dpmpbkit.control.ValidityGate`): the LSTM state follows ``u``, not the choice."""
        if self._last is not None:
            self._last = (self._last[0], float(u))

    def _carry(self) -> None:
        if self._last is not None:
            s, u = self._last
            pred_n, self.hidden = self._step((s - self.s_mean) / self.s_std, (u - self.u_mean) / self.u_std)
            self.predicted = np.asarray(pred_n, dtype=np.float64) * self.s_std + self.s_mean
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
        """One step of the model along the real trajectory: (prediction, normalised; LSTM state)."""
        return self.engine.step(s_n, u_n, self._pb32, self.hidden)

    def compiled_loss(self, pred_n, u_n) -> np.ndarray:
        """:meth:`loss` of candidates, compiled (what this controller runs): pred_n (B, N, N_s), u_n (B, N)."""
        out = np.empty(len(u_n))
        losses(pred_n, np.ascontiguousarray(u_n, dtype=np.float64), self.z_ref_n, self._parts, self._weights,
                self._u_offset, out)
        return out

    def _gradient_at(self, preds, row: int, u_n) -> np.ndarray:
        """dL/du_seq of candidate ``row`` of the engine's last rollout (preds, u_n (B, N))."""
        g_pred, g_u = loss_gradient(preds, row, u_n, self.z_ref_n, self._parts, self._weights, self._u_offset)
        return self.engine.vjp(row, g_pred) + g_u

    def gradient(self, s_n, u_n):
        """dL/du_seq (N,) and L at u_n (N,), normalised units."""
        u = np.asarray(u_n, dtype=np.float64)[None]
        preds, _ = self.engine.rollout(s_n, self.hidden, u, self._pb32)
        return self._gradient_at(preds, 0, u), float(self.compiled_loss(preds, u)[0])

    def _losses(self, s_n, candidates) -> np.ndarray:
        """L of every candidate u_seq (B, N) from s_n, keeping the forward pass for :meth:`_gradient_of`."""
        self._preds, _ = self.engine.rollout(s_n, self.hidden, candidates, self._pb32)
        return self.compiled_loss(self._preds, candidates)

    def _gradient_of(self, row: int, candidates) -> np.ndarray:
        """dL/du_seq of candidate ``row`` of the last :meth:`_losses`."""
        return self._gradient_at(self._preds, row, candidates)

    def optimise(self, s_n, u_n):
        """N^control_epoch rounds of gradient + best of N_batch learning rates; returns (u_seq, loss, initial loss).

        The candidate of gamma_0 = 0 is the current u_seq, whose loss is already known, so
        only the others are evaluated; if none of them is better, every further epoch
        would repeat the same candidates, so the rounds stop there (same result).
        """
        s_n = np.asarray(s_n, dtype=np.float32)
        candidates, row = np.asarray(u_n, dtype=np.float64)[None], 0
        init_loss = best_loss = float(self._losses(s_n, candidates)[0])
        u_best = candidates[0]
        step_gammas = self.gammas[self.gammas > 0]
        for _ in range(self.params.n_epoch):
            grad = self._gradient_of(row, candidates)
            candidates = u_best[None] - step_gammas[:, None] * grad[None]
            losses = self._losses(s_n, candidates)
            row = int(np.argmin(losses))
            if not losses[row] < best_loss:
                break
            u_best, best_loss = candidates[row], float(losses[row])
        return u_best.copy(), best_loss, init_loss


def dpmpb_controller_factory(model, pb, control: ControlParams, layout: StateLayout = STATE_LAYOUT):
    """A new :class:`GradientBalanceController` for ``model`` and ``pb`` per call (one per trial)."""
    return lambda: GradientBalanceController(model, pb, control, layout)
