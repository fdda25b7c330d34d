"""Collected data: one :class:`Dataset` type for collection, training and analysis.

A sample at step t is (s_t, u_t): the state observed, then the command applied for the
following control period. A fall ends a *segment* (the robot is stood up again and a
new segment starts); a transition (s_t, u_t) -> s_{t+1} is valid only if both samples
lie in the same segment, so no transition crosses a reset.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .io import FileFormatError, read_npz, write_npz
from .robot import BodyState


DATASET_ARRAYS = ("s", "u", "state_index", "segment", "falls", "diverged", "spine_pitch_deg", "ankle_offset_deg",
                  "elbow_pitch_deg", "shoe", "robot", "control_period_s", "state_labels")


def _check_shapes(path, z: dict) -> None:
    """A data file's arrays fit together, or FileFormatError says which do not."""
    s, u = z["s"], z["u"]
    n_states = len(z["spine_pitch_deg"])
    problems = []
    if s.ndim != 2 or u.ndim != 2 or len(u) != len(s):
        problems.append(f"s {s.shape} and u {u.shape} must be (T, N_s) and (T, N_u)")
    for k in ("state_index", "segment"):
        if z[k].shape != (len(s),):
            problems.append(f"{k} {z[k].shape} must be ({len(s)},)")
    for k in ("falls", "diverged", "ankle_offset_deg", "elbow_pitch_deg", "shoe"):
        if z[k].shape != (n_states,):
            problems.append(f"{k} {z[k].shape} must be ({n_states},), one per body state")
    if not problems and len(s) and not (0 <= z["state_index"].min() and z["state_index"].max() < n_states):
        problems.append("state_index points outside the body states")
    if not problems and not np.isfinite(s).all():
        problems.append("s holds NaN or infinite values")
    if problems:
        raise FileFormatError(f"{path}: not a dpmpbkit data file ({problems[0]})")


@dataclass
class Dataset:
    """Samples of several body states.

    Arrays have one row per sample: ``s`` (T, N_s), ``u`` (T, N_u), ``state_index`` (T,)
    into ``body_states``, ``segment`` (T,), a running id that changes at every body state
    and every fall. ``falls`` counts the falls per body state, ``diverged`` the diverged
    simulations (each reset like a fall, counted apart). ``robot`` names the plant
    (:data:`dpmpbkit.robot.ROBOT_NAME`), ``control_period_s`` the period the samples are
    apart and ``state_labels`` the layout of s; a model trained on the data records them.
    """

    s: np.ndarray
    u: np.ndarray
    state_index: np.ndarray
    segment: np.ndarray
    body_states: list[BodyState]
    falls: np.ndarray
    diverged: np.ndarray
    robot: str
    control_period_s: float
    state_labels: tuple[str, ...]  # what each value of s is (z_x, z_y, f_..., l_...)

    @property
    def n_states(self) -> int:
        return int(self.state_index.max()) + 1

    def transition_mask(self) -> np.ndarray:
        """True at t where (s_t, u_t) -> s_{t+1} is a valid transition (same segment)."""
        mask = np.zeros(len(self.s), dtype=bool)
        mask[:-1] = self.segment[:-1] == self.segment[1:]
        return mask

    def split(self, holdout_fraction: float, block: int) -> np.ndarray:
        """Boolean mask of held-out samples: blocks of ``block`` consecutive samples of every body
        state, every n-th block held out (n = round(1 / holdout_fraction)), the last block first.

        Interleaved blocks rather than the last part of each state's data, because the
        Gradual and Proposed policies grow their amplitude over time: a held-out tail would
        test extrapolation to larger commands than any trained on.
        """
        n = max(2, int(round(1.0 / holdout_fraction)))
        held = np.zeros(len(self.s), dtype=bool)
        for k in range(self.n_states):
            idx = np.flatnonzero(self.state_index == k)
            blocks = np.arange(len(idx)) // block
            n_blocks = blocks[-1] + 1 if len(idx) else 0
            chosen = (n_blocks - 1 - blocks) % n == 0
            held[idx[chosen]] = True
        return held

    def segments(self, mask: np.ndarray | None = None) -> list[np.ndarray]:
        """Index runs of consecutive samples in one segment (and inside ``mask``), length >= 2."""
        keep = np.ones(len(self.s), dtype=bool) if mask is None else mask
        runs, start = [], None
        for i in range(len(self.s)):
            same = start is not None and keep[i] and self.segment[i] == self.segment[i - 1]
            if not same:
                if start is not None and i - start >= 2:
                    runs.append(np.arange(start, i))
                start = i if keep[i] else None
        if start is not None and len(self.s) - start >= 2:
            runs.append(np.arange(start, len(self.s)))
        return runs

    def save(self, path: str | Path) -> None:
        """Write the dataset as .npz atomically (no half-written file is ever left behind)."""
        arrays = dict(
            s=self.s,
            u=self.u,
            state_index=self.state_index,
            segment=self.segment,
            falls=self.falls,
            diverged=self.diverged,
            state_labels=np.array(self.state_labels),
            spine_pitch_deg=np.array([b.spine_pitch_deg for b in self.body_states]),
            ankle_offset_deg=np.array([b.ankle_offset_deg for b in self.body_states]),
            elbow_pitch_deg=np.array([b.elbow_pitch_deg for b in self.body_states]),
            shoe=np.array([b.shoe for b in self.body_states]),
            robot=np.array(self.robot),
            control_period_s=np.array(self.control_period_s),
        )
        write_npz(path, arrays)

    @classmethod
    def load(cls, path: str | Path) -> "Dataset":
        z = read_npz(path, "data", "collect", required=DATASET_ARRAYS)
        _check_shapes(path, z)
        states = [
            BodyState(float(sp), float(off), float(el), str(sh))
            for sp, off, el, sh in zip(z["spine_pitch_deg"], z["ankle_offset_deg"], z["elbow_pitch_deg"], z["shoe"])
        ]
        labels = tuple(str(x) for x in z["state_labels"])
        if len(labels) != z["s"].shape[1]:
            raise FileFormatError(f"{path}: not a dpmpbkit data file ({len(labels)} state labels for s of "
                                  f"{z['s'].shape[1]} values)")
        return cls(z["s"], z["u"], z["state_index"], z["segment"], states, z["falls"], z["diverged"], str(z["robot"]),
                   float(z["control_period_s"]), labels)
