"""The study's controllers, each one object: ``load(name, params)`` (floor 5.5, between loops and stages).

A :class:`Design` is built from params.yaml and the pipeline's files (model files, E5's tuned
PD in ``metrics/control_setup.json``) and makes controllers (the ``Controller`` protocol of
:mod:`dpmpbkit.control`: ``reset / record / act``) for push trials at any body state. E9 runs
its designs through these objects, so the command line (``push --design``, ``render
--design``) and the Gymnasium environment run exactly what E9 measured. The names:

* ``none``: theta_ref held at 0;
* ``pd_tuned``: E5's PD, its gains read from ``metrics/control_setup.json``;
* every design of ``generalisation.designs`` (``paper``, ``paper_gated``, ``drawn``, ``ours``,
  ``ours_pd_fallback``): DPMPB (one model or an ensemble) with the design's control rounds,
  its online adaptation of p from 0 in the body state (passes per sample, prior on p), and,
  where the design has it, the validity gate (:class:`~dpmpbkit.control.ValidityGate`),
  holding theta_ref = 0 or handing over to the tuned PD where it does not trust the model.

Typical use::

    from dpmpbkit import controllers
    from dpmpbkit.config import load_params
    from dpmpbkit.robot import BodyState

    p = load_params("params.yaml")
    design = controllers.load("ours_pd_fallback", p)
    factory = design.at(BodyState(2.5, -1.0, 0.0, "Hard-Bare"), seed=0)  # adapts p online there first
    # push_test(humanoid_kind(p.robot, p.shoes), p.push, body, factory, ...)
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from .config import CollectParams, ControlParams, GeneralisationParams, OnlineParams, Params, design_settings
from .control import (GradientBalanceController, HoldController, PDController, PulseCheck, ValidityGate,
                      balance_controller_factory)
from .io import read_json
from .loops import online_end_points
from .model import TrainedModel, trained_online_adapter
from .robot import ROBOT_NAME, STATE_LAYOUT, BodyState, PlantKind, humanoid_kind, nearest_state_index
from .seeding import stream_seed

BASELINES = ("none", "pd_tuned")


def names(params: Params) -> list[str]:
    """Every design ``load`` knows: the baselines, then params.yaml's generalisation.designs."""
    return [*BASELINES, *params.generalisation.designs]


def tuned_pd_gains(control_setup_path: str | Path, robot: str) -> tuple[float, float]:
    """E5's tuned PD on ``robot`` (a plant kind's name), (K_P, K_D), as E5 wrote it (``PDController``'s
    sign convention); a file of another robot, or gains that are not finite numbers, are refused."""
    path = Path(control_setup_path)
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist; run the push stage first (dvc repro push)")
    setup = read_json(path)
    written_for = setup.get("robot") if isinstance(setup, dict) else None
    if written_for != robot:
        raise ValueError(f"{path}: a control setup of robot {written_for!r}, not of {robot!r} (pass this robot's "
                         "--control-setup, or rerun its push stage)")
    try:
        kp, kd = float(setup["pd_tuned"]["kp"]), float(setup["pd_tuned"]["kd"])
    except (KeyError, TypeError, ValueError):
        raise ValueError(f"{path}: no tuned PD gains (pd_tuned.kp and pd_tuned.kd)") from None
    if not (math.isfinite(kp) and math.isfinite(kd)):
        raise ValueError(f"{path}: tuned PD gains K_P {kp}, K_D {kd} must be finite numbers")
    return kp, kd


@dataclass(frozen=True)
class PulseReference:
    """The validity gate's reference response (m, one value per predicted step) and the trained
    states left out of it because the robot fell while standing there (their names)."""

    response: np.ndarray
    left_out: tuple[str, ...]


def pulse_reference(trained: TrainedModel, plant: PlantKind, control: ControlParams, standing_steps: int,
                    pulse_rad: float, seed: int) -> PulseReference:
    """The model's predicted z_x response (m) to a one-step pulse of ``pulse_rad``, averaged over
    its trained body states with their trained p, each from ``standing_steps`` steps standing
    there (as before a push): the reference of the validity gate's pulse criterion. A trained
    state where the robot falls while standing is left out (and named); none standing is an error."""
    responses, left_out = [], []
    for k, body in enumerate(trained.body_states):
        humanoid = plant(body, stream_seed(seed, "generalisation_pulse", k))
        controller = GradientBalanceController(trained.model, trained.pb[k], control, STATE_LAYOUT)
        s = humanoid.reset()
        for _ in range(standing_steps):
            controller.record(s, 0.0)
            s = humanoid.step(0.0)
            if humanoid.fallen:
                break
        if humanoid.fallen:
            left_out.append(body.name)
            continue
        responses.append(controller.pulse_response(s, pulse_rad))
    if not responses:
        raise ValueError(f"model {trained.run}: the robot falls standing at every trained state, so the validity "
                         "gate has no pulse reference")
    if left_out:
        warnings.warn(f"model {trained.run}: the gate's pulse reference leaves out {len(left_out)} trained state(s) "
                      f"where the robot falls standing: {', '.join(left_out)}", stacklevel=2)
    return PulseReference(np.mean(responses, axis=0), tuple(left_out))


@dataclass
class Design:
    """One of the study's controllers (module docstring), ready for push trials.

    ``trained`` are its models (none for a baseline), ``control`` / ``online`` /
    ``prior_weight`` its own settings (``config.design_settings``), ``pulse`` the gate's pulse
    check (None: no gate), ``fallback`` the design that acts where the gate holds (None:
    theta_ref = 0)."""

    name: str
    plant: PlantKind
    collect: CollectParams
    generalisation: GeneralisationParams
    control: ControlParams
    online: OnlineParams
    prior_weight: float
    trained: list[TrainedModel] = field(default_factory=list)
    pulse: PulseCheck | None = None
    fallback: "Design | None" = None
    pd_gains: tuple[float, float] | None = None

    @property
    def learned(self) -> bool:
        """True for a DPMPB design (its p must be found first: :meth:`adapt` or :meth:`nearest_pb`)."""
        return bool(self.trained)

    @property
    def runs(self) -> tuple[str, ...]:
        return tuple(t.run for t in self.trained)

    def adapt(self, body: BodyState, seeds: list[int]) -> tuple[np.ndarray, int]:
        """Online p from 0 in ``body``, once per seed (the design's adaptation; each member of an
        ensemble its own p on the same samples): (end points (repeats, members x N_p), falls)."""
        if not self.learned:
            raise ValueError(f"design {self.name!r} has no model whose p could be adapted")
        return online_end_points(lambda: trained_online_adapter(self.trained, self.online, self.prior_weight), body,
                                 seeds, self.online.control_steps, self.plant, self.collect)

    def nearest_pb(self, body: BodyState) -> list[np.ndarray]:
        """Each model's trained p of the trained state nearest to ``body`` (spine, offset)."""
        near = nearest_state_index(self.trained[0].grid, (body.spine_pitch_deg, body.ankle_offset_deg))
        return [t.pb[near] for t in self.trained]

    def factory(self, pbs=None, gates: list | None = None) -> Callable:
        """A factory of this design's controllers (one per trial); ``pbs[k]`` the p of model k
        (a learned design); each validity gate made is appended to ``gates`` (to count what it did)."""
        if self.name == "none":
            return HoldController
        if self.pd_gains is not None:
            kp, kd = self.pd_gains
            period = self.plant.control_period_s
            return lambda: PDController(kp, kd, period)
        if pbs is None:
            raise ValueError(f"design {self.name!r} needs its p: adapt() online or nearest_pb()")
        balance = balance_controller_factory([t.model for t in self.trained], list(pbs), self.control, STATE_LAYOUT)
        if self.pulse is None:
            return balance
        g, c = self.generalisation, self.collect
        fallback = None if self.fallback is None or self.fallback.name == "none" else self.fallback.factory()
        made = gates if gates is not None else []

        def make():
            gate = ValidityGate(balance(), g.gate_threshold_m, g.gate_window, c.theta_min_rad, c.theta_max_rad,
                                g.gate_latch, pulse=self.pulse, fallback=None if fallback is None else fallback())
            made.append(gate)
            return gate
        return make

    def at(self, body: BodyState, seed: int, gates: list | None = None) -> Callable:
        """A factory of controllers for trials in ``body``: a learned design first adapts p online
        there (E9's first repeat at its first grid state, seed stream ``generalisation_online``)."""
        if not self.learned:
            return self.factory(gates=gates)
        ends, _ = self.adapt(body, [stream_seed(seed, "generalisation_online", 0, 0)])
        return self.factory(ends[0].reshape(len(self.trained), -1), gates)


def load(name: str, params: Params, model_dir: str | Path = "data/models",
         control_setup_path: str | Path = "metrics/control_setup.json", models: dict | None = None,
         references: dict | None = None, plant: PlantKind | None = None) -> Design:
    """The design ``name`` (:func:`names`) built from ``params`` and the pipeline's files.
    ``models`` (run -> TrainedModel) and ``references`` (runs -> the gate's pulse reference)
    are caches shared between designs (E9 loads every model once); ``plant`` the robot it
    drives (default: our humanoid of ``params``)."""
    g = params.generalisation
    plant = humanoid_kind(params.robot, params.shoes) if plant is None else plant
    if isinstance(params, Params) and plant.name != ROBOT_NAME:  # Params's own sections are our humanoid's
        raise ValueError(f"controllers.load: the plant {plant.name!r} needs its own sections of params.yaml (its "
                         "collect, push, generalisation: dpmpbkit.study.study_of), not the humanoid's params")
    known = names(params)
    if name not in known:
        raise ValueError(f"unknown design {name!r}; choose one of {', '.join(known)}")
    base = dict(plant=plant, collect=params.collect, generalisation=g)
    if name == "none":
        return Design(name, control=params.control, online=params.online, prior_weight=0.0, **base)
    if name == "pd_tuned":
        return Design(name, control=params.control, online=params.online, prior_weight=0.0,
                      pd_gains=tuned_pd_gains(control_setup_path, plant.name), **base)
    d = g.designs[name]
    models = {} if models is None else models
    for run in d.runs:
        if run not in models:
            models[run] = TrainedModel.load(Path(model_dir) / f"{run}.pt", plant.name, plant.control_period_s)
    trained = [models[r] for r in d.runs]
    for member in trained[1:]:
        if not np.array_equal(member.grid, trained[0].grid):
            raise ValueError(f"ensemble member {member.run} was trained on other body states than {d.run}")
    control, online, weight = design_settings(g, d.run, params.control, params.online)
    pulse = None
    if d.gate:
        references = {} if references is None else references
        if d.runs not in references:  # an ensemble's: its members' mean response (with E5's control settings)
            member_refs = [pulse_reference(t, plant, params.control, params.push.standing_steps, g.gate_pulse_rad,
                                           params.seed) for t in trained]
            references[d.runs] = PulseReference(np.mean([r.response for r in member_refs], axis=0),
                                                tuple(sorted({name for r in member_refs for name in r.left_out})))
        pulse = PulseCheck(references[d.runs].response, g.gate_pulse_rad, g.gate_pulse_min_correlation)
    fallback = load(d.fallback, params, model_dir, control_setup_path, plant=plant) if d.fallback in BASELINES else None
    return Design(name, control=control, online=online, prior_weight=weight, trained=trained, pulse=pulse,
                  fallback=fallback, **base)
