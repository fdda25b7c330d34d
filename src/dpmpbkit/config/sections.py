"""The sections of params.yaml as frozen dataclasses without defaults: params.yaml is the
one source of every value. Each checks its own values and names the key it rejects."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from .base import COLLECTION_METHODS, ConfigError, _check  # noqa: F401 (ConfigError re-exported)
from .experiments import (GENERALISATION_EXECUTORS, ControlRateParams, DesignParams, DrawnStatesParams, GeneralisationParams, RenderParams,  # noqa: F401
                          ShoeExperimentParams,
                          TrainRunParams)


@dataclass(frozen=True)
class NoiseParams:
    """Standard deviation of the seeded Gaussian sensor noise added to each reading."""

    zmp_m: float
    tension_n: float
    length_m: float

    def __post_init__(self):
        for f in dataclasses.fields(self):
            _check(getattr(self, f.name) >= 0, f.name, "noise must be >= 0")


@dataclass(frozen=True)
class RobotParams:
    """The simulated humanoid (SPEC section 2)."""

    timestep_s: float
    control_period_s: float
    muscle_stiffness_n_per_m: float
    muscle_damping_ns_per_m: float
    muscle_max_tension_n: float
    muscle_moment_arm_m: float
    target_tension_n: float
    command_ramp_s: float
    servo_stiffness_nm_per_rad: float
    servo_damping_nms_per_rad: float
    settle_s: float
    fall_tilt_deg: float
    fall_height_m: float
    noise: NoiseParams

    def __post_init__(self):
        _check(0 < self.timestep_s <= 0.002, "timestep_s", "must be in (0, 0.002] s for a stable simulation")
        _check(self.control_period_s > 0, "control_period_s", "must be > 0")
        n = self.control_period_s / self.timestep_s
        _check(abs(n - round(n)) < 1e-9, "control_period_s", "must be a whole number of physics steps")
        for name in (
            "muscle_stiffness_n_per_m",
            "muscle_max_tension_n",
            "muscle_moment_arm_m",
            "servo_stiffness_nm_per_rad",
        ):
            _check(getattr(self, name) > 0, name, "must be > 0")
        for name in ("muscle_damping_ns_per_m", "servo_damping_nms_per_rad", "settle_s", "command_ramp_s"):
            _check(getattr(self, name) >= 0, name, "must be >= 0")
        _check(
            0 <= self.target_tension_n < self.muscle_max_tension_n,
            "target_tension_n",
            "must be in [0, muscle_max_tension_n)",
        )
        _check(0 < self.fall_tilt_deg < 90, "fall_tilt_deg", "must be in (0, 90)")
        _check(self.fall_height_m > 0, "fall_height_m", "must be > 0")

    @property
    def physics_steps_per_control(self) -> int:
        return int(round(self.control_period_s / self.timestep_s))


@dataclass(frozen=True)
class ShoeParams:
    """Contact model of a shoe sole: MuJoCo solref (time constant, damping ratio), solimp, friction."""

    solref: tuple[float, float]
    solimp: tuple[float, float, float, float, float]
    friction: float
    meaning: str

    def __post_init__(self):
        _check(self.solref[0] > 0, "solref", "time constant must be > 0")
        _check(self.solref[1] > 0, "solref", "damping ratio must be > 0")
        d0, dw, width, mid, power = self.solimp
        _check(0 < d0 < 1 and 0 < dw < 1, "solimp", "impedances must be in (0, 1)")
        _check(width > 0 and 0 < mid < 1 and power >= 1, "solimp", "needs width > 0, 0 < midpoint < 1, power >= 1")
        _check(self.friction > 0, "friction", "must be > 0")


@dataclass(frozen=True)
class CollectParams:
    """Data collection (paper section II-B; SPEC section 3)."""

    methods: tuple[str, ...]
    steps_per_state: int
    n_cnt: int  # N_cnt
    c_diff_rad: float  # C_diff (paper 0.002; scaled, see README)
    c_init_diff_rad: float  # C^init_diff (paper 0.1)
    theta_min_rad: float  # theta_min (paper -1.0)
    theta_max_rad: float  # theta_max (paper 1.0)
    random_step_rad: float  # Random(-1.0, 1.0) of Random Collection (paper 1.0)
    spine_pitch_deg: tuple[float, ...]  # theta_s-p
    ankle_offset_deg: tuple[float, ...]  # theta^offset_a-p
    shoe: str

    def __post_init__(self):
        _check(len(self.methods) > 0, "methods", "needs at least one method")
        for m in self.methods:
            _check(m in COLLECTION_METHODS, "methods", f"unknown method {m!r}; choose from {COLLECTION_METHODS}")
        _check(len(set(self.methods)) == len(self.methods), "methods", "has duplicates")
        _check(self.steps_per_state >= 2, "steps_per_state", "must be >= 2")
        _check(self.n_cnt > 0, "n_cnt", "must be > 0")
        _check(self.c_diff_rad >= 0, "c_diff_rad", "must be >= 0")
        _check(self.c_init_diff_rad >= 0, "c_init_diff_rad", "must be >= 0")
        _check(self.random_step_rad >= 0, "random_step_rad", "must be >= 0")
        _check(self.theta_min_rad < self.theta_max_rad, "theta_min_rad", "must be < theta_max_rad")
        _check(self.theta_min_rad <= 0 <= self.theta_max_rad, "theta_min_rad", "the range must contain 0 (standing)")
        _check(len(self.spine_pitch_deg) > 0, "spine_pitch_deg", "needs at least one value")
        _check(len(self.ankle_offset_deg) > 0, "ankle_offset_deg", "needs at least one value")




@dataclass(frozen=True)
class ModelParams:
    """DPMPB network (paper section II-A): 4 FC, 2 LSTM, 4 FC, tanh."""

    n_pb: int  # N_p
    encoder_units: tuple[int, ...]
    lstm_units: int
    lstm_layers: int
    decoder_units: tuple[int, ...]

    def __post_init__(self):
        _check(self.n_pb >= 1, "n_pb", "must be >= 1")
        _check(all(u > 0 for u in self.encoder_units), "encoder_units", "must be > 0")
        _check(all(u > 0 for u in self.decoder_units), "decoder_units", "must be > 0")
        _check(self.lstm_units > 0, "lstm_units", "must be > 0")
        _check(self.lstm_layers >= 1, "lstm_layers", "must be >= 1")


TRAINERS = ("compiled", "autograd")


@dataclass(frozen=True)
class TrainParams:
    """Training of W and the parametric biases p_k (Adam, MSE)."""

    epochs: int
    learning_rate: float
    pb_learning_rate: float
    weight_decay: float
    batch_size: int
    sequence_length: int
    window_stride: int
    holdout_fraction: float
    holdout_block: int
    rollout_steps_eval: int
    trainer: str  # "compiled" (model/train_kernels.py) or "autograd" (PyTorch): the same loss and AdamW

    def __post_init__(self):
        _check(self.trainer in TRAINERS, "trainer", f"must be one of {', '.join(TRAINERS)}")
        _check(self.epochs >= 1, "epochs", "must be >= 1")
        _check(self.learning_rate > 0, "learning_rate", "must be > 0")
        _check(self.pb_learning_rate > 0, "pb_learning_rate", "must be > 0")
        _check(self.weight_decay >= 0, "weight_decay", "must be >= 0")
        _check(self.batch_size >= 1, "batch_size", "must be >= 1")
        _check(self.sequence_length >= 2, "sequence_length", "must be >= 2")
        _check(self.window_stride >= 1, "window_stride", "must be >= 1")
        _check(0 < self.holdout_fraction < 1, "holdout_fraction", "must be in (0, 1)")
        _check(self.holdout_block >= 2, "holdout_block", "must be >= 2")
        _check(self.rollout_steps_eval >= 1, "rollout_steps_eval", "must be >= 1")


@dataclass(frozen=True)
class OnlineParams:
    """Online update of p (paper section II-D); learning rate and momentum are ours."""

    n_thre: int  # N^online_thre
    n_max: int  # N^online_max
    n_batch: int  # N^online_batch (= N_max)
    n_epoch: int  # N^online_epoch
    learning_rate: float
    momentum: float
    online_steps: int
    test_states_deg: tuple[tuple[float, float], ...]  # (spine, offset)

    def __post_init__(self):
        _check(self.n_thre >= 1, "n_thre", "must be >= 1")
        _check(self.n_max >= 1, "n_max", "must be >= 1")
        _check(1 <= self.n_batch <= self.n_max, "n_batch", "must be in [1, n_max]")
        _check(self.n_epoch >= 1, "n_epoch", "must be >= 1")
        _check(self.learning_rate > 0, "learning_rate", "must be > 0")
        _check(0 <= self.momentum < 1, "momentum", "must be in [0, 1)")
        _check(self.online_steps >= 1, "online_steps", "must be >= 1")

    @property
    def control_steps(self) -> int:
        """Control steps of one online adaptation: n_thre to fill the buffer, then online_steps updates."""
        return self.n_thre + self.online_steps


@dataclass(frozen=True)
class ControlParams:
    """Gradient-based balance control (paper section II-E)."""

    n_step: int  # N_step, the control horizon
    n_epoch: int  # N^control_epoch
    n_batch: int  # N^control_batch, learning-rate candidates
    gamma_max: float  # gamma_max
    c_f: float  # C_f
    c_l: float  # C_l
    c_u: float  # C_u

    def __post_init__(self):
        _check(self.n_step >= 3, "n_step", "must be >= 3 (the Delta terms start at the 3rd step)")
        _check(self.n_epoch >= 1, "n_epoch", "must be >= 1")
        _check(self.n_batch >= 2, "n_batch", "must be >= 2")
        _check(self.gamma_max > 0, "gamma_max", "must be > 0")
        for name in ("c_f", "c_l", "c_u"):
            _check(getattr(self, name) >= 0, name, "must be >= 0")


@dataclass(frozen=True)
class PushParams:
    """Push experiments E5-E7 (paper section IV-B)."""

    force_n: float
    duration_s: float
    link: str  # the body pushed
    trials: int
    steps: int  # 6 s at 5 Hz
    body_state_deg: tuple[float, float]  # (spine, offset) of the robot
    pd1: tuple[float, float]  # (K_P, K_D)
    pd2: tuple[float, float]
    wrong_pb_states_deg: tuple[tuple[float, float], ...]
    cost_variants: tuple[tuple[float, float], ...]  # (C_f, C_u), C_l fixed
    standing_steps: int  # control steps standing (theta_ref = 0) before the push: z_ref and offset
    max_push_delay_s: float  # the push starts at a seeded random phase in [0, this)
    pd_tuning_kp: tuple[float, ...]
    pd_tuning_kd: tuple[float, ...]
    pd_tuning_trials: int  # push trials per gain pair, seeded apart from the evaluation trials

    def __post_init__(self):
        _check(self.force_n >= 0, "force_n", "must be >= 0")
        _check(self.duration_s > 0, "duration_s", "must be > 0")
        _check(self.trials >= 1, "trials", "must be >= 1")
        _check(self.steps >= 1, "steps", "must be >= 1")
        _check(self.standing_steps >= 1, "standing_steps", "must be >= 1")
        _check(self.max_push_delay_s >= 0, "max_push_delay_s", "must be >= 0")
        _check(len(self.pd_tuning_kp) >= 1 and len(self.pd_tuning_kd) >= 1, "pd_tuning_kp", "needs at least one value")
        _check(self.pd_tuning_trials >= 1, "pd_tuning_trials", "must be >= 1")
