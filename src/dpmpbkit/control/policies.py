"""Data-collection policies of the paper (section II-B): Random, Gradual, Proposed.

Each is a small seeded object with one method, :meth:`next`, that returns the next
target ankle pitch theta_ref (rad). They know nothing of the robot, so they can drive any
robot whose control input is one angle. Proposed, each control step::

    c <- c + 1;  d <- d + C_diff
    theta_ref <- theta_ref + |sin(pi c / N_cnt)| * Random(-d, d)
    theta_ref <- clip(theta_ref, theta_min, theta_max)

with c = 0 and d = C^init_diff at the start. Gradual drops the |sin| factor, Random
also drops the growth of d and uses Random(-random_step, random_step).
"""

from __future__ import annotations

import math

import numpy as np

from ..config import CollectParams


class CollectionPolicy:
    """Base of the three collection methods; ``theta_ref`` is the current command."""

    name = "base"

    def __init__(self, params: CollectParams, seed: int):
        self.params = params
        self.rng = np.random.default_rng(seed)
        self.c = 0  # time count c
        self.d = params.c_init_diff_rad  # maximum displacement d
        self.theta_ref = 0.0

    def _displacement(self) -> float:
        raise NotImplementedError

    def next(self) -> float:
        """Advance one control step and return the new theta_ref (rad), inside [theta_min, theta_max]."""
        step = self._displacement()
        p = self.params
        self.theta_ref = min(p.theta_max_rad, max(p.theta_min_rad, self.theta_ref + step))
        return self.theta_ref

    def restart_command(self) -> None:
        """After the robot fell and was stood up again: command standing, keep c and d."""
        self.theta_ref = 0.0


class RandomCollection(CollectionPolicy):
    """theta_ref <- theta_ref + Random(-random_step, random_step)."""

    name = "random"

    def _displacement(self) -> float:
        a = self.params.random_step_rad
        return float(self.rng.uniform(-a, a))


class GradualCollection(CollectionPolicy):
    """d grows by C_diff each step; theta_ref <- theta_ref + Random(-d, d)."""

    name = "gradual"

    def _displacement(self) -> float:
        self.c += 1
        self.d += self.params.c_diff_rad
        return float(self.rng.uniform(-self.d, self.d))


class ProposedCollection(CollectionPolicy):
    """Gradual, times |sin(pi c / N_cnt)|: violent and slow phases alternate."""

    name = "proposed"

    def _displacement(self) -> float:
        self.c += 1
        self.d += self.params.c_diff_rad
        gate = abs(math.sin(math.pi * self.c / self.params.n_cnt))
        return gate * float(self.rng.uniform(-self.d, self.d))


POLICIES = {cls.name: cls for cls in (RandomCollection, GradualCollection, ProposedCollection)}


def make_policy(method: str, params: CollectParams, seed: int) -> CollectionPolicy:
    """The collection policy called ``method`` ('random', 'gradual' or 'proposed')."""
    if method not in POLICIES:
        raise ValueError(f"unknown collection method {method!r}; choose from {sorted(POLICIES)}")
    return POLICIES[method](params, seed)
