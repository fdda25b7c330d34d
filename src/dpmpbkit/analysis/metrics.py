"""Metrics of the study, each a plain function of recorded data."""

from __future__ import annotations

import numpy as np

from ..data import Dataset
from ..robot import PAD_X

# The farthest the ZMP can lie from the ankle: the toe and heel rows of load cells.
ZMP_BOUND_M = max(abs(x) for x in PAD_X)


def collect_metrics(dataset: Dataset, window: int = 10) -> dict:
    """E1: falls, diverged simulations (reset like a fall, counted apart), kept transitions (steps usable for training) and the character of the commands.

    ``command_step_growth``: mean |theta_ref step| in the last third of every body
    state's steps over that in the first third (1: as strong throughout; > 1: grows).
    ``command_step_modulation``: 1 - q20 / q80 of the mean |theta_ref step| over
    ``window``-step windows in the second half of every state's steps, where the
    amplitude has grown (near 0: steady; near 1: violent and slow phases alternate).
    Steps across a reset are left out.
    """
    step = np.abs(np.diff(dataset.u[:, 0]))
    same = dataset.transition_mask()[:-1]
    early, late, windows = [], [], []
    for k in range(len(dataset.body_states)):
        idx = np.flatnonzero(dataset.state_index[:-1] == k)
        idx = idx[same[idx]]
        third = len(idx) // 3
        if third:
            early.append(step[idx[:third]])
            late.append(step[idx[-third:]])
        second_half = idx[len(idx) // 2 :]
        for w in range(0, len(second_half) - window + 1, window):
            windows.append(step[second_half[w : w + window]].mean())
    early_mean = np.concatenate(early).mean() if early else np.nan
    late_mean = np.concatenate(late).mean() if late else np.nan
    q20, q80 = np.percentile(windows, [20, 80]) if windows else (np.nan, np.nan)
    return {
        "falls": int(dataset.falls.sum()),
        "diverged": int(dataset.diverged.sum()),
        "steps": int(dataset.transition_mask().sum()),
        "command_step_growth": float(late_mean / early_mean) if early_mean > 0 else float("nan"),
        "command_step_modulation": float(1 - q20 / q80) if q80 > 0 else float("nan"),
    }


def zmp_error(s, z_offset, fall_step=None, zmp_bound_m: float = ZMP_BOUND_M, zmp_x_index: int = 0) -> np.ndarray:
    """E_z of every trial: sum over the control steps of |z_x - z_x offset| (m).

    ``s`` (trials, steps + 1, N_s) as in a push record (its first row, the state when
    the push starts, is not counted); ``z_offset`` (trials, 2) the standing ZMP. From the
    step a trial fell on (``fall_step``), each step counts ``zmp_bound_m``, the farthest
    the ZMP can lie from the ankle (the toe and heel rows of load cells).
    """
    s = np.asarray(s, dtype=float)
    err = np.abs(s[:, 1:, zmp_x_index] - np.asarray(z_offset)[:, None, zmp_x_index])
    if fall_step is not None:
        for i, f in enumerate(np.asarray(fall_step)):
            if f >= 0:
                err[i, f:] = zmp_bound_m
    if np.isnan(err).any():
        raise ValueError("z_x is NaN in a step not marked as fallen")
    return err.sum(axis=1)


def tension_change(s, tension: slice) -> float:
    """E_f: RMS over all trials and control steps of ||f_t - f_(t-1)||_2 (N), steps after a fall left out."""
    f = np.asarray(s, dtype=float)[:, :, tension]
    sq = np.sum(np.diff(f, axis=1) ** 2, axis=2)
    if not np.isfinite(sq).any():  # every trial fell before a second reading
        return float("nan")
    return float(np.sqrt(np.nanmean(sq)))


def push_metrics(record, tension: slice) -> dict:
    """E_z (mean and sample standard deviation over trials), E_f (over all trials, and the sample
    standard deviation of the per-trial values), falls (diverged simulations included), diverged and
    trials of one push test."""
    ez = zmp_error(record.s, record.z_offset, record.fall_step)
    ef_trials = [tension_change(record.s[i : i + 1], tension) for i in range(len(record.s))]
    return {"E_z": float(ez.mean()), "E_z_std": sample_std(ez), "E_f": tension_change(record.s, tension),
            "E_f_std": sample_std(ef_trials), "falls": record.falls, "diverged": int(np.sum(record.diverged)),
            "trials": int(len(record.s))}


def sample_std(values) -> float:
    """The sample standard deviation (ddof = 1) of ``values``: the one spread of the study's tests
    (NaN for fewer than two values: no spread was measured)."""
    values = np.asarray(values, dtype=float)
    return float(np.std(values, ddof=1)) if len(values) > 1 else float("nan")


def mean_and_se(values) -> tuple[float, float]:
    """The mean of ``values`` and its standard error, sample_std / sqrt(n) (NaN for one value)."""
    values = np.asarray(values, dtype=float)
    return float(values.mean()), sample_std(values) / float(np.sqrt(len(values)))


def difference_se(std_a: float, n_a: int, std_b: float, n_b: int) -> float:
    """The standard error of the difference of two means, sqrt(s_a^2 / n_a + s_b^2 / n_b), from each
    side's sample standard deviation (:func:`sample_std`) and count."""
    return float(np.sqrt(std_a ** 2 / n_a + std_b ** 2 / n_b))


def exceeds_two_se(gap: float, se: float) -> bool:
    """Whether ``gap`` (> 0: in the direction asked) is larger than twice ``se``: the study's one test of
    "clearly", for every claim, summary and table (SPEC section 8). An unknown SE (NaN) is never clear."""
    return bool(np.isfinite(se) and gap > 2.0 * se)


def clearly_below(a: dict, b: dict, metric: str = "E_z") -> bool:
    """Whether a's ``metric`` is below b's by more than twice the standard error of the
    difference (from the sample spread over trials: ``<metric>_std`` and ``trials`` of each, as
    :func:`push_metrics` gives them): the study's test of a gap between two controllers."""
    se = difference_se(a[f"{metric}_std"], a["trials"], b[f"{metric}_std"], b["trials"])
    return exceeds_two_se(b[metric] - a[metric], se)
