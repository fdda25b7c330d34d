"""The sections of params.yaml that describe experiments beyond one stage's constants: E8's
shoes and postures, the training runs, and ours (E9): the drawn body states and the
generalisation grid; and E10's control rates."""

from __future__ import annotations

from dataclasses import dataclass

from .base import COLLECTION_METHODS, _check


@dataclass(frozen=True)
class ShoeExperimentParams:
    """E8, the paper's real-robot experiment emulated in simulation."""

    train_shoes: tuple[str, ...]
    postures: dict[str, tuple[float, float]]  # posture -> (spine pitch deg, elbow pitch deg)
    online_start: str
    online_tests: tuple[str, ...]
    pushes: tuple[tuple[str, float, float, float, float], ...]  # (state, force N, C_f, C_l, C_u)


# where a drawn state's value lies in its stratum: "stratum", uniformly inside it; "lattice",
# on n evenly spaced levels from the low to the high end of the range (both ends included)
DRAWN_PLACEMENTS = ("stratum", "lattice")


@dataclass(frozen=True)
class DrawnStatesParams:
    """Ours (E9): body states drawn for training, one per stratum of each axis (a seeded
    Latin hypercube), on the collection shoe; ``placement`` (:data:`DRAWN_PLACEMENTS`) says
    where in its stratum each value lies."""

    n_states: int
    spine_pitch_range_deg: tuple[float, float]
    ankle_offset_range_deg: tuple[float, float]
    placement: str
    standing_check_steps: int  # control periods a drawn state must stand at theta_ref = 0, else it is redrawn

    def __post_init__(self):
        _check(self.n_states >= 2, "n_states", "must be >= 2")
        _check(self.standing_check_steps >= 1, "standing_check_steps", "must be >= 1")
        _check(self.placement in DRAWN_PLACEMENTS, "placement", f"must be one of {DRAWN_PLACEMENTS}")
        for name in ("spine_pitch_range_deg", "ankle_offset_range_deg"):
            lo, hi = getattr(self, name)
            _check(lo < hi, name, "must be [low, high] with low < high")


GATE_FALLBACKS = ("none", "pd_tuned")  # E9: the baselines a holding validity gate can hand over to


@dataclass(frozen=True)
class DesignParams:
    """A training design compared in E9: the training run whose model is used (with
    ``members``, the first of an ensemble: ours), whether the validity gate (ours) guards
    its controller, and what acts while the gate holds."""

    run: str
    members: tuple[str, ...]  # further runs, the same training from other seeds: an ensemble with run ([]: one model)
    gate: bool
    fallback: str  # while the gate holds: "none" (theta_ref held at 0) or "pd_tuned" (E5's tuned PD)

    def __post_init__(self):
        _check(self.fallback in GATE_FALLBACKS, "fallback", f"unknown fallback {self.fallback!r}; "
               f"choose from {GATE_FALLBACKS}")
        _check(self.gate or self.fallback == "none", "fallback", "a fallback needs the gate (gate: true)")
        _check(len(set(self.members)) == len(self.members) and self.run not in self.members, "members",
               f"must be distinct runs other than run {self.run!r}")

    @property
    def runs(self) -> tuple[str, ...]:
        """The training runs of the design's models: run, then its ensemble members."""
        return (self.run, *self.members)


GENERALISATION_EXECUTORS = ("processes", "ray")  # where E9's body states run (dpmpbkit.parallel)


@dataclass(frozen=True)
class GeneralisationParams:
    """E9 (ours): pushes at a grid of body states, trained and not."""

    spine_pitch_deg: tuple[float, ...]
    ankle_offset_deg: tuple[float, ...]
    trials: int  # push trials per state and controller (the push of push.*)
    standing_steps: int  # control steps standing at theta_ref = 0 for the model's 1-step z error
    online_repeats: int  # online adaptations per state from different seeds (the spread of p)
    # Per training run named (ours), in place of the paper's settings (config.design_settings):
    online_epochs: dict[str, int]  # N^online_epoch of its designs' online adaptation (else online.n_epoch)
    online_pb_prior: dict[str, float]  # weight lambda of a Gaussian prior on online p (else 0, the paper's)
    control_epochs: dict[str, int]  # N^control_epoch of its designs' balance controller (else control.n_epoch)
    gate_threshold_m: float  # validity gate: hold theta_ref while the median |1-step z_x error|
    gate_window: int  # over the last gate_window steps exceeds gate_threshold_m
    gate_latch: bool  # decide once per trial, from the steps standing before the push (else every step)
    gate_pulse_rad: float  # validity gate, pulse criterion: the command pulse of the predicted response
    gate_pulse_min_correlation: float  # hold when its correlation with the trained states' response is below
    designs: dict[str, DesignParams]
    workers: int  # body states run in parallel: processes, or CPUs of a local Ray
    executor: str  # processes (forked here) | ray (Ray tasks: a local Ray, or the cluster at RAY_ADDRESS)

    def __post_init__(self):
        _check(len(self.spine_pitch_deg) > 0 and len(self.ankle_offset_deg) > 0, "spine_pitch_deg",
               "the grid needs at least one value per axis")
        _check(self.trials >= 1, "trials", "must be >= 1")
        _check(self.standing_steps >= 3, "standing_steps", "must be >= 3")
        _check(self.online_repeats >= 1, "online_repeats", "must be >= 1")
        runs = sorted({d.run for d in self.designs.values()})
        for name, least in (("online_epochs", 1), ("online_pb_prior", 0), ("control_epochs", 1)):
            for run, value in getattr(self, name).items():
                _check(run in runs, name, f"names run {run!r}, which is no design's run; the designs' runs: {runs}")
                _check(value >= least, name, f"must be >= {least}")
        _check(self.gate_threshold_m > 0, "gate_threshold_m", "must be > 0")
        _check(self.gate_window >= 1, "gate_window", "must be >= 1")
        _check(self.gate_pulse_rad > 0, "gate_pulse_rad", "must be > 0")
        _check(-1 <= self.gate_pulse_min_correlation <= 1, "gate_pulse_min_correlation", "must be in [-1, 1]")
        _check(len(self.designs) >= 1, "designs", "needs at least one design")
        _check(self.workers >= 1, "workers", "must be >= 1")
        _check(self.executor in GENERALISATION_EXECUTORS, "executor", f"unknown executor {self.executor!r}; "
               f"choose from {GENERALISATION_EXECUTORS}")


@dataclass(frozen=True)
class TrainRunParams:
    """One training run (E2, E8): the collected data it uses and whether p is learnt."""

    data: str  # a file data/collect/<data>.npz: a collection method, "shoes" (E8) or "drawn" (ours, E9)
    method: str  # the collection method those data were collected with
    learn_pb: bool  # false: every p stays 0 (the no-PB baseline)
    open_loop_steps: int  # ours: > 0 adds the MSE of an open-loop rollout of this many steps to the loss

    def __post_init__(self):
        _check(self.method in COLLECTION_METHODS, "method", f"unknown method {self.method!r}; "
               f"choose from {COLLECTION_METHODS}")
        _check(self.open_loop_steps >= 0, "open_loop_steps", "must be >= 0 (0: the paper's 1-step loss only)")


@dataclass(frozen=True)
class RenderParams:
    """The clips of a push trial (``render`` stage and command): picture size, frame rate,
    how much to show before the push, and the camera."""

    width_px: int
    height_px: int  # of the 3-D picture; the strips of z_x and theta_ref go below it
    fps: float
    before_push_s: float  # shown before the push starts
    camera_distance_m: float
    camera_azimuth_deg: float  # 90: looking along +y, the push (+x) goes left to right
    camera_elevation_deg: float
    gif_colors: int  # palette size of each GIF frame (2-256): fewer colours, smaller files

    def __post_init__(self):
        _check(16 <= self.width_px <= 1920 and 16 <= self.height_px <= 1080, "width_px",
               "the picture must be 16 to 1920 x 1080 pixels")
        _check(0 < self.fps <= 60, "fps", "must be in (0, 60]")
        _check(self.before_push_s >= 0, "before_push_s", "must be >= 0")
        _check(self.camera_distance_m > 0, "camera_distance_m", "must be > 0")
        _check(2 <= self.gif_colors <= 256, "gif_colors", "must be in [2, 256]")


@dataclass(frozen=True)
class ControlRateParams:
    """E10 (ours): the push of push.* at control rates above the paper's 5 Hz. Every rate
    keeps the base rate's seconds: collection time per body state, how fast a command may
    change per second, training windows, standing time, trial length and the online
    adaptation's length (:func:`dpmpbkit.config.rate_setting`, :func:`dpmpbkit.config.rate_online`);
    the online update's buffer is given per rate, as the long horizon is. A rate whose
    ``train_epochs`` is null trains no model of its own (its DPMPB: the slower rates' models,
    re-planned every period), and its long horizon and online buffer are null too."""

    periods_s: tuple[float, ...]  # control periods; the first is robot.control_period_s (E1-E9's)
    long_horizon_steps: tuple[int | None, ...]  # per period: N_step of the long-horizon DPMPB
    trials: int  # push trials per rate and controller
    train_epochs: tuple[int | None, ...]  # per period: training epochs of that rate's model (null: no model)
    online_repeats: int  # per rate: online adaptations from p = 0 at the push's body state, different seeds
    online_buffer_steps: tuple[int | None, ...]  # per period: N_max = N_batch of the online update (samples)
    pd_filter_s: float  # the tuned PD reads z_x averaged over this time at every rate (control.pd_filter_steps)
    model_candidates: int  # models trained per rate above the base from other training seeds; at each rate the
    #   controller takes the one doing best on the tuned PD's tuning trials (loops.choose_candidate; ours)

    def __post_init__(self):
        _check(len(self.periods_s) >= 1, "periods_s", "needs at least one period")
        _check(all(p > 0 for p in self.periods_s), "periods_s", "must be > 0")
        _check(len(set(self.periods_s)) == len(self.periods_s), "periods_s", "must differ")
        for name, least in (("long_horizon_steps", 1), ("train_epochs", 1), ("online_buffer_steps", 2)):  # 2: a transition
            values = getattr(self, name)
            _check(len(values) == len(self.periods_s), name, "needs one value per period of periods_s")
            _check(all(n is None or n >= least for n in values), name, f"must be >= {least}")
            _check(all((n is None) == (e is None) for n, e in zip(values, self.train_epochs)), name,
                   "null exactly where train_epochs is null (a rate without a model of its own)")
        _check(self.train_epochs[0] is not None, "train_epochs", "the first rate's model is E2's: not null")
        _check(self.trials >= 1, "trials", "must be >= 1")
        _check(self.online_repeats >= 1, "online_repeats", "must be >= 1")
        _check(self.pd_filter_s > 0, "pd_filter_s", "must be > 0")
        _check(self.model_candidates >= 1, "model_candidates", "must be >= 1")

    def own_model(self, index: int) -> bool:
        """Whether the rate of ``periods_s[index]`` has a Proposed model of its own (E2's at the first)."""
        return self.train_epochs[index] is not None
