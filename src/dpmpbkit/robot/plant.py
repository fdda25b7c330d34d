"""The robot protocol every loop, stage and controller drives, written down once.

A *plant* is one robot in one body state (:class:`Plant`); a :class:`PlantKind` makes
plants and says what a loop must know before it has one (its name in data and model files,
its control period, the labels of s). Our humanoid (:func:`humanoid_kind`) and MyoLeg
(:func:`myoleg_kind`) both implement it; no loop knows which one it drives.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np

from ..config import MyoLegParams, RobotParams, ShoeParams
from .body_state import BodyState


class Plant(Protocol):
    """One robot in one body state, deterministic for its seed."""

    body_state: BodyState
    diverged: bool
    frame_hook: Callable[[], None] | None  # called every frame_every_steps physics steps (a camera)
    frame_every_steps: int

    def reset(self) -> np.ndarray:
        """Stand up in the body state at theta_ref = 0; return s = (z, f, l)."""

    def step(self, theta_ref: float) -> np.ndarray:
        """Hold theta_ref (rad) for one control period; return s."""

    def schedule_push(self, force_n: float, duration_s: float, direction: tuple[float, float, float] = (1.0, 0.0, 0.0),
                      delay_s: float = 0.0, link: str = "chest") -> int:
        """Push ``link`` along ``direction`` (forward, left, up: the robot's own axes) during the next steps."""

    def sensor_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high): what s can read."""

    def support_points_xy(self) -> np.ndarray:
        """(K, 2) world x-y points whose convex hull is the support polygon now (a camera draws it)."""

    def zmp_true(self) -> np.ndarray:
        """The ZMP (centre of pressure) now, noise-free, world x-y (m); NaN with no floor contact."""

    @property
    def fallen(self) -> bool:
        """True once the robot has fallen (or its simulation diverged)."""


@dataclass(frozen=True)
class PlantKind:
    """Makes plants of one robot: ``kind(body, seed)`` is a :class:`Plant`."""

    name: str  # recorded in data and model files: a model drives only the robot it learned
    control_period_s: float
    timestep_s: float
    state_labels: tuple[str, ...]
    links: tuple[str, ...]  # bodies a push may act on
    make: Callable[[BodyState, int], Plant]
    check_body_state: Callable[[BodyState], None]  # ValueError naming what this robot cannot take
    axis_labels: tuple[str, str]  # what a body state's spine_pitch_deg and ankle_offset_deg are on it
    spine_words: tuple[str, str]  # spine_pitch_deg on it in words, long and short ("spine pitch", "spine")
    forward_xy: tuple[float, float]  # the robot's forward direction in the world's x-y (a camera films it from the side)
    camera_lookat_m: tuple[float, float, float]  # where a camera looks (world, m)

    def __call__(self, body: BodyState, seed: int) -> Plant:
        return self.make(body, seed)


def humanoid_kind(robot: RobotParams, shoes: dict[str, ShoeParams]) -> PlantKind:
    """Our simulated humanoid (robot/humanoid.py)."""
    from .body_state import check_body_state
    from .humanoid import Humanoid
    from .layout import ROBOT_NAME, STATE_LABELS
    from .mjcf import LINKS

    def check(body: BodyState) -> None:
        check_body_state(body.spine_pitch_deg, body.ankle_offset_deg, body.elbow_pitch_deg)
        if body.shoe not in shoes:
            raise ValueError(f"shoe {body.shoe!r} is not defined; known shoes: {sorted(shoes)}")

    return PlantKind(ROBOT_NAME, robot.control_period_s, robot.timestep_s, STATE_LABELS, tuple(LINKS),
                     lambda body, seed: Humanoid(robot, shoes, body, seed), check,
                     (r"spine pitch $\theta_{s-p}$", r"ankle offset $\theta^{offset}_{a-p}$"), ("spine pitch", "spine"), (1.0, 0.0),
                     (0.0, 0.0, 0.8))


def myoleg_kind(myoleg: MyoLegParams) -> PlantKind:
    """MyoSuite's MyoLeg on its ankle muscles (robot/myoleg.py)."""
    from . import myoleg as module

    return PlantKind(module.ROBOT_NAME, myoleg.control_period_s, myoleg.timestep_s, module.state_labels(myoleg),
                     module.LINKS, lambda body, seed: module.MyoLeg(myoleg, body, seed),
                     lambda body: module.check_body_state(myoleg, body),
                     ("torso lean (hip flexion)", r"ankle offset $\theta^{offset}_{a-p}$"), ("torso lean", "lean"),
                     tuple(float(v) for v in module.FORWARD_LEFT_UP[0, :2]), module.CAMERA_LOOKAT_M)
