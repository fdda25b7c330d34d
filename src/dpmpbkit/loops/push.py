"""Push tests (experiments E5-E8): stand, push the chest, let a controller keep the balance.

One trial: the robot is stood up (settling), then held at theta_ref = 0 for
``standing_steps`` control steps while the controller follows along (its LSTM state is
carried); the mean observed ZMP over those steps is the standing ZMP (z_ref, and the
offset removed from z_x in E_z). The push then starts at a seeded random phase within
the first control period, and the controller acts for ``steps`` control steps. Trials
differ by seeded sensor noise and push phase.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..analysis.metrics import zmp_error
from ..config import PushParams
from ..control import PDController, check_controller
from ..io import read_npz, write_npz
from ..robot import ZMP, BodyState, Plant, PlantKind
from .driver import drive


@dataclass
class PushRecord:
    """Raw trajectories of the trials of one push test.

    ``s`` (trials, steps + 1, N_s): the state when the push starts, then after every
    control step; ``u`` (trials, steps): the commands; ``z_offset`` (trials, 2): the
    standing ZMP; ``fall_step`` (trials,): the control step after which the robot had
    fallen, or -1; ``diverged`` (trials,): the fall was a diverged simulation (counted as a
    fall from that step). From a fall to the end of the trial, s and u are NaN.
    """

    s: np.ndarray
    u: np.ndarray
    z_offset: np.ndarray
    fall_step: np.ndarray
    push_delay_s: np.ndarray
    diverged: np.ndarray
    info: dict = field(default_factory=dict)

    @property
    def falls(self) -> int:
        return int((self.fall_step >= 0).sum())

    def save(self, path: str | Path) -> None:
        """Write the record as .npz atomically."""
        write_npz(path, dict(s=self.s, u=self.u, z_offset=self.z_offset, fall_step=self.fall_step,
                             push_delay_s=self.push_delay_s, diverged=self.diverged))

    @classmethod
    def load(cls, path: str | Path) -> "PushRecord":
        z = read_npz(path, "push record", "push")
        return cls(z["s"], z["u"], z["z_offset"], z["fall_step"], z["push_delay_s"], z["diverged"])


def trial_seeds(seed: int, trial: int) -> tuple[int, float]:
    """Trial ``trial`` of a push test of ``seed``: its robot's seed and the push's delay's draw in [0, 1)."""
    seeds = np.random.SeedSequence([seed, trial]).spawn(2)
    return int(seeds[0].generate_state(1)[0]), float(np.random.default_rng(seeds[1]).uniform(0.0, 1.0))


def push_test(
    plant: PlantKind,
    push: PushParams,
    body: BodyState,
    make_controller: Callable[[], object],
    force_n: float,
    trials: int,
    steps: int,
    seed: int,
    duration_s: float | None = None,
    direction: tuple[float, float, float] = (1.0, 0.0, 0.0),
    link: str | None = None,
    progress: bool = False,
    label: str = "push",
    on_trial_start: Callable[[Plant, int], None] | None = None,
) -> PushRecord:
    """Run ``trials`` push trials on ``plant`` in ``body`` with controllers from ``make_controller()``
    (see :class:`dpmpbkit.control.Controller`); ``push`` gives the standing steps, the push
    phase range and, unless given here, the duration and the link pushed.
    ``on_trial_start(robot, trial)`` sees each trial's robot before it is stood up (a
    camera attaches there)."""
    from tqdm import tqdm  # text bars (CLI); notebooks pass progress=False

    duration_s = push.duration_s if duration_s is None else duration_s
    link = push.link if link is None else link
    s_all, u_all, offsets, fall_step, delays, diverged = [], [], [], [], [], []
    for trial in tqdm(range(trials), desc=label, disable=not progress, leave=False):
        robot_seed, draw = trial_seeds(seed, trial)
        robot = plant(body, robot_seed)
        delay = draw * push.max_push_delay_s
        if on_trial_start is not None:
            on_trial_start(robot, trial)
        obs = robot.reset()
        standing = []
        for _ in range(push.standing_steps):
            standing.append((obs, 0.0))
            obs = robot.step(0.0)
            if robot.fallen:
                what = "simulation diverged" if robot.diverged else "robot fell"
                raise RuntimeError(f"the {what} while standing in {body.name} before the push "
                                   "(no controller acted yet): this body state cannot stand")
        z_ref = np.mean([s[ZMP] for s, _ in standing], axis=0)
        controller = make_controller()
        check_controller(controller)
        controller.reset(z_ref)
        for s, u in standing:
            controller.record(s, u)
        robot.schedule_push(force_n, duration_s, direction, delay, link)
        s_tr, u_tr = [obs], []

        def on_sample(t, obs, u):
            u_tr.append(u)
            if t:
                s_tr.append(obs)

        last, fell = drive(robot, obs, steps, lambda obs: float(controller.act(obs)), on_sample, stand_up=False)
        if fell >= 0:  # from the fall to the end of the trial, s and u are NaN
            s_tr.append(np.full_like(obs, np.nan))
            u_tr.extend([np.nan] * (steps - len(u_tr)))
            s_tr.extend([np.full_like(obs, np.nan)] * (steps + 1 - len(s_tr)))
        else:
            s_tr.append(last)
        s_all.append(np.array(s_tr))
        u_all.append(np.array(u_tr))
        offsets.append(z_ref)
        fall_step.append(fell)
        delays.append(delay)
        diverged.append(fell >= 0 and robot.diverged)
    return PushRecord(np.array(s_all), np.array(u_all), np.array(offsets), np.array(fall_step), np.array(delays),
                      np.array(diverged, dtype=bool),
                      info={"period_s": plant.control_period_s, "force_n": force_n, "duration_s": duration_s,
                            "link": link, "body": body.name})


def tune_pd(plant: PlantKind, push: PushParams, body: BodyState, seed: int,
            progress: bool = True, filter_steps: int = 1) -> dict:
    """The strongest PD we can honestly make: grid search of (K_P, K_D) on push trials of their own seed,
    the PD reading z_x through its filter of ``filter_steps`` periods (:class:`PDController`).

    Returns the best gains (fewest falls, then lowest mean E_z: :func:`choose_candidate`) and the
    table of every pair.
    """
    gains = list(itertools.product(push.pd_tuning_kp, push.pd_tuning_kd))
    factories = [functools.partial(PDController, kp, kd, plant.control_period_s, filter_steps=filter_steps)
                 for kp, kd in gains]
    choice = choose_candidate(plant, push, body, factories, seed, progress=progress, label="tune PD")
    table = [{"kp": kp, "kd": kd, "E_z": e_z, "falls": falls}
             for (kp, kd), e_z, falls in zip(gains, choice["tuning_E_z"], choice["tuning_falls"])]
    best = table[choice["chosen"]]
    return {"kp": best["kp"], "kd": best["kd"], "tuning_E_z": best["E_z"], "table": table}


def choose_candidate(plant: PlantKind, push: PushParams, body: BodyState, factories: list, seed: int,
                     progress: bool = False, label: str = "candidates") -> dict:
    """The controller of ``factories`` (the PD's gain pairs; or one per trained candidate model, ours)
    that does best on push trials of ``seed`` (``push.pd_tuning_trials`` of them): fewest falls,
    then lowest mean E_z, the first of equals; so a learned controller's free choice is made as the
    PD's gains are. Returns the chosen index and each candidate's tuning E_z and falls."""
    from tqdm import tqdm  # text bars (CLI); notebooks pass progress=False

    table = []
    for factory in tqdm(factories, desc=label, disable=not progress):
        rec = push_test(plant, push, body, factory, push.force_n, push.pd_tuning_trials, push.steps, seed)
        table.append({"E_z": float(zmp_error(rec.s, rec.z_offset, rec.fall_step).mean()), "falls": rec.falls})
    chosen = min(range(len(table)), key=lambda k: (table[k]["falls"], table[k]["E_z"]))
    return {"chosen": chosen, "tuning_E_z": [r["E_z"] for r in table], "tuning_falls": [r["falls"] for r in table]}
