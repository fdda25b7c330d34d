"""The robot the study runs on (floor 2.5: config and robot), and the sections of params.yaml that belong to it:
our humanoid with collect/push/train, or MyoLeg (E11) with myoleg_study's."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from .config import (CollectParams, DrawnStatesParams, GeneralisationParams, OnlineParams, Params, PushParams, TrainParams,
                     TrainRunParams)
from .robot import PlantKind, humanoid_kind, myoleg_kind

ROBOTS = ("humanoid", "myoleg")


@dataclass(frozen=True)
class Study:
    """A robot and the constants the study runs it with."""

    plant: PlantKind
    collect: CollectParams
    push: PushParams
    train: TrainParams
    drawn_states: DrawnStatesParams
    generalisation: GeneralisationParams
    online: OnlineParams  # E4: test_states_deg on this robot
    train_runs: dict[str, TrainRunParams]  # the training runs on this robot
    model_dir: str  # where the pipeline writes this robot's model files
    control_setup_path: str  # where E5 on this robot writes its tuned PD (metrics/..._control_setup.json)


def study_of(robot: str, params: Params) -> Study:
    """The study on ``robot`` ("humanoid": ours, E1-E10; "myoleg": E11)."""
    if robot == "humanoid":
        return Study(humanoid_kind(params.robot, params.shoes), params.collect, params.push, params.train,
                     params.drawn_states, params.generalisation, params.online, params.train_runs, "data/models",
                     "metrics/control_setup.json")
    if robot == "myoleg":
        s = params.myoleg_study
        return Study(myoleg_kind(params.myoleg), s.collect, s.push, dataclasses.replace(params.train, epochs=s.train_epochs),
                     s.drawn_states, s.generalisation,
                     dataclasses.replace(params.online, test_states_deg=s.online_test_states_deg),
                     {run: params.train_runs[run] for run in s.train_runs}, "data/myoleg/models",
                     "metrics/myoleg_control_setup.json")
    raise ValueError(f"unknown robot {robot!r}; choose from {ROBOTS}")
