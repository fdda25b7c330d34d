"""The controller interface every push test and loop uses, and the None baseline.

A controller is any object with these three methods (:class:`Controller`), so an
experiment can run any of them on any robot that gives observations s and takes a
command u = theta_ref.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable


@runtime_checkable
class Controller(Protocol):
    """What a balance controller offers a loop.

    * ``reset(z_ref)`` -- start a new trajectory; ``z_ref`` is the standing ZMP (m, 2 values);
    * ``record(s, u)`` -- the command ``u`` was applied at state ``s`` by someone else
      (e.g. while standing before a push), so a controller with memory can follow along;
    * ``act(s) -> u`` -- choose the command (theta_ref, rad) for the state ``s`` and
      remember it as applied.
    """

    def reset(self, z_ref) -> None: ...

    def record(self, s, u) -> None: ...

    def act(self, s) -> float: ...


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
