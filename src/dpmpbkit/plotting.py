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

    All body states are drawn one after another; dotted lines separate them and red
    ticks mark falls (the robot was stood up again there).
    """
    n = len(datasets)
    fig, axes = plt.subplots(n, 2, figsize=(13, 2.4 * n + 0.6), sharex=True, squeeze=False)
    for row, (method, ds) in enumerate(datasets.items()):
        t = np.arange(len(ds.u)) * control_period_s
        boundaries = np.flatnonzero(np.diff(ds.state_index)) + 1
        falls = np.flatnonzero((np.diff(ds.segment) != 0) & (np.diff(ds.state_index) == 0)) + 1
        for col, (y, label) in enumerate([(np.degrees(ds.u[:, 0]), r"$\theta^{ref}$ [deg]"), (ds.s[:, 0] * 100, r"$z_x$ [cm]")]):
            ax = axes[row, col]
            ax.plot(t, y, lw=0.6, color="C0" if col == 0 else "C1")
            for b in boundaries:
                ax.axvline(b * control_period_s, color="0.6", ls=":", lw=0.8)
            if len(falls):
                ax.plot(falls * control_period_s, np.full(len(falls), np.nanmax(y)), "|", color="red", ms=8,
                        label=f"falls ({len(falls)})")
                ax.legend(loc="upper right", fontsize=8)
            ax.set_ylabel(label)
            ax.set_title(f"{METHOD_LABELS.get(method, method)} Collection", fontsize=10, loc="left")
            ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel(f"time [s] ({len(next(iter(datasets.values())).body_states)} body states one after another)")
    fig.tight_layout()
    return fig
