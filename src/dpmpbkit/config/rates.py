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
    ``factor`` control steps per step of the base rate, and its long DPMPB horizon (steps);
    ``train`` and the horizon are None at a rate without a model of its own."""

    period_s: float
    factor: float
    robot: RobotParams
    collect: CollectParams
    train: TrainParams | None
    push: PushParams
    long_horizon_steps: int | None


def rate_factor(index: int, rate: ControlRateParams) -> float:
    """k, the control steps of period ``rate.periods_s[index]`` per step of the base rate (the first period)."""
    return rate.periods_s[0] / rate.periods_s[index]


def _steps(n: int, k: float) -> int:
    return max(1, int(round(n * k)))


def rate_online(index: int, online: OnlineParams, rate: ControlRateParams) -> OnlineParams:
    """The online PB update (E4) at period ``rate.periods_s[index]``, keeping its seconds.

    N_thre and the updates of one adaptation are multiplied by k, so the adaptation waits
    and lasts as long in robot time. There is one update per new sample, k times as many
    per second, so the learning rate is divided by k: p moves about as far per second as
    at the base rate. N_max = N_batch, the buffer, is ``rate.online_buffer_steps[index]``:
    the base rate's seconds where the update fits beside the control step, shorter where
    it does not (an update costs in proportion to its buffer; README, E10).
    """
    if not rate.own_model(index):
        raise ValueError(f"control_rate: the rate of {rate.periods_s[index]} s has no model of its own to adapt")
    k = rate_factor(index, rate)
    buffer = rate.online_buffer_steps[index]
    return dataclasses.replace(online, n_thre=_steps(online.n_thre, k), n_max=buffer, n_batch=buffer,
                               online_steps=_steps(online.online_steps, k), learning_rate=online.learning_rate / k)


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
    root = math.sqrt(k)
    train_here = (dataclasses.replace(train, epochs=rate.train_epochs[index], sequence_length=_steps(train.sequence_length, k),
                                      window_stride=_steps(train.window_stride, k),
                                      holdout_block=_steps(train.holdout_block, k))
                  if rate.own_model(index) else None)
    return RateSetting(
        period, k, dataclasses.replace(robot, control_period_s=period),
        dataclasses.replace(collect, steps_per_state=_steps(collect.steps_per_state, k), n_cnt=_steps(collect.n_cnt, k),
                            c_init_diff_rad=collect.c_init_diff_rad / root, c_diff_rad=collect.c_diff_rad / (k * root),
                            random_step_rad=collect.random_step_rad / root),
        train_here, dataclasses.replace(push, standing_steps=_steps(push.standing_steps, k), steps=_steps(push.steps, k),
                            trials=rate.trials), rate.long_horizon_steps[index])
