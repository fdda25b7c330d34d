"""A trained DPMPB and everything that belongs to it, typed, with ``save`` / ``load``.

:class:`TrainedModel` holds the network (weights and normalisation), the trained
parametric biases p_k with the body states they belong to, the run it came from, the
training params and its held-out errors. The file is a ``torch.save`` of plain tensors
and built-in types, read back with ``weights_only=True``.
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
    collection method of its data; ``evaluation`` holds the held-out errors."""

    model: DPMPB
    run: str
    method: str
    learn_pb: bool
    pb: np.ndarray
    body_states: list[BodyState]
    seed: int
    train_params: TrainParams
    evaluation: dict[str, float]

    @property
    def grid(self) -> np.ndarray:
        """The body states as (spine, offset) in degrees, (K, 2)."""
        return np.array([[b.spine_pitch_deg, b.ankle_offset_deg] for b in self.body_states], dtype=float)

    def pb_of(self, state_deg) -> np.ndarray:
        """The trained p of the body state (spine, offset) in degrees; an error if it was not trained."""
        grid = self.grid
        hit = np.flatnonzero(np.all(np.isclose(grid, np.asarray(state_deg, dtype=float)), axis=1))
        if not len(hit):
            raise ValueError(f"body state {tuple(state_deg)} is not one of the trained states {grid.tolist()}")
        return self.pb[hit[0]]

    FORMAT_VERSION = 1  # of the model file; load refuses any other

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
            },
        })

    @classmethod
    def load(cls, path: str | Path) -> "TrainedModel":
        """Read a model file written by :meth:`save`."""
        blob = read_torch(path, "model file", "train")
        try:
            return cls._from_blob(blob)
        except (KeyError, TypeError, ValueError, RuntimeError, AttributeError) as exc:
            why = f"no {exc}" if isinstance(exc, KeyError) else str(exc).strip().splitlines()[0][:200]
            raise FileFormatError(f"{path}: not a dpmpbkit model file ({why})") from None

    @classmethod
    def _from_blob(cls, blob) -> "TrainedModel":
        if not isinstance(blob, dict):
            raise ValueError(f"holds a {type(blob).__name__}, not a mapping")
        if blob.get("format_version") != cls.FORMAT_VERSION:
            raise ValueError(f"format version {blob.get('format_version')!r}, this dpmpbkit reads {cls.FORMAT_VERSION}")
        mp = blob["model_params"]
        model = DPMPB(blob["n_state"], blob["n_control"],
                      ModelParams(**{k: tuple(v) if isinstance(v, list) else v for k, v in mp.items()}))
        model.load_state_dict(blob["state_dict"])  # RuntimeError on a missing weight or a wrong shape
        model.eval()
        extra = blob["extra"]
        tp = {k: tuple(v) if isinstance(v, list) else v for k, v in extra["train_params"].items()}
        pb = np.asarray(extra["pb"], dtype=float)
        states = [BodyState(**b) for b in extra["body_states"]]
        if pb.shape != (len(states), model.n_pb):
            raise ValueError(f"pb of shape {pb.shape} for {len(states)} body states and N_p = {model.n_pb}")
        return cls(model, extra["run"], extra["method"], extra["learn_pb"], pb, states, extra["seed"],
                   TrainParams(**tp), dict(extra["evaluation"]))
