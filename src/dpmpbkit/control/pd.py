"""PD on the ZMP, the paper's baseline (PD1, PD2) and our tuned PD."""

from __future__ import annotations

import numpy as np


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
