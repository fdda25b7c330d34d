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


def plot_generalisation(result):
    """Heat maps of E_z / E_z(None) (blue: better than holding still, red: worse; log colour
    scale) per controller over (ankle offset, spine pitch); x marks falls, h the states where
    the validity gate held in a trial, outlines or dots the body states each design was trained on."""
    spines, offsets = result.grid
    runs = [r for r in result.states[0]["runs"] if r != "none"]
    cols = min(len(runs), 3)
    rows = -(-len(runs) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols + 1.0, 3.9 * rows + 0.4), squeeze=False,
                             layout="constrained")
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
        for i, sp in enumerate(spines):
            for j, off in enumerate(offsets):
                m = index[(sp, off)]["runs"][run]
                held = m.get("gate_held_steps", 0) > 0  # the validity gate held (or handed over) in a trial
                text = f"{ratio[i, j]:.2f}" + ("h" if held else "") + (f"\n×{m['falls']}" if m["falls"] else "")
                ax.text(j, i, text, ha="center", va="center", fontsize=6.5,
                        color="white" if abs(np.log2(ratio[i, j])) > 1.2 else "black")
        design = run.rpartition("_")[0]
        trained = np.asarray(result.trained_states.get(design, []), dtype=float).reshape(-1, 2)
        on_grid = [(sp, off) for sp, off in trained if sp in spines and off in offsets]
        if len(on_grid) == len(trained):
            for sp, off in on_grid:
                i, j = list(spines).index(sp), list(offsets).index(off)
                ax.add_patch(Rectangle((xe[j], ye[i]), xe[j + 1] - xe[j], ye[i + 1] - ye[i], fill=False, lw=2.0,
                                       ec="k"))
        else:
            ax.plot(at(trained[:, 1], offsets), at(trained[:, 0], spines), "o", ms=5, mfc="gold", mec="k",
                    label="trained states")
            ax.legend(loc="lower right", fontsize=6)
        s = result.summary[run]
        ax.set_title(f"{_label(run, result)}\nmean {s['mean_ratio']:.2f}, worst {s['worst_ratio']:.2f}, "
                     f"falls {s['falls']}, better/worse than None in "
                     f"{s['states_better_than_none']}/{s['states_worse_than_none']}",
                     fontsize=8)
        ax.set_xlabel(r"ankle offset $\theta^{offset}_{a-p}$ [deg]")
        ax.set_ylabel(r"spine pitch $\theta_{s-p}$ [deg]")
        ax.set_xticks(range(len(offsets)), [f"{v:g}" for v in offsets])
        ax.set_yticks(range(len(spines)), [f"{v:g}" for v in spines])
    for k in range(len(runs), rows * cols):
        axes[k // cols, k % cols].set_visible(False)
    cbar = fig.colorbar(mesh, ax=axes.ravel().tolist(), shrink=0.8)
    ticks = np.array([-2, -1, 0, 1, 2])
    cbar.set_ticks(ticks)
    cbar.set_ticklabels([f"{2.0 ** t:g}" for t in ticks])
    cbar.set_label(r"$E_z$ / $E_z$(None)  (outlined: trained states; ×n: falls; h: the gate held in a trial)")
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
    fig, axes = plt.subplots(len(rows), cols, figsize=(4.4 * cols + 0.4, 3.3 * len(rows) + 0.3), squeeze=False,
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
                        label=f"spine {sp:g}°")
            ax.axhline(0, color="0.4", lw=0.6)
            plural = "s" if len(row[c]) > 1 else ""
            ax.set_title(f"{' / '.join(row[c])} design{plural}{_models(result, row[c][0])}:\n"
                         f"{CONTROLLER_LABELS.get(kind, kind)}", fontsize=8)
            ax.grid(alpha=0.3)
            if r == len(rows) - 1 or c >= bottom:  # the lowest panel of its column
                ax.set_xlabel(r"ankle offset $\theta^{offset}_{a-p}$ [deg]")
                ax.xaxis.set_tick_params(labelbottom=True)
        axes[r, 0].set_ylabel("standing 1-step $z_x$ bias [cm]")
    axes[0, 0].legend(fontsize=6, loc="best")
    return fig
