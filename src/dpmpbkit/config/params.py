"""Everything in params.yaml, one section each, with the checks across sections."""

from __future__ import annotations

from dataclasses import dataclass

from .base import _check
from .myoleg import MyoLegParams, MyoLegStudyParams
from .sections import (CollectParams, ControlParams, ControlRateParams, DrawnStatesParams, GeneralisationParams,
                       ModelParams, OnlineParams, PushParams, RenderParams, RobotParams, ShoeExperimentParams,
                       ShoeParams, TrainParams, TrainRunParams)


@dataclass(frozen=True)
class Params:
    """Everything in params.yaml."""

    seed: int
    robot: RobotParams
    shoes: dict[str, ShoeParams]
    collect: CollectParams
    model: ModelParams
    train: TrainParams
    online: OnlineParams
    control: ControlParams
    push: PushParams
    shoe_experiment: ShoeExperimentParams
    train_runs: dict[str, TrainRunParams]
    drawn_states: DrawnStatesParams
    generalisation: GeneralisationParams
    control_rate: ControlRateParams
    render: RenderParams
    myoleg: MyoLegParams
    myoleg_study: MyoLegStudyParams

    def __post_init__(self):
        _check(0 <= self.seed < 2 ** 32, "seed", "must be in [0, 2**32) (one 32-bit word of every seed stream)")
        for run, spec in self.train_runs.items():
            _check(spec.data in (*self.collect.methods, "shoes", "drawn"), f"train_runs.{run}.data",
                   f"{spec.data!r} is not a collection method of collect.methods, shoes nor drawn")
            _check(spec.open_loop_steps < self.train.sequence_length, f"train_runs.{run}.open_loop_steps",
                   f"must be < train.sequence_length ({self.train.sequence_length}): the rollout ends a window")
        rates = self.control_rate.periods_s
        _check(abs(rates[0] - self.robot.control_period_s) < 1e-12, "control_rate.periods_s",
               f"the first period must be robot.control_period_s ({self.robot.control_period_s}): E1-E9's rate")
        _check(self.control_rate.online_buffer_steps[0] == self.online.n_max, "control_rate.online_buffer_steps",
               f"the first must be online.n_max ({self.online.n_max}): E1-E9's buffer")
        for period in rates:
            n = period / self.robot.timestep_s
            _check(abs(n - round(n)) < 1e-9, "control_rate.periods_s",
                   f"{period} s is not a whole number of physics steps of {self.robot.timestep_s} s")
        for name, design in self.generalisation.designs.items():
            _check(design.run in self.train_runs, f"generalisation.designs.{name}.run",
                   f"{design.run!r} is not a run of train_runs")
            for member in design.members:
                _check(self.train_runs.get(member) == self.train_runs[design.run],
                       f"generalisation.designs.{name}.members",
                       f"{member!r} must be a run of train_runs with the same data, method, learn_pb and "
                       f"open_loop_steps as {design.run!r} (an ensemble member differs only by its training seed)")
        _check(self.collect.shoe in self.shoes, "collect.shoe", f"{self.collect.shoe!r} is not in shoes")
        for shoe in self.shoe_experiment.train_shoes:
            _check(shoe in self.shoes, "shoe_experiment.train_shoes", f"{shoe!r} is not in shoes")
        postures = self.shoe_experiment.postures
        for key, name in [("online_start", self.shoe_experiment.online_start)] + [
            ("online_tests", n) for n in self.shoe_experiment.online_tests
        ] + [("pushes", p[0]) for p in self.shoe_experiment.pushes]:
            shoe, _, posture = name.partition("/")
            _check(
                shoe in self.shoes and posture in postures,
                f"shoe_experiment.{key}",
                f"{name!r} is not <shoe>/<posture> with a known shoe and posture",
            )
        study = self.myoleg_study
        for run, data in study.train_runs.items():
            _check(run in self.train_runs and self.train_runs[run].data == data, f"myoleg_study.train_runs.{run}",
                   f"must name a run of train_runs with its data ({data!r})")
        _check(study.collect.shoe == self.myoleg.floor, "myoleg_study.collect.shoe",
               f"{study.collect.shoe!r} is not myoleg.floor ({self.myoleg.floor!r}): MyoLeg stands on its one floor")
        n = study.push.duration_s / self.myoleg.timestep_s
        _check(abs(n - round(n)) < 1e-9, "myoleg_study.push.duration_s", "must be a whole number of physics steps")
