"""PD on the ZMP, the paper's baseline (PD1, PD2) and our tuned PD."""

from __future__ import annotations

import numpy as np


class PDController:
    """PD on z_x: theta_ref = u_hold - (K_P e + K_D de/dt), e = z_x - z_ref_x in metres, t in seconds.

    The minus sign makes positive gains command the ankle so as to move z_x back toward
    z_ref quasi-statically (a larger theta_ref moves the standing z_x forward). With
    ``filter_steps`` n > 1, e is the mean of the last n periods' errors and de/dt the change of
    that mean over n periods (the mean of the n before it), so that a filter of fixed seconds
    reads z_x alike at every control rate (E10); n = 1: the one-period difference.
    """

    def __init__(self, kp: float, kd: float, period_s: float, zmp_x_index: int = 0, u_hold: float = 0.0,
                 u_limit: float | None = None, filter_steps: int = 1):
        if filter_steps < 1:
            raise ValueError(f"filter_steps must be >= 1, got {filter_steps}")
        self.kp, self.kd, self.period_s = float(kp), float(kd), float(period_s)
        self.ix, self.u_hold, self.u_limit, self.n = zmp_x_index, float(u_hold), u_limit, int(filter_steps)
        self.reset(np.zeros(2))

    def reset(self, z_ref) -> None:
        self.z_ref_x = float(np.asarray(z_ref)[self.ix])
        self._prev_e = None
        self._errors: list[float] = []  # the last 2n errors (filter_steps > 1)

    def _push(self, e: float) -> None:
        self._errors = [*self._errors[-(2 * self.n - 1):], e]

    def record(self, s, u) -> None:
        self._prev_e = float(s[self.ix]) - self.z_ref_x
        if self.n > 1:
            self._push(self._prev_e)

    def act(self, s) -> float:
        e = float(s[self.ix]) - self.z_ref_x
        if self.n == 1:
            de = 0.0 if self._prev_e is None else (e - self._prev_e) / self.period_s
        else:
            self._push(e)
            recent = self._errors[-self.n:]
            e_now = float(np.mean(recent))
            before = self._errors[:-self.n]
            de = (e_now - float(np.mean(before))) / (self.n * self.period_s) if len(before) == self.n else 0.0
            e = e_now
        self._prev_e = e
        u = self.u_hold - (self.kp * e + self.kd * de)
        if self.u_limit is not None:
            u = float(np.clip(u, -self.u_limit, self.u_limit))
        return u


def pd_filter_steps(filter_s: float, period_s: float) -> int:
    """Control periods of a PD's z_x filter of ``filter_s`` seconds: the nearest whole number, at least 1."""
    return max(1, int(round(filter_s / period_s)))
