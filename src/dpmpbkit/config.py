"""params.yaml -> typed, validated dataclasses. The one place config is read.

Every stage, notebook and CLI call goes through :func:`load_params`. An unknown key, a
value of the wrong type, or an impossible value stops with :class:`ConfigError` naming
the key (``collect.theta_min_rad``), before anything is simulated or written.

Units follow the paper: a key ending in ``_deg`` is in degrees, ``_rad`` in radians, and
the code converts to SI at the point of use.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path

import yaml


class ConfigError(ValueError):
    """A problem in params.yaml; the message names the offending key."""


def _check(condition: bool, key: str, message: str) -> None:
    if not condition:
        raise ConfigError(f"{key}: {message}")


@dataclass(frozen=True)
class NoiseParams:
    """Standard deviation of the seeded Gaussian sensor noise added to each reading."""

    zmp_m: float = 0.0005
    tension_n: float = 0.5
    length_m: float = 1.0e-5

    def __post_init__(self):
        for f in dataclasses.fields(self):
            _check(getattr(self, f.name) >= 0, f.name, "noise must be >= 0")


@dataclass(frozen=True)
class RobotParams:
    """The simulated humanoid (SPEC section 2)."""

    timestep_s: float = 0.002
    control_period_s: float = 0.2
    muscle_stiffness_n_per_m: float = 3.0e5
    muscle_damping_ns_per_m: float = 6000.0
    muscle_max_tension_n: float = 1500.0
    muscle_moment_arm_m: float = 0.07
    target_tension_n: float = 100.0
    command_ramp_s: float = 0.1
    servo_stiffness_nm_per_rad: float = 3000.0
    servo_damping_nms_per_rad: float = 100.0
    settle_s: float = 2.0
    fall_tilt_deg: float = 30.0
    fall_height_m: float = 0.6
    noise: NoiseParams = field(default_factory=NoiseParams)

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

    solref: tuple[float, float] = (0.005, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.95, 0.99, 0.001, 0.5, 2.0)
    friction: float = 1.0
    meaning: str = ""

    def __post_init__(self):
        _check(self.solref[0] > 0, "solref", "time constant must be > 0")
        _check(self.solref[1] > 0, "solref", "damping ratio must be > 0")
        d0, dw, width, mid, power = self.solimp
        _check(0 < d0 < 1 and 0 < dw < 1, "solimp", "impedances must be in (0, 1)")
        _check(width > 0 and 0 < mid < 1 and power >= 1, "solimp", "needs width > 0, 0 < midpoint < 1, power >= 1")
        _check(self.friction > 0, "friction", "must be > 0")


DEFAULT_SHOES = {
    "Hard-Bare": ShoeParams((0.004, 1.0), (0.95, 0.99, 0.001, 0.5, 2.0), 1.0, "the robot's bare hard rubber sole"),
    "Hard-White": ShoeParams((0.005, 1.0), (0.93, 0.99, 0.002, 0.5, 2.0), 0.8, "a hard-soled shoe"),
    "Soft-Pink": ShoeParams((0.02, 1.0), (0.5, 0.95, 0.01, 0.5, 2.0), 1.0, "a soft foam sole"),
    "Soft-Navy": ShoeParams((0.025, 0.9), (0.45, 0.95, 0.012, 0.5, 2.0), 0.9, "a softer foam sole"),
}


@dataclass(frozen=True)
class CollectParams:
    """Data collection (paper section II-B; SPEC section 3)."""

    methods: tuple[str, ...] = ("random", "gradual", "proposed")
    steps_per_state: int = 300
    n_cnt: int = 50  # N_cnt
    c_diff_rad: float = 0.00005  # C_diff (paper 0.002; scaled, see README)
    c_init_diff_rad: float = 0.0025  # C^init_diff (paper 0.1)
    theta_min_rad: float = -0.025  # theta_min (paper -1.0)
    theta_max_rad: float = 0.025  # theta_max (paper 1.0)
    random_step_rad: float = 0.025  # Random(-1.0, 1.0) of Random Collection (paper 1.0)
    spine_pitch_deg: tuple[float, ...] = (-5.0, 0.0, 5.0)  # theta_s-p
    ankle_offset_deg: tuple[float, ...] = (-5.0, 0.0, 5.0)  # theta^offset_a-p
    shoe: str = "Hard-Bare"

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


COLLECTION_METHODS = ("random", "gradual", "proposed")


@dataclass(frozen=True)
class ModelParams:
    """DPMPB network (paper section II-A): 4 FC, 2 LSTM, 4 FC, tanh."""

    n_pb: int = 2  # N_p
    encoder_units: tuple[int, ...] = (200, 100, 30)
    lstm_units: int = 30
    lstm_layers: int = 2
    decoder_units: tuple[int, ...] = (30, 100, 200)

    def __post_init__(self):
        _check(self.n_pb >= 1, "n_pb", "must be >= 1")
        _check(all(u > 0 for u in self.encoder_units), "encoder_units", "must be > 0")
        _check(all(u > 0 for u in self.decoder_units), "decoder_units", "must be > 0")
        _check(self.lstm_units > 0, "lstm_units", "must be > 0")
        _check(self.lstm_layers >= 1, "lstm_layers", "must be >= 1")


@dataclass(frozen=True)
class TrainParams:
    """Training of W and the parametric biases p_k (Adam, MSE)."""

    epochs: int = 300
    learning_rate: float = 1.0e-3
    pb_learning_rate: float = 1.0e-3
    weight_decay: float = 0.0
    batch_size: int = 32
    sequence_length: int = 20
    window_stride: int = 5
    holdout_fraction: float = 0.2
    holdout_block: int = 30
    rollout_steps_eval: int = 6

    def __post_init__(self):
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

    n_thre: int = 50  # N^online_thre
    n_max: int = 50  # N^online_max
    n_batch: int = 50  # N^online_batch (= N_max)
    n_epoch: int = 1  # N^online_epoch
    learning_rate: float = 0.01
    momentum: float = 0.9
    online_steps: int = 45
    test_states_deg: tuple[tuple[float, float], ...] = ((-5.0, 0.5), (5.0, -0.5))  # (spine, offset)

    def __post_init__(self):
        _check(self.n_thre >= 1, "n_thre", "must be >= 1")
        _check(self.n_max >= 1, "n_max", "must be >= 1")
        _check(1 <= self.n_batch <= self.n_max, "n_batch", "must be in [1, n_max]")
        _check(self.n_epoch >= 1, "n_epoch", "must be >= 1")
        _check(self.learning_rate > 0, "learning_rate", "must be > 0")
        _check(0 <= self.momentum < 1, "momentum", "must be in [0, 1)")
        _check(self.online_steps >= 1, "online_steps", "must be >= 1")


@dataclass(frozen=True)
class ControlParams:
    """Gradient-based balance control (paper section II-E)."""

    n_step: int = 6  # N_step, the control horizon
    n_epoch: int = 3  # N^control_epoch
    n_batch: int = 10  # N^control_batch, learning-rate candidates
    gamma_max: float = 0.1  # gamma_max
    c_f: float = 0.0  # C_f
    c_l: float = 30.0  # C_l
    c_u: float = 3.0  # C_u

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

    force_n: float = 30.0
    duration_s: float = 0.2
    link: str = "chest"  # the body pushed
    trials: int = 5
    steps: int = 30  # 6 s at 5 Hz
    body_state_deg: tuple[float, float] = (0.0, 0.0)  # (spine, offset) of the robot
    pd1: tuple[float, float] = (0.0025, 0.0025)  # (K_P, K_D)
    pd2: tuple[float, float] = (0.00075, 0.0025)
    wrong_pb_states_deg: tuple[tuple[float, float], ...] = ((-5.0, -0.5), (5.0, 0.5))
    cost_variants: tuple[tuple[float, float], ...] = ((0.0, 3.0), (1.0, 3.0), (0.0, 10.0))  # (C_f, C_u), C_l fixed
    standing_steps: int = 5  # control steps standing (theta_ref = 0) before the push: z_ref and offset
    max_push_delay_s: float = 0.2  # the push starts at a seeded random phase in [0, this)
    pd_tuning_kp: tuple[float, ...] = (-0.3, -0.1, -0.03, -0.01, -0.003, 0.0, 0.003, 0.01, 0.03)
    pd_tuning_kd: tuple[float, ...] = (-0.01, -0.003, -0.001, 0.0, 0.001, 0.003, 0.01)
    pd_tuning_trials: int = 3  # push trials per gain pair, seeded apart from the evaluation trials

    def __post_init__(self):
        _check(self.force_n >= 0, "force_n", "must be >= 0")
        _check(self.duration_s > 0, "duration_s", "must be > 0")
        _check(self.trials >= 1, "trials", "must be >= 1")
        _check(self.steps >= 1, "steps", "must be >= 1")
        _check(self.standing_steps >= 1, "standing_steps", "must be >= 1")
        _check(self.max_push_delay_s >= 0, "max_push_delay_s", "must be >= 0")
        _check(len(self.pd_tuning_kp) >= 1 and len(self.pd_tuning_kd) >= 1, "pd_tuning_kp", "needs at least one value")
        _check(self.pd_tuning_trials >= 1, "pd_tuning_trials", "must be >= 1")


@dataclass(frozen=True)
class ShoeExperimentParams:
    """E8, the paper's real-robot experiment emulated in simulation."""

    train_shoes: tuple[str, ...] = ("Hard-Bare", "Soft-Pink", "Soft-Navy")
    postures: dict[str, tuple[float, float]] = field(
        default_factory=lambda: {"M": (-5.0, 0.0), "Z": (0.0, 0.0), "P": (5.0, 0.0), "U": (0.0, -60.0)}
    )  # posture -> (spine pitch deg, elbow pitch deg)
    online_start: str = "Hard-Bare/U"
    online_tests: tuple[str, ...] = ("Soft-Pink/U", "Soft-Navy/Z", "Hard-White/Z")
    pushes: tuple[tuple[str, float, float, float, float], ...] = (
        ("Hard-Bare/Z", 15.0, 0.0, 30.0, 3.0),
        ("Soft-Pink/Z", 10.0, 0.0, 3.0, 1.0),
    )  # (state, force N, C_f, C_l, C_u)


@dataclass(frozen=True)
class Params:
    """Everything in params.yaml."""

    seed: int = 0
    robot: RobotParams = field(default_factory=RobotParams)
    shoes: dict[str, ShoeParams] = field(default_factory=lambda: dict(DEFAULT_SHOES))
    collect: CollectParams = field(default_factory=CollectParams)
    model: ModelParams = field(default_factory=ModelParams)
    train: TrainParams = field(default_factory=TrainParams)
    online: OnlineParams = field(default_factory=OnlineParams)
    control: ControlParams = field(default_factory=ControlParams)
    push: PushParams = field(default_factory=PushParams)
    shoe_experiment: ShoeExperimentParams = field(default_factory=ShoeExperimentParams)

    def __post_init__(self):
        _check(self.seed >= 0, "seed", "must be >= 0")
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


# --------------------------------------------------------------------------- loading


def _convert(value, tp, key: str):
    """Turn a YAML value into type ``tp``, or raise ConfigError naming ``key``."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ConfigError(f"{key}: expected a mapping, got {type(value).__name__}")
        return _build(tp, value, key)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{key}: expected a number, got {value!r}")
        if not math.isfinite(value):
            raise ConfigError(f"{key}: must be finite, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key}: expected an integer, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key}: expected a string, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key}: expected true or false, got {value!r}")
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{key}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], f"{key}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(f"{key}: expected a list of {len(args)} values, got {len(value)}")
        return tuple(_convert(v, a, f"{key}[{i}]") for i, (v, a) in enumerate(zip(value, args)))
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{key}: expected a mapping, got {value!r}")
        kt, vt = args
        return {_convert(k, kt, key): _convert(v, vt, f"{key}.{k}") for k, v in value.items()}
    if origin in (typing.Union, types.UnionType):
        raise TypeError(f"unsupported type {tp}")  # pragma: no cover - a bug of ours, not of params.yaml
    raise TypeError(f"unsupported type {tp} at {key}")  # pragma: no cover


def _build(cls, data: dict, prefix: str = ""):
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    for k in data:
        if k not in names:
            where = f"{prefix}.{k}" if prefix else str(k)
            raise ConfigError(f"{where}: unknown key (known here: {', '.join(sorted(names))})")
    missing = [f.name for f in dataclasses.fields(cls) if f.name not in data]
    if missing:
        where = f"{prefix}." if prefix else ""
        raise ConfigError(f"{where}{missing[0]}: missing key (params.yaml must state every constant)")
    kwargs = {k: _convert(v, hints[k], f"{prefix}.{k}" if prefix else k) for k, v in data.items()}
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        if prefix and not str(exc).startswith(prefix):
            raise ConfigError(f"{prefix}.{exc}") from None
        raise


def params_from_dict(data: dict) -> Params:
    """Validate a params mapping (as read from YAML) and return :class:`Params`."""
    if not isinstance(data, dict):
        raise ConfigError("params: the file must hold a mapping at top level")
    return _build(Params, data)


def load_params(path: str | Path = "params.yaml") -> Params:
    """Read and validate ``params.yaml``. Raises ConfigError naming the bad key."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"params file {path} does not exist")
    with path.open() as fh:
        data = yaml.safe_load(fh)
    return params_from_dict(data or {})
