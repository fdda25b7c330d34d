"""Body states: posture (spine, elbow), calibration offset and shoe, and the sets of them
the experiments use."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import CollectParams, DrawnStatesParams, ShoeExperimentParams


@dataclass(frozen=True)
class BodyState:
    """A body state of the robot: upper-body posture, calibration offset and shoe.

    ``spine_pitch_deg`` is theta_s-p, ``ankle_offset_deg`` theta^offset_a-p,
    ``elbow_pitch_deg`` theta_e-p (both elbows).
    """

    spine_pitch_deg: float
    ankle_offset_deg: float
    elbow_pitch_deg: float
    shoe: str

    @property
    def name(self) -> str:
        parts = [f"spine{self.spine_pitch_deg:+g}", f"offset{self.ankle_offset_deg:+g}"]
        if self.elbow_pitch_deg:
            parts.append(f"elbow{self.elbow_pitch_deg:+g}")
        parts.append(self.shoe)
        return "_".join(parts)

    @property
    def label(self) -> str:
        """For figures and tables, e.g. "spine +2.5°, offset -1°, Hard-Bare"."""
        parts = [f"spine {self.spine_pitch_deg:+g}°", f"offset {self.ankle_offset_deg:+g}°"]
        if self.elbow_pitch_deg:
            parts.append(f"elbow {self.elbow_pitch_deg:+g}°")
        return ", ".join(parts + [self.shoe])


# What the robot supports (robot/mjcf.py): the spine servo's joint range, the elbows', and
# for the calibration offset the lean the feet can carry: the ZMP reaches 0.14 m ahead of
# the ankle with the centre of mass 0.96 m up, atan(0.14 / 0.96) = 8.3 deg.
SPINE_PITCH_RANGE_DEG = (-34.0, 34.0)
ELBOW_PITCH_RANGE_DEG = (-137.0, 5.0)
ANKLE_OFFSET_RANGE_DEG = (-8.0, 8.0)


def check_body_state(spine_pitch_deg: float, ankle_offset_deg: float, elbow_pitch_deg: float) -> None:
    """ValueError naming the first angle outside what the robot supports (or not finite)."""
    for name, value, (low, high) in (("spine pitch", spine_pitch_deg, SPINE_PITCH_RANGE_DEG),
                                     ("ankle offset", ankle_offset_deg, ANKLE_OFFSET_RANGE_DEG),
                                     ("elbow pitch", elbow_pitch_deg, ELBOW_PITCH_RANGE_DEG)):
        if not low <= value <= high:  # also false for NaN
            raise ValueError(f"{name} {value:g} deg (must be in [{low:g}, {high:g}] deg for this robot)")


def sim_body_states(collect: CollectParams) -> list[BodyState]:
    """The grid of E1: every (spine pitch, ankle offset) pair, on the collection shoe."""
    return [BodyState(sp, off, 0.0, collect.shoe) for sp in collect.spine_pitch_deg for off in collect.ankle_offset_deg]


def drawn_body_states(drawn: DrawnStatesParams, shoe: str, seed: np.random.SeedSequence) -> list[BodyState]:
    """Ours (E9): ``n_states`` body states drawn by a Latin hypercube: each axis cut into
    n_states equal strata with exactly one state in each (so no axis has a gap wider than
    two strata), paired at random across the axes. ``drawn.placement`` "stratum": each value
    uniform inside its stratum; "lattice": on the n evenly spaced levels from the low to the
    high end (both ends included, so the range's edges are trained). Rounded to 0.01 deg."""
    rng = np.random.default_rng(seed)
    n = drawn.n_states
    axes = []
    for lo, hi in (drawn.spine_pitch_range_deg, drawn.ankle_offset_range_deg):
        if drawn.placement == "lattice":
            unit = rng.permutation(n) / (n - 1)
        else:
            unit = (rng.permutation(n) + rng.uniform(size=n)) / n
        axes.append(np.round(lo + unit * (hi - lo), 2))
    return [BodyState(float(sp), float(off), 0.0, shoe) for sp, off in zip(*axes)]


def nearest_state_index(grid_deg: np.ndarray, state_deg) -> int:
    """The row of ``grid_deg`` (K, 2) nearest to (spine, offset) ``state_deg`` (degrees, Euclidean)."""
    return int(np.argmin(np.linalg.norm(np.asarray(grid_deg, float) - np.asarray(state_deg, float), axis=1)))


def shoe_state_names(experiment: ShoeExperimentParams) -> list[str]:
    """The trained states of E8, "<shoe>/<posture>" (12 with the paper's shoes and postures)."""
    return [f"{shoe}/{posture}" for shoe in experiment.train_shoes for posture in experiment.postures]


def shoe_body_state(experiment: ShoeExperimentParams, shoes, name: str) -> BodyState:
    """"<shoe>/<posture>" (e.g. "Soft-Pink/U") as a body state (no calibration offset);
    ``shoes`` are the known shoe names."""
    shoe, _, posture = name.partition("/")
    postures = experiment.postures
    if shoe not in shoes or posture not in postures:
        raise ValueError(f"{name!r} is not <shoe>/<posture> with a shoe of {sorted(shoes)} "
                         f"and a posture of {sorted(postures)}")
    spine, elbow = postures[posture]
    return BodyState(spine, 0.0, elbow, shoe)


def shoe_state_name(experiment: ShoeExperimentParams, body: BodyState) -> str:
    """The "<shoe>/<posture>" name of a body state of E8 (the inverse of :func:`shoe_body_state`)."""
    for name, (spine, elbow) in experiment.postures.items():
        if spine == body.spine_pitch_deg and elbow == body.elbow_pitch_deg:
            return f"{body.shoe}/{name}"
    return f"{body.shoe}/spine{body.spine_pitch_deg:+g}_elbow{body.elbow_pitch_deg:+g}"
