"""A trained DPMPB and everything that belongs to it, typed, with ``save`` / ``load``.

:class:`TrainedModel` holds the network (weights and normalisation), the trained
parametric biases p_k with the body states they belong to, the run it came from, the
training params and its held-out errors. The file is a ``torch.save`` of plain tensors
and built-in types, read back with ``weights_only=True``.

A model file also records the plant it learned: the robot's name, the control period its
samples were apart, the layout of the state s and the fields of a body state. A model
drives only that plant at that period (:meth:`TrainedModel.check_plant`).
"""

from __future__ import annotations

import dataclasses
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import ModelParams, TrainParams
from ..io import FileFormatError, read_torch, write_torch
from ..robot import BodyState
from .dpmpb import DPMPB


@dataclass
class TrainedModel:
    """A trained DPMPB (``model``, in eval mode) with its trained PBs ``pb`` (K, N_p), one per
    body state of ``body_states``; ``run`` and ``method`` name the training run and the
    collection method of its data; ``evaluation`` holds the held-out errors; ``robot``,
    ``control_period_s`` and ``state_labels`` the plant, control period and layout of s of
    the data it learned (:meth:`from_training`)."""

    model: DPMPB
    run: str
    method: str
    learn_pb: bool
    pb: np.ndarray
    body_states: list[BodyState]
    seed: int
    train_params: TrainParams
    evaluation: dict[str, float]
    robot: str
    control_period_s: float
    state_labels: tuple[str, ...]

    @classmethod
    def from_training(cls, model: DPMPB, run: str, method: str, learn_pb: bool, pb: np.ndarray, data, seed: int,
                      train_params: TrainParams, evaluation: dict[str, float]) -> "TrainedModel":
        """The artifact of a training on ``data`` (a :class:`~dpmpbkit.data.Dataset`): its body
        states, robot, control period and state layout are the data's."""
        return cls(model, run, method, learn_pb, pb, list(data.body_states), seed, train_params, evaluation, data.robot,
                   data.control_period_s, tuple(data.state_labels))

    @property
    def grid(self) -> np.ndarray:
        """The body states as (spine, offset) in degrees, (K, 2)."""
        return np.array([[b.spine_pitch_deg, b.ankle_offset_deg] for b in self.body_states], dtype=float)

    def pb_of(self, body: BodyState) -> np.ndarray:
        """The trained p_k of body state ``body`` (every field: posture, offset, shoe); a
        ValueError naming the trained states if ``body`` is not one of them."""
        if not isinstance(body, BodyState):
            raise TypeError(f"pb_of takes a BodyState, not {type(body).__name__}")
        for k, trained in enumerate(self.body_states):
            if trained.shoe == body.shoe and np.allclose(
                    [trained.spine_pitch_deg, trained.ankle_offset_deg, trained.elbow_pitch_deg],
                    [body.spine_pitch_deg, body.ankle_offset_deg, body.elbow_pitch_deg]):
                return self.pb[k]
        names = "; ".join(b.label for b in self.body_states[:12]) + ("; ..." if len(self.body_states) > 12 else "")
        raise ValueError(f"body state {body.label} is not a trained state of model {self.run!r} (trained: {names})")

    def check_plant(self, robot: str, control_period_s: float, where: str = "") -> None:
        """ValueError naming both if this model did not learn ``robot`` at ``control_period_s``."""
        if self.robot != robot or not np.isclose(self.control_period_s, control_period_s, rtol=0, atol=1e-9):
            src = where or f"model {self.run!r}"
            raise ValueError(f"{src} was trained on {self.robot} at a control period of {self.control_period_s:g} s "
                             f"({1 / self.control_period_s:g} Hz); this run drives {robot} at {control_period_s:g} s "
                             f"({1 / control_period_s:g} Hz)")

    FORMAT_VERSION = 3  # of the model file; load refuses any other (1: no robot, period or state layout; 2: no trainer)

    def save(self, path: str | Path) -> None:
        """Write the model file atomically (the same params give the same bytes: no wall times inside)."""
        m = self.model
        write_torch(path, {
            "format_version": self.FORMAT_VERSION,
            "state_dict": m.state_dict(),
            "n_state": m.n_state,
            "n_control": m.n_control,
            "model_params": dataclasses.asdict(m.params),
            "extra": {  # run and method interned: equal names pickle as one object, as they always have
                "run": sys.intern(self.run),
                "method": sys.intern(self.method),
                "learn_pb": self.learn_pb,
                "pb": np.asarray(self.pb).tolist(),
                "body_states": [dataclasses.asdict(b) for b in self.body_states],
                "seed": self.seed,
                "train_params": dataclasses.asdict(self.train_params),
                "evaluation": self.evaluation,
                "robot": self.robot,
                "control_period_s": float(self.control_period_s),
                "state_labels": list(self.state_labels),
                "body_state_fields": [f.name for f in dataclasses.fields(BodyState)],
            },
        })

    @classmethod
    def load(cls, path: str | Path, robot: str | None = None, control_period_s: float | None = None) -> "TrainedModel":
        """Read a model file written by :meth:`save`; with ``robot`` and ``control_period_s``,
        a ValueError (naming the file and both plants) unless it learned that plant at that period."""
        blob = read_torch(path, "model file", "train")
        try:
            trained = cls._from_blob(blob)
        except (KeyError, TypeError, ValueError, RuntimeError, AttributeError) as exc:
            why = f"no {exc}" if isinstance(exc, KeyError) else str(exc).strip().splitlines()[0][:200]
            raise FileFormatError(f"{path}: not a dpmpbkit model file ({why})") from None
        if robot is not None or control_period_s is not None:
            if robot is None or control_period_s is None:
                raise TypeError("load: give both robot and control_period_s, or neither")
            trained.check_plant(robot, control_period_s, f"model file {path}")
        return trained

    @classmethod
    def _from_blob(cls, blob) -> "TrainedModel":
        if not isinstance(blob, dict):
            raise ValueError(f"holds a {type(blob).__name__}, not a mapping")
        if blob.get("format_version") != cls.FORMAT_VERSION:
            raise ValueError(f"format version {blob.get('format_version')!r}, this dpmpbkit reads {cls.FORMAT_VERSION}; "
                             "train it again")
        mp = blob["model_params"]
        model = DPMPB(blob["n_state"], blob["n_control"],
                      ModelParams(**{k: tuple(v) if isinstance(v, list) else v for k, v in mp.items()}))
        model.load_state_dict(blob["state_dict"])  # RuntimeError on a missing weight or a wrong shape
        model.eval()
        extra = blob["extra"]
        tp = {k: tuple(v) if isinstance(v, list) else v for k, v in extra["train_params"].items()}
        pb = np.asarray(extra["pb"], dtype=float)
        fields = [f.name for f in dataclasses.fields(BodyState)]
        if extra["body_state_fields"] != fields:
            raise ValueError(f"body states of fields {extra['body_state_fields']}, this robot's are {fields}")
        if len(extra["state_labels"]) != model.n_state:
            raise ValueError(f"{len(extra['state_labels'])} state labels for N_s = {model.n_state}")
        states = [BodyState(**b) for b in extra["body_states"]]
        if pb.shape != (len(states), model.n_pb):
            raise ValueError(f"pb of shape {pb.shape} for {len(states)} body states and N_p = {model.n_pb}")
        return cls(model, extra["run"], extra["method"], extra["learn_pb"], pb, states, extra["seed"],
                   TrainParams(**tp), dict(extra["evaluation"]), str(extra["robot"]), float(extra["control_period_s"]),
                   tuple(extra["state_labels"]))
