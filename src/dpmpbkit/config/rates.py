"""E10's control rates: the study's sections rescaled to another control period, keeping its seconds."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from .experiments import ControlRateParams
from .sections import CollectParams, OnlineParams, PushParams, RobotParams, TrainParams


@dataclass(frozen=True)
class RateSetting:
    """The study at one control period: its robot, collection, training and push sections,
    ``factor`` control steps per step of the base rate, and its long DPMPB horizon (steps)."""

    period_s: float
    factor: float
    robot: RobotParams
    collect: CollectParams
    train: TrainParams
    push: PushParams
    long_horizon_steps: int


def rate_factor(index: int, rate: ControlRateParams) -> float:
    """k, the control steps of period ``rate.periods_s[index]`` per step of the base rate (the first period)."""
    return rate.periods_s[0] / rate.periods_s[index]


def _steps(n: int, k: float) -> int:
    return max(1, int(round(n * k)))


def rate_online(index: int, online: OnlineParams, rate: ControlRateParams) -> OnlineParams:
    """The online PB update (E4) at period ``rate.periods_s[index]``, keeping its seconds.

    N_thre, N_max (= N_batch) and the updates of one adaptation are multiplied by k, so the
    buffer holds the same 10 s of robot time and the adaptation lasts as long. There is one
    update per new sample, k times as many per second, so the learning rate is divided by k:
    p moves about as far per second as at the base rate.
    """
    k = rate_factor(index, rate)
    return dataclasses.replace(online, n_thre=_steps(online.n_thre, k), n_max=_steps(online.n_max, k),
                               n_batch=_steps(online.n_batch, k), online_steps=_steps(online.online_steps, k),
                               learning_rate=online.learning_rate / k)


def rate_setting(index: int, robot: RobotParams, collect: CollectParams, train: TrainParams, push: PushParams,
                 rate: ControlRateParams) -> RateSetting:
    """The sections of period ``rate.periods_s[index]``, rescaled from the base rate's (the first period).

    With k = base period / period control steps per base step: steps per body state,
    N_cnt, training windows (length, stride, held-out blocks), standing steps and trial
    steps are multiplied by k, so they cover the same seconds. The Proposed policy's
    increments Random(-d, d) are independent per step, so the spread they add over a
    second grows as sqrt(steps); C^init_diff and the Random step are divided by sqrt(k)
    and C_diff by k sqrt(k), which keeps the spread of theta_ref added per second, and its
    growth over the 60 s, as at the base rate. theta_min/max and the push (its force,
    duration and phase range, in seconds) stay. The online update: :func:`rate_online`.
    """
    period = rate.periods_s[index]
    k = rate_factor(index, rate)

    def steps(n: int) -> int:
        return _steps(n, k)

    root = math.sqrt(k)
    return RateSetting(
        period, k, dataclasses.replace(robot, control_period_s=period),
        dataclasses.replace(collect, steps_per_state=steps(collect.steps_per_state), n_cnt=steps(collect.n_cnt),
                            c_init_diff_rad=collect.c_init_diff_rad / root, c_diff_rad=collect.c_diff_rad / (k * root),
                            random_step_rad=collect.random_step_rad / root),
        dataclasses.replace(train, epochs=rate.train_epochs[index], sequence_length=steps(train.sequence_length),
                            window_stride=steps(train.window_stride), holdout_block=steps(train.holdout_block)),
        dataclasses.replace(push, standing_steps=steps(push.standing_steps), steps=steps(push.steps),
                            trials=rate.trials), rate.long_horizon_steps[index])
