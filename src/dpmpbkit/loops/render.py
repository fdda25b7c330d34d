"""A push trial filmed: the same trial as :func:`~dpmpbkit.loops.push.push_test` (one trial,
the same seeds), with a camera taking a picture every 1/fps s of robot time."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..config import PushParams, RenderParams
from ..robot import BodyState, PlantKind
from ..robot.rendering import RobotCamera
from .push import PushRecord, push_test


@dataclass
class PushClip:
    frames: list[np.ndarray]  # RGB pictures (height, width, 3)
    frame_time_s: np.ndarray  # time of each picture after the push starts (s)
    support: list[np.ndarray]  # per picture: the support polygon's corners (K, 2), m
    zmp: np.ndarray  # per picture: the ZMP (2,), m
    record: PushRecord  # the trial (one), as push_test records it
    fps: float


def film_push(plant: PlantKind, push: PushParams, render: RenderParams,
              body: BodyState, make_controller: Callable[[], object], force_n: float, steps: int, seed: int,
              link: str | None = None, duration_s: float | None = None) -> PushClip:
    """Trial 0 of ``push_test(..., seed)`` on ``body`` with a camera: pictures from
    ``render.before_push_s`` before the push to the end of the trial."""
    frames, times, support, zmp = [], [], [], []
    every = max(1, int(round(1.0 / (render.fps * plant.timestep_s))))
    state = {}

    def attach(robot, trial):
        camera = RobotCamera(robot, render, plant)
        state.update(camera=camera, count=0)

        def take():
            times.append(state["count"] * every * plant.timestep_s)  # robot time since it stood still
            frames.append(camera.frame())
            hull, z = camera.support()
            support.append(hull)
            zmp.append(z)
            state["count"] += 1
        robot.frame_hook = take
        robot.frame_every_steps = every

    record = push_test(plant, push, body, make_controller, force_n, 1, steps, seed, duration_s=duration_s,
                       link=link, on_trial_start=attach)
    state["camera"].close()
    push_start = push.standing_steps * plant.control_period_s + float(record.push_delay_s[0])
    t = np.array(times) - push_start
    keep = t >= -render.before_push_s
    return PushClip([f for f, k in zip(frames, keep) if k], t[keep], [h for h, k in zip(support, keep) if k],
                    np.array(zmp)[keep], record, render.fps)
