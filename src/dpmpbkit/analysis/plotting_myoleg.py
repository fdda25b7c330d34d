"""The figure of E11's body-change measurement on MyoLeg (stage e11_body_changes)."""

from __future__ import annotations

import numpy as np

from ..io import PAGE_WIDTH_IN
from .plotting import plt


def plot_body_changes(metrics: dict, step: dict, control_period_s: float):
    """Left: the centre of pressure after a step of theta_ref (+ and -), sampled finer than
    the control period (dotted: the control steps). Right: E_z with None after E5's push for
    every body change, with +-2 standard errors of its difference from the nominal body."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(PAGE_WIDTH_IN, 3.4), layout="constrained",
                                      gridspec_kw={"width_ratios": [1.0, 1.15]})
    rad = step["summary"]["step_rad"]
    for label, sign, color in (("plus", "+", "C3"), ("minus", "-", "C0")):
        t, cop = np.array(step[label]["time_s"]), np.array(step[label]["cop_forward_m"]) * 100
        left.plot(t, cop, color=color, lw=1.2, label=rf"$\theta^{{ref}}$ step {sign}{rad:g} rad")
    for k in range(1, int(t[-1] / control_period_s) + 1):
        left.axvline(k * control_period_s, color="0.8", ls=":", lw=0.7, zorder=0)
    left.axhline(0, color="0.5", lw=0.6)
    left.set_xlabel("time after the step [s]", fontsize=8)
    left.set_ylabel("forward CoP change [cm]", fontsize=8)
    s = step["summary"]
    left.set_title(f"+{rad:g} rad: first {s['wrong_way_m'] * 100:+.1f} cm (at {s['wrong_way_time_s']:.2f} s), "
                   f"then {s['final_shift_m'] * 100:+.1f} cm", fontsize=8, loc="left")
    left.legend(fontsize=7)
    left.tick_params(labelsize=7)
    left.grid(alpha=0.3)

    names = list(metrics)
    y = np.arange(len(names))[::-1]
    base = metrics["nominal"].get("E_z", np.nan)
    for yi, name in zip(y, names):
        m = metrics[name]
        if not m.get("stands"):
            right.text(base, yi, "  cannot stand still", va="center", ha="left", fontsize=7, color="C3")
            continue
        color = "C3" if m.get("clearly_changed") else "0.45"
        right.errorbar(m["E_z"], yi, xerr=2 * m.get("E_z_change_se", 0.0), fmt="o", color=color, capsize=3, ms=5)
        if m["falls"]:
            right.text(m["E_z"], yi + 0.25, f"{m['falls']} falls", fontsize=6.5, ha="center", color="C3")
    right.axvline(base, color="0.5", ls="--", lw=0.8, label="nominal body")
    right.set_yticks(y, names, fontsize=7)
    right.set_xlabel(r"$E_z$, None [m] ($\pm$2 SE of the change)", fontsize=8)
    right.set_title("push response (red: clearly changed)", fontsize=8, loc="left")
    right.tick_params(axis="x", labelsize=7)
    right.grid(alpha=0.3, axis="x")
    right.legend(fontsize=7, loc="lower right")
    return fig
