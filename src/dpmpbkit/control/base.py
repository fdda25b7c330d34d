"""The controller interface every push test and loop uses, and the None baseline.

A controller is any object with these three methods (:class:`Controller`), so an
experiment can run any of them on any robot that gives observations s and takes a
command u = theta_ref.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable


@runtime_checkable
class Controller(Protocol):
    """What a balance controller offers a loop (a push test, the Gymnasium environment).

    One controller object serves one trial. In a push test the loop calls, in this order:

    * ``reset(z_ref)``: a new trial starts. ``z_ref`` (m, shape (2,)): the ZMP (x, y)
      averaged over the steps the robot stood at theta_ref = 0 before the push; the
      balance target z^ref (the paper's standing ZMP).
    * ``record(s, u)``, once per standing step: the command ``u`` (rad) was applied at the
      state ``s`` by the loop, not by the controller, so a controller with memory (an LSTM
      state, a filter) can follow along before it acts.
    * ``act(s) -> u``, every control period (0.2 s at 5 Hz) from the push on: return the
      target ankle pitch theta_ref (rad, a float) for the state ``s``; the loop applies it
      for one control period. The controller should remember it as applied.

    ``s`` is a numpy array of 26 values, s = (z, f, l) in SI units: ``s[0:2]`` the ZMP
    (m; x forward), ``s[2:14]`` the 12 muscle tensions (N), ``s[14:26]`` the 12 muscle
    lengths (m) (``dpmpbkit.robot.STATE_LAYOUT`` names the slices). Example, an ankle PD
    on z_x::

        class AnklePD:
            def __init__(self, kp, kd, period_s):
                self.kp, self.kd, self.period_s = kp, kd, period_s
            def reset(self, z_ref):
                self.z_ref, self.previous = z_ref[0], None
            def record(self, s, u):
                self.previous = s[0] - self.z_ref
            def act(self, s):
                e = s[0] - self.z_ref
                de = 0.0 if self.previous is None else (e - self.previous) / self.period_s
                self.previous = e
                return self.kp * e + self.kd * de
    """

    def reset(self, z_ref) -> None: ...

    def record(self, s, u) -> None: ...

    def act(self, s) -> float: ...


def check_controller(controller) -> None:
    """TypeError naming what ``controller`` lacks of the :class:`Controller` protocol."""
    missing = [m for m in ("reset", "record", "act") if not callable(getattr(controller, m, None))]
    if missing:
        raise TypeError(f"{type(controller).__name__} is not a balance controller: it has no "
                        f"{', '.join(m + '()' for m in missing)} (needs reset(z_ref), record(s, u), act(s) -> "
                        "theta_ref; see dpmpbkit.control.Controller)")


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
