"""Figures of the study (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..data import Dataset  # noqa: E402
from ..io import FIGURE_DPI, PAGE_WIDTH_IN, write_figure  # noqa: E402
from ..robot import TENSION  # noqa: E402

METHOD_LABELS = {"random": "Random", "gradual": "Gradual", "proposed": "Proposed"}


def save_figure(fig, path: str | Path) -> None:
    """Save a figure as PNG (atomically, without metadata that changes from run to run) and close it."""
    write_figure(path, fig)
    plt.close(fig)


def show(fig, dpi: int = FIGURE_DPI) -> None:
    """Show a figure in a notebook as a PNG output (whatever matplotlib's backend), then close it."""
    import io

    from IPython.display import Image, display

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, metadata={"Software": None})
    plt.close(fig)
    display(Image(data=buffer.getvalue()))


def plot_collection(datasets: dict[str, Dataset], control_period_s: float, spine_words=("spine pitch", "spine")):
    """Fig. "sim-collect": theta_ref and z_x over time for each collection method.

    Two rows per method: theta_ref and z_x of all body states one after another (named along
    the top; dotted lines between them); a red tick marks a fall, after which the robot was
    stood up again (the line breaks there). The last row: one body state (spine 0, offset 0)
    per method with theta_ref and z_x together, where the character of each method is
    easiest to see. ``spine_words``: what a body state's first angle is on the robot (long, short).
    """
    n = len(datasets)
    fig = plt.figure(figsize=(PAGE_WIDTH_IN, 1.05 * 2 * n + 2.6), layout="constrained")
    grid = fig.add_gridspec(2 * n + 1, n, height_ratios=[1.0] * (2 * n) + [1.9])
    first = None
    for row, (method, ds) in enumerate(datasets.items()):
        label = f"{METHOD_LABELS.get(method, method)} Collection"
        t = np.arange(len(ds.u)) * control_period_s
        boundaries = np.flatnonzero(np.diff(ds.state_index)) + 1
        falls = np.flatnonzero((np.diff(ds.segment) != 0) & (np.diff(ds.state_index) == 0)) + 1
        breaks = np.flatnonzero(np.diff(ds.segment) != 0) + 1  # resets and new body states: no line across
        theta_deg, zx_cm = np.degrees(ds.u[:, 0]), ds.s[:, 0] * 100
        for k, (y, ylabel, color) in enumerate([(theta_deg, r"$\theta^{ref}$ [deg]", "C0"),
                                                (zx_cm, r"$z_x$ [cm]", "C1")]):
            ax = fig.add_subplot(grid[2 * row + k, :], sharex=first)
            first = first or ax
            ax.plot(np.insert(t, breaks, np.nan), np.insert(y, breaks, np.nan), lw=0.5, color=color)
            for b in boundaries:
                ax.axvline(b * control_period_s, color="0.6", ls=":", lw=0.8)
            low, high = np.nanmin(y), np.nanmax(y)
            span = high - low
            ax.set_ylim(low - 0.05 * span, high + 0.25 * span)  # room above the data for the fall ticks
            ax.plot(falls * control_period_s, np.full(len(falls), high + 0.14 * span), "|", color="red", ms=6)
            ax.set_ylabel(ylabel, fontsize=8)
            ax.tick_params(labelsize=7.5, labelbottom=(row == n - 1 and k == 1))
            if k == 0:
                ax.set_title(f"{label}: {len(falls)} falls", fontsize=8.5, loc="left")
            ax.grid(alpha=0.3)
            if row == 0 and k == 0:
                edges = np.concatenate([[0], boundaries, [len(t)]]) * control_period_s
                top = ax.secondary_xaxis("top")
                top.set_xticks((edges[:-1] + edges[1:]) / 2,
                               [f"{b.spine_pitch_deg:+g}° / {b.ankle_offset_deg:+g}°" for b in ds.body_states],
                               fontsize=7)
                top.tick_params(length=0)
                top.set_xlabel(f"body state: {spine_words[0]} / ankle offset", fontsize=8)
            if row == n - 1 and k == 1:
                ax.set_xlabel(f"time [s] ({len(ds.body_states)} body states one after another)", fontsize=8)
        k0 = next((i for i, b in enumerate(ds.body_states) if b.spine_pitch_deg == 0 and b.ankle_offset_deg == 0), 0)
        idx = np.flatnonzero(ds.state_index == k0)
        tk = (idx - idx[0]) * control_period_s
        cut = np.flatnonzero(np.diff(ds.segment[idx]) != 0) + 1
        ax = fig.add_subplot(grid[2 * n, row])
        ax.plot(np.insert(tk, cut, np.nan), np.insert(theta_deg[idx], cut, np.nan), lw=0.8, color="C0")
        ax.set_ylabel(r"$\theta^{ref}$ [deg]", color="C0", fontsize=8)
        twin = ax.twinx()
        twin.plot(np.insert(tk, cut, np.nan), np.insert(zx_cm[idx], cut, np.nan), lw=0.8, color="C1", alpha=0.8)
        twin.set_ylabel(r"$z_x$ [cm]", color="C1", fontsize=8)
        for a in (ax, twin):
            a.tick_params(labelsize=7)
        b0 = ds.body_states[k0]
        ax.set_title(f"{METHOD_LABELS.get(method, method)}, ({b0.spine_pitch_deg:+g}°, {b0.ankle_offset_deg:+g}°)",
                     fontsize=8, loc="left")
        ax.grid(alpha=0.3)
        ax.set_xlabel("time [s]", fontsize=8)
    handles = [plt.Line2D([], [], color="red", marker="|", ls="none", ms=8),
               plt.Line2D([], [], color="0.6", ls=":")]
    fig.legend(handles, ["a fall (the robot is stood up again; the line breaks)", "next body state"],
               loc="outside lower center", ncols=2, fontsize=8, frameon=False)
    return fig


def annotate_apart(ax, xy: np.ndarray, labels: list[str], fontsize: float = 7.0) -> None:
    """Label each point of ``xy`` (data coordinates), each label on the side of its point
    where it overlaps the labels already placed (and the points) least."""
    ax.autoscale_view()
    fig = ax.figure
    to_px = ax.transData.transform
    pts = to_px(np.asarray(xy, dtype=float))
    scale = fig.dpi / 72.0  # points -> pixels
    placed: list[tuple[float, float, float, float]] = []
    candidates = [((5, 4), "left", "bottom"), ((5, -4), "left", "top"), ((-5, 4), "right", "bottom"),
                  ((-5, -4), "right", "top"), ((0, 8), "center", "bottom"), ((0, -8), "center", "top")]

    def box(p, offset, ha, va, text):
        w, h = 0.6 * fontsize * len(text) * scale, 1.2 * fontsize * scale
        x0 = p[0] + offset[0] * scale - {"left": 0, "center": w / 2, "right": w}[ha]
        y0 = p[1] + offset[1] * scale - {"bottom": 0, "top": h}[va]
        return x0, y0, x0 + w, y0 + h

    def overlap(a, b):
        return max(0.0, min(a[2], b[2]) - max(a[0], b[0])) * max(0.0, min(a[3], b[3]) - max(a[1], b[1]))

    dots = [(x - 4 * scale, y - 4 * scale, x + 4 * scale, y + 4 * scale) for x, y in pts]
    for p, text in zip(pts, labels):
        best = min(candidates, key=lambda c: sum(overlap(box(p, *c, text), o) for o in placed + dots))
        placed.append(box(p, *best, text))
        ax.annotate(text, ax.transData.inverted().transform(p), textcoords="offset points", xytext=best[0],
                    ha=best[1], va=best[2], fontsize=fontsize)


def _grid_edges(grid: np.ndarray) -> list[tuple[int, int]]:
    """Pairs of body states that are neighbours on the (spine, offset) grid."""
    edges = []
    for axis in range(grid.shape[1]):
        other = [a for a in range(grid.shape[1]) if a != axis]
        levels = np.unique(grid[:, axis])
        for i, gi in enumerate(grid):
            j = np.flatnonzero(np.all(grid[:, other] == gi[other], axis=1) & (grid[:, axis] > gi[axis]))
            if len(j):
                nxt = j[np.argmin(grid[j, axis])]
                if np.searchsorted(levels, grid[nxt, axis]) == np.searchsorted(levels, gi[axis]) + 1:
                    edges.append((i, int(nxt)))
    return edges


def plot_pb_maps(maps: dict, pb_metrics: dict, seed: int = 0, trajectories: dict | None = None,
                 spine_words=("spine pitch", "spine")):
    """Fig. "sim-pb": PCA of each method's trained PBs, labelled (spine, offset) in degrees
    (``spine_words``: what the first angle is on the robot, long and short).

    Neighbours on the body-state grid are joined (solid: same offset, spine changes;
    dashed: same spine, offset changes), so a distorted grid shows as crossing or folded
    lines. ``trajectories`` (method -> list of (label, p trajectory (T, N_p))) adds the
    online-adaptation paths of E4, starting at a circle and ending at a star.
    """
    from .pb_space import pb_pca

    n = len(maps)
    cols = 2 if n > 1 else 1
    rows = -(-(n + 1) // cols)  # and one cell for the legend, off the data
    fig, axes = plt.subplots(rows, cols, figsize=(PAGE_WIDTH_IN, 3.2 * rows + 0.3), squeeze=False,
                             layout="constrained")
    panels = axes.ravel()
    for ax, (method, (pb, grid)) in zip(panels, maps.items()):
        proj = pb_pca(pb, seed=seed)
        xy = proj(pb)
        for i, j in _grid_edges(grid):
            same_offset = grid[i, 1] == grid[j, 1]
            ax.plot(xy[[i, j], 0], xy[[i, j], 1], color="0.55", lw=1.0, ls="-" if same_offset else "--", zorder=1)
        sc = ax.scatter(xy[:, 0], xy[:, 1], c=grid[:, 1], cmap="coolwarm", s=np.interp(grid[:, 0], [-5, 5], [30, 120]),
                        edgecolor="k", zorder=3)
        for k, (label, traj) in enumerate((trajectories or {}).get(method, [])):
            t = proj(traj)
            color = f"C{k + 2}"
            ax.plot(t[:, 0], t[:, 1], "-", color=color, lw=1.4, zorder=4, label=f"online at {label}")
            ax.plot(t[0, 0], t[0, 1], "o", color=color, mfc="white", zorder=5)
            ax.plot(t[-1, 0], t[-1, 1], "*", color=color, ms=12, mec="k", zorder=5)
        ax.plot([], [], " ", label=f"(a, b): trained p of {spine_words[1]} a°, offset b°")
        if trajectories and trajectories.get(method):
            ax.plot([], [], "o", color="0.4", mfc="white", ls="none", label="online p: start")
            ax.plot([], [], "*", color="0.4", mec="k", ms=10, ls="none", label="online p: end")
        ax.plot([], [], color="0.55", lw=1.0, ls="-", label=f"grid: {spine_words[1]} changes")
        ax.plot([], [], color="0.55", lw=1.0, ls="--", label="grid: offset changes")
        m = pb_metrics.get(method, {})
        ev = proj.explained_variance_ratio
        ax.set_title(f"{METHOD_LABELS.get(method, method)} Collection: "
                     f"Procrustes disparity {m.get('procrustes_disparity', float('nan')):.3f}", fontsize=9)
        ax.set_xlabel(f"PC1 ({ev[0] * 100:.0f} %)", fontsize=8)
        ax.set_ylabel(f"PC2 ({ev[1] * 100:.0f} %)" if len(ev) > 1 else "PC2", fontsize=8)
        ax.tick_params(labelsize=8)
        ax.grid(alpha=0.3)
        ax.set_aspect("equal", adjustable="datalim")
        annotate_apart(ax, xy, [f"({sp:g}, {off:g})" for sp, off in grid], fontsize=7)
    key = panels[n]
    key.axis("off")
    key.legend(*panels[0].get_legend_handles_labels(), loc="center", fontsize=8, frameon=False)
    for ax in panels[n + 1:]:
        ax.set_visible(False)
    cbar = fig.colorbar(sc, ax=panels[:n].tolist(), shrink=0.8, pad=0.02)
    cbar.set_label(f"ankle offset [deg]  (marker size: {spine_words[0]})", fontsize=8)
    return fig


def plot_push_comparison(records: dict, metrics: dict, control_period_s: float, show_tension: bool = False,
                         show_command: bool = False, max_columns: int = 3):
    """Figs. "sim-control1/2/3": z_x (offset removed) after the push, one panel per controller.

    Every trial is one thin line with a dot per control step (the controller acts only at
    the dots); the title gives E_z (mean ± std over trials) and falls. With ``show_command``
    a panel under each draws the command theta^ref; with ``show_tension`` one draws
    ||f_t - f_(t-1)||_2 and gives E_f.
    """
    import math
    import textwrap

    n = len(records)
    cols = min(n, 2 if n == 4 else max_columns)
    extra = [kind for kind, on in (("command", show_command), ("tension", show_tension)) if on]
    block = 1 + len(extra)
    rows = math.ceil(n / cols) * block
    fig, axes = plt.subplots(rows, cols, figsize=(PAGE_WIDTH_IN, 2.1 * rows + 0.5), squeeze=False,
                             sharex=True, layout="constrained")
    chars = int(PAGE_WIDTH_IN / cols * 72 / (0.52 * 7.5))  # a title line that fits its panel at 7.5 pt
    used = set()
    line = {"lw": 0.9, "alpha": 0.8, "marker": "o", "ms": 2.0}
    trials = 0
    for k, (name, (desc, rec)) in enumerate(records.items()):
        row, col = (k // cols) * block, k % cols
        t = np.arange(rec.s.shape[1]) * control_period_s
        m = metrics[name]
        ax = axes[row, col]
        used.add((row, col))
        trials = max(trials, rec.s.shape[0])
        for i in range(rec.s.shape[0]):
            ax.plot(t, (rec.s[i, :, 0] - rec.z_offset[i, 0]) * 100, color=f"C{i}", **line)
        ax.axhline(0, color="0.5", lw=0.6)
        falls = f", {m['falls']} fell" if m["falls"] else ""
        ax.set_title(textwrap.fill(desc, chars) + f"\n$E_z$ = {m['E_z']:.3f} ± {m['E_z_std']:.3f} m{falls}",
                     fontsize=7.5)
        ax.tick_params(labelsize=7.5)
        ax.grid(alpha=0.3)
        ax.set_ylim(-12, 12)
        if col == 0:
            ax.set_ylabel(r"$z_x - z_x^{offset}$ [cm]")
        for j, kind in enumerate(extra, start=1):
            ax = axes[row + j, col]
            used.add((row + j, col))
            if kind == "command":
                for i in range(rec.u.shape[0]):
                    ax.plot(t[:-1], rec.u[i] * 1e3, color=f"C{i}", **line)
                ax.axhline(0, color="0.5", lw=0.6)
                if col == 0:
                    ax.set_ylabel(r"$\theta^{ref}$ [mrad]")
            else:
                df = np.linalg.norm(np.diff(rec.s[:, :, TENSION], axis=1), axis=2)
                for i in range(df.shape[0]):
                    ax.plot(t[1:], df[i], color=f"C{i}", **line)
                ax.set_title(f"$E_f$ = {m['E_f']:.1f} N", fontsize=8)
                if col == 0:
                    ax.set_ylabel(r"$\|f_t - f_{t-1}\|_2$ [N]")
            ax.tick_params(labelsize=7.5)
            ax.grid(alpha=0.3)
    for r in range(rows):
        for c in range(cols):
            if (r, c) not in used:
                axes[r, c].set_visible(False)
            elif r == rows - 1 or (r + 1, c) not in used:
                axes[r, c].set_xlabel("time after push start [s]")
                axes[r, c].tick_params(labelbottom=True)
    handles = [plt.Line2D([], [], color=f"C{i}", **line) for i in range(trials)]
    fig.legend(handles, [f"trial {i + 1}" for i in range(trials)], loc="outside lower center", ncols=trials,
               fontsize=8, frameon=False)
    return fig


POSTURE_MARKERS = {"M": "v", "Z": "o", "P": "^", "U": "s"}


def plot_shoe_pb_map(pb: np.ndarray, names: list[str], paths: dict, seed: int = 0):
    """Fig. "act-pb": PCA of the trained PBs of the shoe x posture states, coloured by shoe,
    marked by posture, with the online paths of p (circle: start, star: end)."""
    from .pb_space import pb_pca

    proj = pb_pca(pb, seed=seed)
    xy = proj(pb)
    shoes = sorted({n.split("/")[0] for n in names})
    colors = {s: f"C{i}" for i, s in enumerate(shoes)}
    fig, ax = plt.subplots(figsize=(PAGE_WIDTH_IN, 6.4), layout="constrained")
    for (x, y), name in zip(xy, names):
        shoe, posture = name.split("/")
        ax.scatter(x, y, s=90, color=colors[shoe], marker=POSTURE_MARKERS.get(posture, "D"), edgecolor="k", zorder=3)
    for s in shoes:
        ax.scatter([], [], color=colors[s], marker="o", edgecolor="k", label=s)
    for posture, marker in POSTURE_MARKERS.items():
        ax.scatter([], [], color="0.8", marker=marker, edgecolor="k", label=f"posture {posture}")
    for k, (test, path) in enumerate(paths.items()):
        t = proj(path)
        color = f"C{k + 4}"
        ax.plot(t[:, 0], t[:, 1], "-", color=color, lw=1.5, zorder=4, label=f"online at {test}")
        ax.plot(t[0, 0], t[0, 1], "o", color=color, mfc="white", zorder=5)
        ax.plot(t[-1, 0], t[-1, 1], "*", color=color, ms=13, mec="k", zorder=5)
    ax.plot([], [], "o", color="0.4", mfc="white", ls="none", label="online p: start")
    ax.plot([], [], "*", color="0.4", mec="k", ms=11, ls="none", label="online p: end")
    ev = proj.explained_variance_ratio
    ax.set_xlabel(f"PC1 ({ev[0] * 100:.0f} %)")
    ax.set_ylabel(f"PC2 ({ev[1] * 100:.0f} %)" if len(ev) > 1 else "PC2")
    ax.set_title("PB of the shoe x posture states (E8, emulated in simulation)", fontsize=10)
    ax.grid(alpha=0.3)
    annotate_apart(ax, xy, names, fontsize=8)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncols=4, fontsize=8, frameon=False)
    return fig


def plot_training_curve(curve: list[dict], run: str):
    """Train and held-out MSE per epoch of one training run (log scale)."""
    fig, ax = plt.subplots(figsize=(6, 3.5), layout="constrained")
    epochs = [row["epoch"] for row in curve]
    for name in (k for k in curve[0] if k != "epoch"):
        ax.semilogy(epochs, [row.get(name, np.nan) for row in curve], label=name)
    ax.set_xlabel("epoch")
    ax.set_ylabel("MSE (normalised units)")
    ax.set_title(f"training run {run}")
    ax.grid(alpha=0.3)
    ax.legend()
    return fig
