"""The MyoLeg plant (E11): MyoSuite's musculoskeletal legs from ``myo-sim``, set up to stand
on its ankle muscles under a muscle-length controller (SPEC section 11), and E11's own
experiment constants."""

from __future__ import annotations

from dataclasses import dataclass

from .base import _check
from .experiments import DrawnStatesParams, GeneralisationParams
from .sections import CollectParams, NoiseParams, PushParams


@dataclass(frozen=True)
class MyoLegStanceParams:
    """The standing posture the muscle-length controller holds (rad, MyoLeg's joint signs)."""

    ankle_rad: float  # dorsiflexion: the body leans forward over its feet
    knee_rad: float
    hip_rad: float  # hip flexion; a body state's torso lean adds to it

    def __post_init__(self):
        for name in ("ankle_rad", "knee_rad", "hip_rad"):
            _check(abs(getattr(self, name)) < 0.5, name, "must be within +-0.5 rad of upright")


@dataclass(frozen=True)
class MyoLegSettleParams:
    """How MyoLeg is stood up after every reset: its pelvis held in place while the muscles
    activate, then the ankles damped while the body finds its lean, then free."""

    hold_s: float
    damped_s: float
    free_s: float
    ankle_damping_nms_per_rad: float

    def __post_init__(self):
        for name in ("hold_s", "damped_s", "free_s", "ankle_damping_nms_per_rad"):
            _check(getattr(self, name) >= 0, name, "must be >= 0")


@dataclass(frozen=True)
class MyoLegParams:
    """The MyoLeg plant: model, held joints, posture controller, sensors, falls."""

    model: str  # myo_sim.load_spec's name
    timestep_s: float
    control_period_s: float
    muscle_control_period_s: float  # the low-level muscle-length controller's period
    command_ramp_s: float
    stance: MyoLegStanceParams
    held_joints: tuple[str, ...]  # per leg (suffix _l, _r), held at the stance by joint equalities
    ankle_muscles: tuple[str, ...]  # per leg: the muscles under the muscle-length controller
    state_muscles: tuple[str, ...]  # per leg: the muscles whose tension and length are in s
    plantarflexors: tuple[str, ...]  # per leg: the muscles a plantarflexor weakness scales
    length_gain_per_m: float  # k_p of a = clip(a0 + k_p (l - l_target) + k_d dl/dt, 0, 1)
    velocity_gain_s_per_m: float  # k_d
    baseline_activation: float  # a0
    excitation_noise: float  # std of the seeded Gaussian noise on every muscle's excitation
    floor: str  # the name of the foot-floor contact (a body state's shoe)
    floor_solref: tuple[float, float]
    settle: MyoLegSettleParams
    fall_tilt_deg: float
    fall_height_m: float
    load_height_m: float  # a torso load's height above the torso's origin
    noise: NoiseParams

    def __post_init__(self):
        _check(0 < self.timestep_s <= 0.002, "timestep_s", "must be in (0, 0.002] s")
        for name in ("control_period_s", "muscle_control_period_s"):
            n = getattr(self, name) / self.timestep_s
            _check(n >= 1 and abs(n - round(n)) < 1e-9, name, "must be a whole number (>= 1) of physics steps")
        n = self.control_period_s / self.muscle_control_period_s
        _check(abs(n - round(n)) < 1e-9, "muscle_control_period_s", "must divide control_period_s")
        _check(self.command_ramp_s >= 0, "command_ramp_s", "must be >= 0")
        for name in ("held_joints", "ankle_muscles", "state_muscles"):
            _check(len(getattr(self, name)) > 0, name, "needs at least one name")
        for muscle in self.state_muscles + self.plantarflexors:
            _check(muscle in self.ankle_muscles, "state_muscles", f"{muscle!r} is not one of ankle_muscles")
        _check(self.length_gain_per_m > 0, "length_gain_per_m", "must be > 0")
        _check(self.velocity_gain_s_per_m >= 0, "velocity_gain_s_per_m", "must be >= 0")
        _check(0 <= self.baseline_activation < 1, "baseline_activation", "must be in [0, 1)")
        _check(self.excitation_noise >= 0, "excitation_noise", "must be >= 0")
        _check(self.floor_solref[0] > 0, "floor_solref", "the time constant must be > 0")
        _check(0 < self.fall_tilt_deg < 90, "fall_tilt_deg", "must be in (0, 90)")
        _check(self.fall_height_m > 0, "fall_height_m", "must be > 0")


@dataclass(frozen=True)
class MyoLegBodyChangeParams:
    """E11's measurement of what each body change does to MyoLeg's push response (None
    controller) and of its CoP response to a step of theta_ref."""

    loads: tuple[tuple[float, float], ...]  # torso loads: (mass kg, forward of the torso m)
    plantarflexor_scales: tuple[float, ...]  # every plantarflexor's force x this (MyoSuite's sarcopenia: 0.5)
    trials: int
    step_rad: float  # theta_ref step of the step response (+ and -)
    step_s: float  # how long the step response is recorded
    sample_s: float  # its sampling period (finer than the control period)

    def __post_init__(self):
        for kg, _ in self.loads:
            _check(kg > 0, "loads", "a load's mass must be > 0 kg")
        for scale in self.plantarflexor_scales:
            _check(0 < scale <= 1, "plantarflexor_scales", "must be in (0, 1]")
        _check(self.trials >= 2, "trials", "must be >= 2 (a spread over trials)")
        _check(self.step_rad > 0, "step_rad", "must be > 0")
        _check(self.step_s > 0 and 0 < self.sample_s <= self.step_s, "sample_s", "must be in (0, step_s]")


@dataclass(frozen=True)
class MyoLegStudyParams:
    """E11: the study's experiments on MyoLeg, with the constants this plant needs."""

    collect: CollectParams  # spine_pitch_deg is the torso lean (hip flexion), shoe the floor
    push: PushParams  # body_state_deg (lean, offset); link a MyoLeg body
    train_epochs: int
    train_runs: dict[str, str]  # the runs of train_runs trained on MyoLeg -> their data (train_runs' data)
    drawn_states: DrawnStatesParams  # ours (E9 on MyoLeg): spine_pitch_range_deg is the torso lean's
    generalisation: GeneralisationParams  # E9 on MyoLeg: its grid (lean, offset), designs and settings
    online_test_states_deg: tuple[tuple[float, float], ...]  # E4 on MyoLeg: (lean, offset) of online p
    body_changes: MyoLegBodyChangeParams

    def __post_init__(self):
        _check(self.train_epochs >= 1, "train_epochs", "must be >= 1")
        for name, design in self.generalisation.designs.items():
            for run in design.runs:
                _check(run in self.train_runs, f"generalisation.designs.{name}",
                       f"run {run!r} is not trained on MyoLeg (myoleg_study.train_runs)")
