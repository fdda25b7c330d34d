"""The validity gate (ours, not the paper's): a balance controller that knows when its model
does not know the body.

:class:`ValidityGate` wraps a model-based controller that reports its model's 1-step
prediction of each observed state (``predicted``, as :class:`GradientBalanceController`
does). While the median |z_x error| of the last ``window`` predictions exceeds
``threshold_m``, it holds theta_ref at ``u_hold`` (the None baseline) instead of
following the model (or, with a ``fallback`` controller, a named baseline such as the
tuned PD, applies that controller's command); with ``latch`` the decision is taken once,
at the first ``act`` after a reset (from the steps recorded while standing), and kept for
the trajectory.

With a :class:`PulseCheck`, it also holds for the whole trajectory when, at that first
``act``, the model's predicted response of z_x to a one-step command pulse (the wrapped
controller's ``pulse_response``) correlates less than ``min_correlation`` with a
reference response: the model's own at the body states it was trained on, with their
trained p. The robot's response to a command hardly changes with the body state (README,
E9), so a model whose response at this p departs from it does not know this body.

Every command is clipped to [u_min, u_max], the range the model was trained on. The
wrapped controller is told what was really applied, so its LSTM state follows the real
trajectory; while the gate holds for the rest of a trajectory (latched, or by the pulse
criterion), the wrapped controller only follows it (``record``) and optimises nothing.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PulseCheck:
    """The pulse-response criterion of :class:`ValidityGate`: ``reference`` (m, one value per
    predicted step), the response to a pulse of ``pulse_rad``; hold below ``min_correlation``."""

    reference: np.ndarray
    pulse_rad: float
    min_correlation: float


def response_correlation(a, b) -> float:
    """Pearson correlation of two responses (-1 when either is flat: nothing to compare; NaN when
    either holds a NaN: the gate then holds, as on any check it cannot make)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        return float("nan")
    if np.std(a) == 0.0 or np.std(b) == 0.0:
        return -1.0
    return float(np.corrcoef(a, b)[0, 1])


class ValidityGate:
    """A :class:`~dpmpbkit.control.Controller` around ``controller``; ``zmp_x_index``: z_x in s."""

    def __init__(self, controller, threshold_m: float, window: int, u_min: float, u_max: float, latch: bool,
                 u_hold: float = 0.0, zmp_x_index: int = 0, pulse: PulseCheck | None = None, fallback=None):
        if not u_min <= u_hold <= u_max:
            raise ValueError(f"u_hold {u_hold} must lie in [u_min, u_max] = [{u_min}, {u_max}]")
        self.controller = controller
        self.threshold_m, self.window = float(threshold_m), int(window)
        self.u_min, self.u_max, self.u_hold, self.ix = float(u_min), float(u_max), float(u_hold), zmp_x_index
        self.errors: deque = deque(maxlen=self.window)
        self.latch = bool(latch)
        self._latched: bool | None = None
        self.pulse = pulse
        self.fallback = fallback  # None: hold u_hold; else a Controller that acts while the gate holds
        self._pulse_hold = self._started = False
        self.pulse_correlations: list[float] = []  # one per trajectory, with a PulseCheck
        self.held_steps = 0
        self.clipped_steps = 0

    @property
    def model_error_m(self) -> float:
        """Median |z_x - predicted z_x| over the recent steps (NaN before the first prediction)."""
        return float(np.median(self.errors)) if self.errors else float("nan")

    @property
    def holding(self) -> bool:
        """Whether the gate holds theta_ref now."""
        if self._pulse_hold:
            return True
        if self._latched is not None:
            return self._latched
        # written as "not within": a NaN error (a NaN prediction) holds the gate
        return bool(self.errors) and not self.model_error_m <= self.threshold_m

    def _note(self, s) -> None:
        predicted = getattr(self.controller, "predicted", None)
        if predicted is not None:
            self.errors.append(abs(float(s[self.ix]) - float(predicted[self.ix])))

    def reset(self, z_ref) -> None:
        self.controller.reset(z_ref)
        if self.fallback is not None:
            self.fallback.reset(z_ref)
        self.errors.clear()
        self._latched = None
        self._pulse_hold = False
        self._started = False
        self.held_steps = self.clipped_steps = 0

    def record(self, s, u) -> None:
        self.controller.record(s, u)
        if self.fallback is not None:
            self.fallback.record(s, u)
        self._note(s)

    def _held(self, u_fallback: float | None) -> float:
        """The command while the gate holds: u_hold, or the fallback's (a named baseline: not clipped)."""
        self.held_steps += 1
        return self.u_hold if u_fallback is None else u_fallback

    def act(self, s) -> float:
        if not self._started:
            self._started = True
            if self.pulse is not None:  # before the wrapped act: from the LSTM state at s, as the reference
                response = self.controller.pulse_response(s, self.pulse.pulse_rad)
                corr = response_correlation(response, self.pulse.reference)
                self.pulse_correlations.append(corr)
                self._pulse_hold = not corr >= self.pulse.min_correlation  # NaN: the check failed, hold
            if self.latch:
                self._latched = self.holding  # from the steps before: the robot standing, undisturbed
        # the fallback acts every step, so its memory (a PD's last error) is current when it takes over
        u_fallback = None if self.fallback is None else float(self.fallback.act(s))
        if self._pulse_hold or self._latched:  # held for the rest of the trajectory: the model only follows
            applied = self._held(u_fallback)
            self.controller.record(s, applied)
            self._note(s)
            return applied
        u = float(self.controller.act(s))
        self._note(s)
        if self.holding:
            applied = self._held(u_fallback)
        else:
            applied = min(self.u_max, max(self.u_min, u))
            self.clipped_steps += applied != u
        if applied != u:
            self.controller.applied(applied)
        return applied
