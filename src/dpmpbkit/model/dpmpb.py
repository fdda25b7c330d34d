"""DPMPB, the deep predictive model with parametric bias: s_{t+1} = h(s_t, u_t, p).

Paper section II-A: 10 layers, 4 FC, 2 LSTM, 4 FC, with units
{N_s + N_u + N_p, 200, 100, 30, 30 (LSTM), 30 (LSTM), 30, 100, 200, N_s}, tanh.
Inputs and outputs are normalised with statistics stored in the model.

The API a controller or an adapter needs, in physical units:

* :meth:`DPMPB.initial_hidden` -- the LSTM state at the start of a trajectory;
* :meth:`DPMPB.step` -- ``(s, u, p, hidden) -> (s_next, hidden)``;
* :meth:`DPMPB.rollout` -- predict ``N`` steps open loop from ``s`` for a sequence of u;
* :meth:`DPMPB.predict_sequence` -- teacher-forced one-step predictions along a real
  trajectory (carries the LSTM state along it).
"""

from __future__ import annotations

import torch
from torch import nn

from ..config import ModelParams

Hidden = tuple[torch.Tensor, torch.Tensor]


class DPMPB(nn.Module):
    """The predictive model h. ``p`` (N_p values) is an input, not a weight."""

    def __init__(self, n_state: int, n_control: int, params: ModelParams):
        super().__init__()
        self.n_state, self.n_control, self.n_pb = n_state, n_control, params.n_pb
        self.params = params
        units = [n_state + n_control + params.n_pb, *params.encoder_units]
        self.encoder = nn.Sequential(*[m for a, b in zip(units, units[1:]) for m in (nn.Linear(a, b), nn.Tanh())])
        self.lstm = nn.LSTM(units[-1], params.lstm_units, num_layers=params.lstm_layers, batch_first=True)
        units = [params.lstm_units, *params.decoder_units]
        layers = [m for a, b in zip(units, units[1:]) for m in (nn.Linear(a, b), nn.Tanh())]
        self.decoder = nn.Sequential(*layers, nn.Linear(units[-1], n_state))
        # Normalisation statistics (set from the training data, saved with the model).
        self.register_buffer("s_mean", torch.zeros(n_state))
        self.register_buffer("s_std", torch.ones(n_state))
        self.register_buffer("u_mean", torch.zeros(n_control))
        self.register_buffer("u_std", torch.ones(n_control))

    # ---------------------------------------------------------------- normalisation

    def set_normalisation(self, s: torch.Tensor, u: torch.Tensor, min_std: float = 1e-6) -> None:
        """Fit the input/output normalisation to data s (T, N_s) and u (T, N_u)."""
        self.s_mean.copy_(s.mean(0))
        self.s_std.copy_(s.std(0).clamp_min(min_std))
        self.u_mean.copy_(u.mean(0))
        self.u_std.copy_(u.std(0).clamp_min(min_std))

    def normalise_s(self, s):
        return (s - self.s_mean) / self.s_std

    def denormalise_s(self, s_n):
        return s_n * self.s_std + self.s_mean

    def normalise_u(self, u):
        return (u - self.u_mean) / self.u_std

    # ---------------------------------------------------------------- network

    def initial_hidden(self, batch: int = 1) -> Hidden:
        """Zero LSTM state for ``batch`` trajectories."""
        shape = (self.params.lstm_layers, batch, self.params.lstm_units)
        return torch.zeros(shape), torch.zeros(shape)

    def forward_normalised(self, s_n, u_n, p, hidden: Hidden | None = None):
        """Sequences in normalised units: s_n (B, T, N_s), u_n (B, T, N_u), p (B, N_p) or (B, T, N_p)."""
        if p.dim() == 2:
            p = p.unsqueeze(1).expand(-1, s_n.shape[1], -1)
        x = self.encoder(torch.cat([s_n, u_n, p], dim=-1))
        y, hidden = self.lstm(x, hidden)
        return self.decoder(y), hidden

    # ---------------------------------------------------------------- physical-unit API

    def step(self, s, u, p, hidden: Hidden | None = None):
        """One step of h: s (B, N_s), u (B, N_u), p (B, N_p) -> (s_next (B, N_s), hidden)."""
        out, hidden = self.forward_normalised(self.normalise_s(s)[:, None], self.normalise_u(u)[:, None], p, hidden)
        return self.denormalise_s(out[:, 0]), hidden

    def predict_sequence(self, s_seq, u_seq, p, hidden: Hidden | None = None):
        """Teacher-forced: s_seq (B, T, N_s), u_seq (B, T, N_u) -> predicted s_{t+1} (B, T, N_s), hidden."""
        out, hidden = self.forward_normalised(self.normalise_s(s_seq), self.normalise_u(u_seq), p, hidden)
        return self.denormalise_s(out), hidden

    def rollout(self, s, u_seq, p, hidden: Hidden | None = None):
        """Open loop: from s (B, N_s), apply u_seq (B, N, N_u), feeding predictions back.

        Returns the predicted states (B, N, N_s) and the hidden state after the last step.
        """
        preds = []
        for k in range(u_seq.shape[1]):
            s, hidden = self.step(s, u_seq[:, k], p, hidden)
            preds.append(s)
        return torch.stack(preds, dim=1), hidden

    def rollout_engine(self):
        """A compiled copy of this model's rollout with a hand-written dL/du
        (:class:`dpmpbkit.model.RolloutEngine`)."""
        from .engine import RolloutEngine

        return RolloutEngine(self)
