"""The muscle-length servo's command ramp: how the ankle target moves to a new theta_ref."""

from __future__ import annotations

import math


class CommandRamp:
    """The servo's target (rad) moves to each new command along a ramp of ``ramp_steps`` physics
    steps, updated every ``chunk_steps`` (a real low-level controller interpolates instead of
    jumping), and the ramp lasts as long at every control rate: it runs on across control periods
    while the command is held, and a new command restarts it from where the target is. At 5 Hz
    (a period longer than the ramp) every ramp ends within its period.
    """

    def __init__(self, ramp_steps: int, chunk_steps: int):
        self.ramp, self.chunk = int(ramp_steps), int(chunk_steps)
        self.reset()

    def reset(self) -> None:
        """At the command 0, the ramp ended."""
        self.command = self.target = self._start = 0.0
        self._elapsed = self.ramp

    def segments(self, command: float, n: int) -> list[tuple[float, int]]:
        """(target, physics steps) for the next ``n`` physics steps under ``command``."""
        if command != self.command:
            self._start, self._elapsed = self.target, 0
        self.command, done, out = command, 0, []
        while done < n and self._elapsed < self.ramp:
            k = min(self.chunk, n - done, self.ramp - self._elapsed)
            self._elapsed += k
            g = math.gcd(self._elapsed, self.ramp)  # the fraction in lowest terms: the floats of j / chunks
            self.target = self._start + (command - self._start) * (self._elapsed // g) / (self.ramp // g)
            out.append((self.target, k))
            done += k
        if done < n:
            self.target = command
            out.append((command, n - done))
        return out
