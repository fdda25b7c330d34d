"""Where z (ZMP), f (muscle tensions) and l (muscle lengths) sit in the state s = (z, f, l)."""

from __future__ import annotations

from dataclasses import dataclass

from .mjcf import MUSCLE_NAMES

ROBOT_NAME = "humanoid"  # this plant's name in data and model files (a model drives only the robot it learned)
N_ZMP = 2
N_MUSCLES = len(MUSCLE_NAMES)
N_STATE = N_ZMP + 2 * N_MUSCLES  # s = (z, f, l), 26 values
N_CONTROL = 1  # u = theta_ref
STATE_LABELS = (
    ("z_x", "z_y")
    + tuple(f"f_{m.removeprefix('muscle_')}" for m in MUSCLE_NAMES)
    + tuple(f"l_{m.removeprefix('muscle_')}" for m in MUSCLE_NAMES)
)
ZMP = slice(0, N_ZMP)
TENSION = slice(N_ZMP, N_ZMP + N_MUSCLES)
LENGTH = slice(N_ZMP + N_MUSCLES, N_STATE)


@dataclass(frozen=True)
class StateLayout:
    """Where z (ZMP), f (muscle tension) and l (muscle length) sit in a state vector s."""

    zmp: slice
    tension: slice
    length: slice


STATE_LAYOUT = StateLayout(ZMP, TENSION, LENGTH)  # our robot's
