"""Figures of the study (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .collection import Dataset  # noqa: E402

METHOD_LABELS = {"random": "Random", "gradual": "Gradual", "proposed": "Proposed"}


def save_figure(fig, path: str | Path) -> None:
    """Save a figure as PNG without metadata that changes from run to run."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=120, metadata={"Software": None})
    tmp.replace(path)
    plt.close(fig)


def plot_collection(datasets: dict[str, Dataset], control_period_s: float):
    """Fig. "sim-collect": theta_ref and z_x over time for each collection method.

    Left and middle: all body states one after another; dotted lines separate them and
    red ticks mark falls (the robot was stood up again there). Right: one body state
    (spine 0, offset 0 when collected) with theta_ref and z_x together, where the
    character of each method is easiest to see.
    """
    n = len(datasets)
    fig, axes = plt.subplots(n, 3, figsize=(16, 2.5 * n + 0.6), squeeze=False,
                             gridspec_kw={"width_ratios": [2.2, 2.2, 1.4]})
    for row, (method, ds) in enumerate(datasets.items()):
        label = f"{METHOD_LABELS.get(method, method)} Collection"
        t = np.arange(len(ds.u)) * control_period_s
        boundaries = np.flatnonzero(np.diff(ds.state_index)) + 1
        falls = np.flatnonzero((np.diff(ds.segment) != 0) & (np.diff(ds.state_index) == 0)) + 1
        theta_deg, zx_cm = np.degrees(ds.u[:, 0]), ds.s[:, 0] * 100
        for col, (y, ylabel, color) in enumerate([(theta_deg, r"$\theta^{ref}$ [deg]", "C0"), (zx_cm, r"$z_x$ [cm]", "C1")]):
            ax = axes[row, col]
            ax.plot(t, y, lw=0.5, color=color)
            for b in boundaries:
                ax.axvline(b * control_period_s, color="0.6", ls=":", lw=0.8)
            if len(falls):
                ax.plot(falls * control_period_s, np.full(len(falls), np.nanmax(y)), "|", color="red", ms=8,
                        label=f"falls ({len(falls)})")
                ax.legend(loc="upper right", fontsize=8)
            ax.set_ylabel(ylabel)
            ax.set_title(label, fontsize=10, loc="left")
            ax.grid(alpha=0.3)
            if row == n - 1:
                ax.set_xlabel(f"time [s] ({len(ds.body_states)} body states one after another)")
        k = next((i for i, b in enumerate(ds.body_states) if b.spine_pitch_deg == 0 and b.ankle_offset_deg == 0), 0)
        idx = np.flatnonzero(ds.state_index == k)
        tk = (idx - idx[0]) * control_period_s
        ax = axes[row, 2]
        ax.plot(tk, theta_deg[idx], lw=0.8, color="C0")
        ax.set_ylabel(r"$\theta^{ref}$ [deg]", color="C0")
        twin = ax.twinx()
        twin.plot(tk, zx_cm[idx], lw=0.8, color="C1", alpha=0.8)
        twin.set_ylabel(r"$z_x$ [cm]", color="C1")
        ax.set_title(f"{label}, {ds.body_states[k].name}", fontsize=9, loc="left")
        ax.grid(alpha=0.3)
        if row == n - 1:
            ax.set_xlabel("time [s]")
    fig.tight_layout()
    return fig
