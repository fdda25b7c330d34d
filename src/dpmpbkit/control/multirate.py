"""DPMPB with a model step longer than the control period (E10, ours; issue 36).

A model trained at a slow rate (the base rate's 0.2 s) has learned the body's response to a
command held over its step; a model trained at 10 ms mostly predicts the present state. This
controller keeps the slow model and re-plans every control period from the latest state.
"""

from __future__ import annotations

import numpy as np

from ..config import ControlParams
from ..robot import STATE_LAYOUT, StateLayout
from .gradient import GradientBalanceController


class MultiRateController:
    """The paper's controller through a model of step k T, acting every control period T.

    Every k-th period (the model's grid) the LSTM state is carried one model step on the
    last block: the state at the block's start and the mean command applied over it; there
    u_seq is shifted by one model step as the paper's controller does. In between, u_seq
    (N_step model steps) is optimised again from the latest s with the same LSTM state and
    its first term applied: the model sees the present state as the start of its step.
    """

    def __init__(self, inner: GradientBalanceController, model_steps: int):
        if model_steps < 1:
            raise ValueError(f"model_steps must be >= 1 control periods, got {model_steps}")
        self.inner, self.k = inner, int(model_steps)
        self.reset(np.zeros(2))

    def reset(self, z_ref) -> None:
        self.inner.reset(z_ref)
        self._periods, self._block_start, self._block_u = 0, None, []

    def _next_period(self, s) -> bool:
        """At the model's grid: carry the LSTM over the block just ended and start a new one."""
        on_grid = self._periods % self.k == 0
        if on_grid:
            if self._block_start is not None:
                self.inner.record(self._block_start, float(np.mean(self._block_u)))
            self._block_start, self._block_u = np.asarray(s, dtype=np.float64), []
        self._periods += 1
        return on_grid

    def record(self, s, u) -> None:
        self._next_period(s)
        self._block_u.append(float(u))

    def act(self, s) -> float:
        u = self.inner.plan(s, shift=self._next_period(s))
        self._block_u.append(u)
        return u

    def applied(self, u: float) -> None:
        """The command actually applied after :meth:`act` was ``u`` (held or clipped by a gate)."""
        self._block_u[-1] = float(u)


def multirate_controller_factory(model, pb, control: ControlParams, model_steps: int,
                                 layout: StateLayout = STATE_LAYOUT):
    """A new :class:`MultiRateController` (model step = ``model_steps`` control periods) per call."""
    return lambda: MultiRateController(GradientBalanceController(model, pb, control, layout), model_steps)
