"""An ensemble of DPMPBs in the balance controller (ours, not the paper's).

Several models trained on the same data from different training seeds each keep the
paper's method (their own p_k per body state, trained with W; online p with W frozen).
:class:`EnsembleBalanceController` runs the paper's optimisation of
:class:`GradientBalanceController` on the members' mean loss: the mean over members of L
for every candidate u_seq, and the mean of their gradients dL/du_seq. Each member carries
its own LSTM state along the real trajectory; the ensemble's 1-step prediction and
pulse response (what the validity gate reads) are the members' means.
"""

from __future__ import annotations

import numpy as np

from ..config import ControlParams
from ..robot import STATE_LAYOUT, StateLayout
from .gradient import GradientBalanceController


class EnsembleBalanceController(GradientBalanceController):
    """The gradient controller on the mean loss of ``members`` (GradientBalanceControllers of
    models trained on the same data: the same normalisation, checked)."""

    def __init__(self, members: list[GradientBalanceController]):
        if len(members) < 2:
            raise ValueError(f"an ensemble needs at least 2 members, got {len(members)}")
        first = members[0]
        for m in members[1:]:
            if not (np.array_equal(m.s_mean, first.s_mean) and np.array_equal(m.s_std, first.s_std)
                    and m.u_mean == first.u_mean and m.u_std == first.u_std):
                raise ValueError("ensemble members must be trained on the same data (their normalisations differ)")
        self.members = members
        self.params, self.layout, self.gammas, self.u_init = first.params, first.layout, first.gammas, first.u_init
        self.s_mean, self.s_std, self.u_mean, self.u_std = first.s_mean, first.s_std, first.u_mean, first.u_std
        self.pb = np.concatenate([m.pb for m in members])  # the members' p, one after the other
        self.reset(np.zeros(self.layout.zmp.stop - self.layout.zmp.start))

    def reset(self, z_ref) -> None:
        for m in self.members:
            m.reset(z_ref)
        super().reset(z_ref)

    def _initial_hidden(self):
        return None  # each member keeps its own LSTM state

    def _carry(self) -> None:
        if self._last is not None:
            for m in self.members:
                m._last = self._last
                m._carry()
            self.predicted = np.mean([m.predicted for m in self.members], axis=0)
            self._last = None

    def pulse_response(self, s, pulse_rad: float) -> np.ndarray:
        """The members' mean predicted z_x response (m) to a one-step pulse (see the base class)."""
        self._carry()
        return np.mean([m.pulse_response(s, pulse_rad) for m in self.members], axis=0)

    def _losses(self, s_n, candidates) -> np.ndarray:
        return np.mean([m._losses(s_n, candidates) for m in self.members], axis=0)

    def _gradient_of(self, row: int, candidates) -> np.ndarray:
        return np.mean([m._gradient_of(row, candidates) for m in self.members], axis=0)

    def loss(self, pred_n, u_n):
        raise NotImplementedError("an ensemble's loss is the mean of its members' (see _losses)")


def balance_controller_factory(models, pbs, control: ControlParams, layout: StateLayout = STATE_LAYOUT):
    """A new balance controller per call (one per trial): :class:`GradientBalanceController` for
    one model and its p, :class:`EnsembleBalanceController` for several (``pbs[k]`` for ``models[k]``)."""
    if len(models) != len(pbs):
        raise ValueError(f"{len(models)} models but {len(pbs)} parametric biases")
    if len(models) == 1:
        return lambda: GradientBalanceController(models[0], pbs[0], control, layout)
    return lambda: EnsembleBalanceController([GradientBalanceController(m, p, control, layout)
                                              for m, p in zip(models, pbs)])
