"""Figures of E9 (ours): E_z / E_z(None) over the body-state grid, and the model's standing bias."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import TwoSlopeNorm  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

CONTROLLER_LABELS = {"pd_tuned": "tuned PD", "online": "DPMPB, p online in the state",
                     "nearest": "DPMPB, p of the nearest trained state"}


def _models(result, design: str) -> str:
    """" (ensemble of n models)" for a design run on several models, else nothing."""
    n = len(getattr(result, "design_runs", {}).get(design, ()))
    return f" (ensemble of {n} models)" if n > 1 else ""


def _label(run: str, result) -> str:
    if run in CONTROLLER_LABELS:
        return CONTROLLER_LABELS[run]
    design, _, kind = run.rpartition("_")
    return f"{design} design{_models(result, design)}:\n{CONTROLLER_LABELS.get(kind, kind)}"  # 2 lines: fits a panel


def plot_generalisation(result, kind: str = "online"):
    """Heat maps of E_z / E_z(None) (blue: better than holding still, red: worse; log colour
    scale) over (ankle offset, spine pitch): the tuned PD and each design's DPMPB with p of
    ``kind`` ("online": found online in the state; "nearest": the nearest trained state's).
    Each cell gives the ratio and, under it, ×n for n falls; hatching marks the states where
    the validity gate held in a trial; outlined cells or gold dots the body states the design
    was trained on (a cell's numbers sit on the side away from a dot)."""
    from matplotlib.patches import Patch

    spines, offsets = result.grid
    runs = [r for r in result.states[0]["runs"] if r == "pd_tuned" or r.endswith(f"_{kind}")]
    cols = 2
    rows = -(-len(runs) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(7.0, 2.95 * rows + 0.9), squeeze=False, layout="constrained")
    norm = TwoSlopeNorm(vmin=-2.0, vcenter=0.0, vmax=2.0)
    index = {(s["spine_deg"], s["offset_deg"]): s for s in result.states}
    # cells equally wide whatever the spacing of the grid values (no crowded ticks); a state
    # between grid values is drawn where it lies between their cells
    xe, ye = np.arange(len(offsets) + 1) - 0.5, np.arange(len(spines) + 1) - 0.5

    def at(values, grid):
        return np.interp(values, grid, np.arange(len(grid)))

    mesh = None
    for k, run in enumerate(runs):
        ax = axes[k // cols, k % cols]
        ratio = np.array([[index[(sp, off)]["runs"][run]["ratio_to_none"] for off in offsets] for sp in spines])
        mesh = ax.pcolormesh(xe, ye, np.log2(ratio), cmap="RdBu_r", norm=norm, shading="flat")
        design = run.rpartition("_")[0]
        trained = np.asarray(result.trained_states.get(design, []), dtype=float).reshape(-1, 2)
        on_grid = [(sp, off) for sp, off in trained if sp in spines and off in offsets]
        dots = np.empty((0, 2))
        if len(on_grid) == len(trained):
            for sp, off in on_grid:
                i, j = list(spines).index(sp), list(offsets).index(off)
                ax.add_patch(Rectangle((xe[j], ye[i]), 1, 1, fill=False, lw=1.8, ec="k"))
        else:
            dots = np.column_stack([at(trained[:, 1], offsets), at(trained[:, 0], spines)])
            ax.plot(dots[:, 0], dots[:, 1], "o", ms=3.5, mfc="gold", mec="k", mew=0.6, zorder=4)
        for i, sp in enumerate(spines):
            for j, off in enumerate(offsets):
                m = index[(sp, off)]["runs"][run]
                if m.get("gate_held_steps", 0) > 0:  # the validity gate held (or handed over) in a trial
                    ax.add_patch(Rectangle((xe[j], ye[i]), 1, 1, fill=False, hatch="///", ec="0.65", lw=0))
                inside = [d for d in dots if abs(d[0] - j) < 0.5 and abs(d[1] - i) < 0.5]
                dy = -0.28 if inside and inside[0][1] > i else (0.28 if inside else 0.0)  # away from a dot
                text = f"{ratio[i, j]:.2f}" + (f"\n×{m['falls']}" if m["falls"] else "")
                ax.text(j, i + dy, text, ha="center", va="center", fontsize=8, linespacing=0.9,
                        color="white" if abs(np.log2(ratio[i, j])) > 1.2 else "black", zorder=5)
        s = result.summary[run]
        name = CONTROLLER_LABELS[run] if run in CONTROLLER_LABELS else f"{design} design{_models(result, design)}"
        ax.set_title(f"{name}\nmean {s['mean_ratio']:.2f}, worst {s['worst_ratio']:.2f}, falls {s['falls']}\n"
                     f"better / worse than None: {s['states_better_than_none']} / {s['states_worse_than_none']}",
                     fontsize=7.5)
        ax.set_xticks(range(len(offsets)), [f"{v:g}" for v in offsets], fontsize=7.5)
        ax.set_yticks(range(len(spines)), [f"{v:g}" for v in spines], fontsize=7.5)
        if k // cols == rows - 1 or k + cols >= len(runs):
            ax.set_xlabel(f"{result.axis_labels[1]} [deg]", fontsize=8)
        if k % cols == 0:
            ax.set_ylabel(f"{result.axis_labels[0]} [deg]", fontsize=8)
    for k in range(len(runs), rows * cols):
        axes[k // cols, k % cols].set_visible(False)
    cbar = fig.colorbar(mesh, ax=axes.ravel().tolist(), shrink=0.6, pad=0.02)
    ticks = np.array([-2, -1, 0, 1, 2])
    cbar.set_ticks(ticks)
    cbar.set_ticklabels([f"{2.0 ** t:g}" for t in ticks])
    cbar.set_label(r"$E_z$ / $E_z$(None)", fontsize=8)
    key = [Patch(facecolor="white", edgecolor="k", lw=1.8, label="trained state (on the grid)"),
           plt.Line2D([], [], marker="o", ls="none", ms=4, mfc="gold", mec="k", label="trained state (drawn)"),
           Patch(facecolor="white", edgecolor="0.45", hatch="////", label="the validity gate held in a trial"),
           plt.Line2D([], [], ls="none", label="×n under a ratio: n falls")]
    fig.legend(handles=key, loc="outside lower center", ncols=2, fontsize=7.5, frameon=False)
    fig.suptitle(f"E9: $E_z$ / $E_z$(None) at each body state; DPMPB with {CONTROLLER_LABELS[kind].split(', ')[1]}",
                 fontsize=9)
    return fig


def _bias_panels(result) -> list[tuple[list[str], str]]:
    """The distinct standing-bias curves: (designs, p kind) per panel. Designs that share a
    model and p (the gate changes only what the controller does) have the same curve and
    share one panel."""
    spines, offsets = result.grid
    index = {(s["spine_deg"], s["offset_deg"]): s for s in result.states}
    panels: dict[tuple, tuple[list[str], str]] = {}
    for run in result.states[0]["standing_z_error"]:
        design, _, kind = run.rpartition("_")
        curve = tuple(index[(sp, off)]["standing_z_error"][run]["bias_m"] for sp in spines for off in offsets)
        panels.setdefault((kind, curve), ([], kind))[0].append(design)
    return sorted(panels.values(), key=lambda p: (p[1] != "online", p[0]))


def plot_standing_bias(result):
    """The model's 1-step z_x prediction bias while standing, over the ankle offset, one panel
    per model and p (designs sharing both share a panel; one line per spine pitch; the grey
    band is ±1 cm), online p in the top row, the nearest trained p below."""
    spines, offsets = result.grid
    rows: dict[str, list[list[str]]] = {}  # p kind -> the designs of each of its panels
    for designs, kind in _bias_panels(result):
        rows.setdefault(kind, []).append(designs)
    cols = max(len(row) for row in rows.values())
    fig, axes = plt.subplots(len(rows), cols, figsize=(7.0, 2.9 * len(rows) + 0.3), squeeze=False,
                             sharex=True, sharey=True, layout="constrained")
    index = {(s["spine_deg"], s["offset_deg"]): s for s in result.states}
    bottom = len(list(rows.values())[-1])  # columns with a panel in the last row
    for r, (kind, row) in enumerate(rows.items()):
        for c in range(cols):
            ax = axes[r, c]
            if c >= len(row):
                ax.set_visible(False)
                continue
            ax.axhspan(-1, 1, color="0.9")
            for k, sp in enumerate(spines):
                bias = [index[(sp, off)]["standing_z_error"][f"{row[c][0]}_{kind}"]["bias_m"] * 100 for off in offsets]
                ax.plot(offsets, bias, "o-", ms=3, lw=1.0, color=plt.cm.viridis(k / max(1, len(spines) - 1)),
                        label=f"{result.axis_labels[0].split(' ')[0]} {sp:g}°")
            ax.axhline(0, color="0.4", lw=0.6)
            plural = "s" if len(row[c]) > 1 else ""
            ax.set_title(f"{' / '.join(row[c])} design{plural}{_models(result, row[c][0])}:\n"
                         f"{CONTROLLER_LABELS.get(kind, kind)}", fontsize=8)
            ax.grid(alpha=0.3)
            if r == len(rows) - 1 or c >= bottom:  # the lowest panel of its column
                ax.set_xlabel(f"{result.axis_labels[1]} [deg]")
                ax.xaxis.set_tick_params(labelbottom=True)
        axes[r, 0].set_ylabel("standing 1-step $z_x$ bias [cm]")
    axes[0, 0].legend(fontsize=6, loc="best")
    return fig
