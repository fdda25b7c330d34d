"""Online update of the parametric bias (paper section II-D).

The weights W stay frozen; only p is updated, by MomentumSGD, on a buffer of the newest
samples of the current body state. Updates start once more than ``n_thre`` samples have
been obtained; the buffer keeps at most ``n_max`` samples (the oldest are dropped); each
new sample then triggers ``n_epoch`` passes over the buffer in batches of ``n_batch``.

The buffer is one contiguous trajectory, so the loss is the teacher-forced next-state
MSE along it, with the LSTM started from zero at the buffer's oldest sample.
"""

from __future__ import annotations

from collections import deque

import numpy as np
import torch

from .config import OnlineParams


class OnlinePBAdapter:
    """Adapts p of any model that has ``predict_sequence(s_seq, u_seq, p)`` and normalisation."""

    def __init__(self, model, p0, params: OnlineParams):
        self.model = model
        self.params = params
        for w in model.parameters():
            w.requires_grad_(False)
        self.p = torch.tensor(np.asarray(p0, dtype=np.float32).reshape(1, -1), requires_grad=True)
        self.optimizer = torch.optim.SGD([self.p], lr=params.learning_rate, momentum=params.momentum)
        self.buffer: deque = deque(maxlen=params.n_max)
        self.n_data = 0  # N^online_data, samples obtained so far
        self.updates = 0
        self.last_loss = float("nan")

    @property
    def pb(self) -> np.ndarray:
        """The current parametric bias p."""
        return self.p.detach().numpy()[0].copy()

    def reset_buffer(self) -> None:
        """Forget the buffer (after a reset of the robot no transition may cross it)."""
        self.buffer.clear()

    def buffer_loss(self) -> float:
        """Prediction loss on the buffer at the current p (normalised units)."""
        with torch.no_grad():
            return self._loss().item()

    def _loss(self, start: int = 0, stop: int | None = None):
        data = list(self.buffer)
        s = torch.as_tensor(np.array([d[0] for d in data]), dtype=torch.float32)[None]
        u = torch.as_tensor(np.array([d[1] for d in data]), dtype=torch.float32)[None]
        m = self.model
        pred, _ = m.forward_normalised(m.normalise_s(s[:, :-1]), m.normalise_u(u[:, :-1]), self.p)
        err = (pred - m.normalise_s(s[:, 1:])) ** 2
        return err[:, start:stop].mean()

    def observe(self, s, u) -> bool:
        """Add the sample (s_t, u_t); update p if the buffer is past N_thre. Returns True if updated."""
        self.buffer.append((np.asarray(s, dtype=np.float32), np.atleast_1d(np.asarray(u, dtype=np.float32))))
        self.n_data += 1
        n_transitions = len(self.buffer) - 1
        if self.n_data <= self.params.n_thre or n_transitions < 1:
            return False
        for _ in range(self.params.n_epoch):
            for start in range(0, n_transitions, self.params.n_batch):
                loss = self._loss(start, start + self.params.n_batch)
                self.optimizer.zero_grad()
                loss.backward()
                self.optimizer.step()
                self.last_loss = loss.item()
        self.updates += 1
        return True
