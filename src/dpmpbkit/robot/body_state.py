"""Body states: posture (spine, elbow), calibration offset and shoe, and the sets of them
the experiments use."""

from __future__ import annotations

from dataclasses import dataclass

from ..config import CollectParams, ShoeExperimentParams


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


def sim_body_states(collect: CollectParams) -> list[BodyState]:
    """The grid of E1: every (spine pitch, ankle offset) pair, on the collection shoe."""
    return [BodyState(sp, off, 0.0, collect.shoe) for sp in collect.spine_pitch_deg for off in collect.ankle_offset_deg]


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
