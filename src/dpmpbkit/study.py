"""The robot the study runs on (floor 2.5: config and robot), and the sections of params.yaml that belong to it:
our humanoid with collect/push/train, or MyoLeg (E11) with myoleg_study's."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from .config import CollectParams, DrawnStatesParams, GeneralisationParams, Params, PushParams, TrainParams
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


def study_of(robot: str, params: Params) -> Study:
    """The study on ``robot`` ("humanoid": ours, E1-E10; "myoleg": E11)."""
    if robot == "humanoid":
        return Study(humanoid_kind(params.robot, params.shoes), params.collect, params.push, params.train,
                     params.drawn_states, params.generalisation)
    if robot == "myoleg":
        s = params.myoleg_study
        return Study(myoleg_kind(params.myoleg), s.collect, s.push, dataclasses.replace(params.train, epochs=s.train_epochs),
                     s.drawn_states, s.generalisation)
    raise ValueError(f"unknown robot {robot!r}; choose from {ROBOTS}")
