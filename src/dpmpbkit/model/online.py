"""Online update of the parametric bias (paper section II-D).

The weights W stay frozen; only p is updated, by MomentumSGD, on a buffer of the newest
samples of the current body state. Updates start once more than ``n_thre`` samples have
been obtained; the buffer keeps at most ``n_max`` samples (the oldest are dropped); each
new sample then triggers ``n_epoch`` passes over the buffer in batches of ``n_batch``.

The buffer is one contiguous trajectory, so the loss is the teacher-forced next-state
MSE along it (normalised units), with the LSTM started from zero at the buffer's oldest
sample.

Ours, not the paper's: with a :class:`PBPrior`, online p is a MAP estimate instead (the
loss gets a Gaussian prior centred on the model's trained PBs), which keeps p from
running off along directions the buffer does not pin down.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from ..config import OnlineParams


@dataclass(frozen=True)
class PBPrior:
    """A Gaussian prior on online p (ours): the loss gets ``weight``/2 (p - mean)^T ``precision``
    (p - mean), lambda/2 (p - mu)^T Sigma^-1 (p - mu), with mu and Sigma the mean and covariance of
    the trained PBs p_k (:meth:`from_trained_pb`)."""

    mean: np.ndarray
    precision: np.ndarray
    weight: float

    @classmethod
    def from_trained_pb(cls, pb, weight: float) -> "PBPrior":
        """The prior of a model's trained PBs ``pb`` (body states x N_p)."""
        pb = np.asarray(pb, dtype=np.float64)
        if not weight >= 0 or not np.isfinite(weight):
            raise ValueError(f"the weight of a PB prior must be finite and >= 0, got {weight}")
        if pb.ndim != 2 or pb.shape[0] <= pb.shape[1]:
            raise ValueError(f"a PB prior needs more trained body states than PB dimensions, got pb of shape {pb.shape}")
        cov = np.cov(pb.T) + 1e-6 * np.eye(pb.shape[1])  # the jitter only guards a degenerate set of p_k
        return cls(pb.mean(axis=0), np.linalg.inv(cov), float(weight))

    def loss_and_grad(self, p) -> tuple[float, np.ndarray]:
        d = np.asarray(p, dtype=np.float64) - self.mean
        return 0.5 * self.weight * float(d @ self.precision @ d), (self.weight * self.precision) @ d


def pb_priors(trained_pbs, weight: float) -> list[PBPrior] | None:
    """One :class:`PBPrior` per model from its trained PBs, or None for ``weight`` 0 (the paper's online p)."""
    return None if weight == 0 else [PBPrior.from_trained_pb(pb, weight) for pb in trained_pbs]


class OnlinePBAdapter:
    """Adapts p of any model that has ``forward_normalised(s_n, u_n, p)`` and its normalisation.

    Models that also offer ``rollout_engine()`` (DPMPB) are run through its compiled
    teacher-forced pass and hand-written dL/dp; others through PyTorch autograd. Both
    apply the same update (PyTorch's SGD with momentum, no dampening). The model's
    weights are never touched. With ``prior`` (ours), every batch's loss gets its term.
    """

    def __init__(self, model, p0, params: OnlineParams, prior: PBPrior | None = None):
        self.model = model
        self.params = params
        self.prior = prior
        if prior is not None:  # MomentumSGD on the prior's quadratic alone is stable below 2 (1 + momentum)
            curvature = prior.weight * float(np.max(np.linalg.eigvalsh(prior.precision)))
            if params.learning_rate * curvature >= 2.0 * (1.0 + params.momentum):
                raise ValueError(f"the PB prior's curvature {curvature:.3g} (weight x largest eigenvalue of Sigma^-1) "
                                 f"makes online p diverge at learning rate {params.learning_rate:g}: lower its weight "
                                 "(nearly collinear trained p_k give a large Sigma^-1)")
        self.s_mean = model.s_mean.detach().double().numpy()
        self.s_std = model.s_std.detach().double().numpy()
        self.u_mean = model.u_mean.detach().double().numpy()
        self.u_std = model.u_std.detach().double().numpy()
        self.engine = model.rollout_engine() if hasattr(model, "rollout_engine") else None
        self._p = np.asarray(p0, dtype=np.float64).reshape(-1).copy()
        self._momentum = None
        self.buffer: deque = deque(maxlen=params.n_max)
        # the same samples, normalised, oldest first (kept as arrays: no rebuild per update)
        self._s_n = np.empty((params.n_max, len(self.s_mean)))
        self._u_n = np.empty((params.n_max, len(self.u_mean)))
        self.n_data = 0  # N^online_data, samples obtained so far
        self.updates = 0
        self.last_loss = float("nan")

    @property
    def pb(self) -> np.ndarray:
        """The current parametric bias p."""
        return self._p.copy()

    def set_pb(self, p) -> None:
        """Set p (keeps the momentum)."""
        self._p = np.asarray(p, dtype=np.float64).reshape(-1).copy()

    def reset_buffer(self) -> None:
        """Forget the buffer (after a reset of the robot no transition may cross it)."""
        self.buffer.clear()

    def _arrays(self):
        """The buffer's s and u, normalised, oldest first."""
        n = len(self.buffer)
        return self._s_n[:n], self._u_n[:n]

    def _append(self, s, u) -> None:
        n = len(self.buffer)
        if n == self.params.n_max:
            self._s_n[:-1] = self._s_n[1:]
            self._u_n[:-1] = self._u_n[1:]
            n -= 1
        self.buffer.append((s, u))
        self._s_n[n] = (s - self.s_mean) / self.s_std
        self._u_n[n] = (u - self.u_mean) / self.u_std

    def _loss_and_grad(self, start: int = 0, stop: int | None = None, grad: bool = True):
        """Teacher-forced MSE on transitions [start, stop) of the buffer, and dMSE/dp."""
        s, u = self._arrays()
        if self.engine is not None:
            preds, _ = self.engine.sequence(s[:-1], u[:-1, 0], self._p, self.engine.initial_hidden())
            err = preds - s[1:]
            sel = err[start:stop]
            loss = float(np.mean(sel * sel))
            if not grad:
                return loss, None
            g_pred = np.zeros_like(err)
            g_pred[start:stop] = 2.0 * sel / sel.size
            return loss, self.engine.vjp_pb(g_pred)
        import torch

        p = torch.tensor(self._p[None], dtype=self.model.s_mean.dtype, requires_grad=grad)
        s_t = torch.as_tensor(s, dtype=p.dtype)[None]
        u_t = torch.as_tensor(u, dtype=p.dtype)[None]
        with torch.set_grad_enabled(grad):
            pred, _ = self.model.forward_normalised(s_t[:, :-1], u_t[:, :-1], p)
            loss = ((pred - s_t[:, 1:]) ** 2)[:, start:stop].mean()
        if not grad:
            return float(loss), None
        (g,) = torch.autograd.grad(loss, p)
        return float(loss.detach()), g.double().numpy()[0]

    def buffer_loss(self) -> float:
        """Prediction loss on the buffer at the current p (normalised units)."""
        return self._loss_and_grad(grad=False)[0]

    def observe(self, s, u) -> bool:
        """Add the sample (s_t, u_t); update p if the buffer is past N_thre. Returns True if updated."""
        self._append(np.asarray(s, dtype=np.float64), np.atleast_1d(np.asarray(u, dtype=np.float64)))
        self.n_data += 1
        n_transitions = len(self.buffer) - 1
        if self.n_data <= self.params.n_thre or n_transitions < 1:
            return False
        lr, mu = self.params.learning_rate, self.params.momentum
        for _ in range(self.params.n_epoch):
            for start in range(0, n_transitions, self.params.n_batch):
                loss, g = self._loss_and_grad(start, start + self.params.n_batch)
                if self.prior is not None:
                    prior_loss, prior_g = self.prior.loss_and_grad(self._p)
                    loss, g = loss + prior_loss, g + prior_g
                if not np.all(np.isfinite(g)):
                    raise FloatingPointError(f"online PB update: gradient became {g} at sample {self.n_data}; "
                                             "lower online.learning_rate")
                self._momentum = g.copy() if self._momentum is None else mu * self._momentum + g
                self._p = self._p - lr * self._momentum
                self.last_loss = loss
        self.updates += 1
        return True


class EnsemblePBAdapter:
    """Online p of every member of an ensemble (ours), each by its own :class:`OnlinePBAdapter`
    on the same samples: the paper's update per member, W frozen. ``pb`` is the members' p
    one after the other (members x N_p values); :meth:`member_pbs` splits it."""

    def __init__(self, adapters: list[OnlinePBAdapter]):
        if not adapters:
            raise ValueError("an ensemble adapter needs at least one member")
        self.adapters = adapters

    @property
    def pb(self) -> np.ndarray:
        return np.concatenate([a.pb for a in self.adapters])

    @property
    def last_loss(self) -> float:
        """The members' mean buffer loss at their last update."""
        return float(np.mean([a.last_loss for a in self.adapters]))

    def member_pbs(self, pb) -> np.ndarray:
        """``pb`` (as :attr:`pb` gives it) as (members, N_p)."""
        return np.asarray(pb, dtype=np.float64).reshape(len(self.adapters), -1)

    def reset_buffer(self) -> None:
        for a in self.adapters:
            a.reset_buffer()

    def observe(self, s, u) -> bool:
        """Give the sample to every member (each updates its p past N_thre); True if they updated."""
        updated = [a.observe(s, u) for a in self.adapters]
        return all(updated)


def online_adapter(models, n_pb: int, params: OnlineParams, priors: list[PBPrior] | None = None):
    """Online p from p = 0: an :class:`OnlinePBAdapter` for one model, an
    :class:`EnsemblePBAdapter` for several (each member its own p; ``priors[k]`` for ``models[k]``)."""
    priors = [None] * len(models) if priors is None else list(priors)
    if len(priors) != len(models):
        raise ValueError(f"{len(models)} models but {len(priors)} PB priors")
    adapters = [OnlinePBAdapter(m, np.zeros(n_pb), params, prior) for m, prior in zip(models, priors)]
    return adapters[0] if len(adapters) == 1 else EnsemblePBAdapter(adapters)


def trained_online_adapter(trained, params: OnlineParams, prior_weight: float):
    """:func:`online_adapter` for trained models (:class:`~dpmpbkit.model.TrainedModel`: one, or an
    ensemble's members): online p from 0, each member with a prior of ``prior_weight`` on its own
    trained PBs (:func:`pb_priors`; 0: the paper's online p)."""
    priors = pb_priors([t.pb for t in trained], prior_weight)
    return online_adapter([t.model for t in trained], trained[0].pb.shape[1], params, priors)
