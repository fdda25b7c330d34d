"""E10's figure: balance control at several control rates (ours)."""

from __future__ import annotations

import matplotlib
import matplotlib.lines
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

LABELS = {"none": r"None ($\theta^{ref}$ = 0)", "pd_tuned": "PD tuned at this rate", "pd_tuned_raw": "its gains, z_x read raw",
          "dpmpb": "DPMPB, the paper's $N_{step}$", "dpmpb_long": "DPMPB, long horizon"}
COLORS = {"none": "0.45", "pd_tuned": "tab:green", "pd_tuned_raw": "tab:orange", "dpmpb": "tab:blue",
          "dpmpb_long": "tab:red"}
REPLANNED_COLORS = ("tab:purple", "tab:brown", "tab:olive", "tab:cyan", "tab:pink")  # by model period, slowest first


def _replanned(rates: dict[str, dict]) -> dict[str, float]:
    """Every re-planned run of any rate -> its model's period, slowest model first."""
    found = {run: m["model_period_s"] for row in rates.values() for run, m in row.get("replanned", {}).items()}
    return dict(sorted(found.items(), key=lambda item: -item[1]))


def run_styles(rates: dict[str, dict]) -> tuple[dict[str, str], dict[str, str]]:
    """The label and the colour of every run of the bottom panel: the fixed runs, then each
    slower rate's model re-planned (named and coloured from the rows' ``replanned``)."""
    replanned = _replanned(rates)
    labels = {**LABELS, **{run: f"DPMPB, the {1 / p:.3g} Hz model re-planned every period" for run, p in replanned.items()}}
    colors = {**COLORS, **{run: REPLANNED_COLORS[i % len(REPLANNED_COLORS)] for i, run in enumerate(replanned)}}
    return labels, colors


def _label(run: str, row: dict) -> str:
    if run in row.get("replanned", {}):
        m = row["replanned"][run]
        return f"DPMPB, {1 / m['model_period_s']:.3g} Hz model ({m['model_steps']} periods a step)"
    if run.startswith("dpmpb"):
        n = row["horizons"][run]
        return f"DPMPB, $N_{{step}}$ = {n} ({n * row['period_s']:.2g} s)"
    return LABELS[run]


def plot_control_rate(rates: dict[str, dict], traces: dict[str, dict[str, np.ndarray]]):
    """Top: z_x - offset after the push (trial 1, measured every 10 ms) per rate, for None, the tuned PD and the
    best DPMPB run. Bottom: the time
    integral of |z_x - offset| (mean and standard deviation over trials; a cross: a trial
    fell) per controller over the rate, both axes logarithmic."""
    names = list(rates)
    labels, colors = run_styles(rates)
    cols = 2
    top_rows = -(-len(names) // cols)
    fig = plt.figure(figsize=(7.0, 2.3 * top_rows + 3.2), layout="constrained")
    grid = fig.add_gridspec(top_rows + 1, cols, height_ratios=[1.0] * top_rows + [1.5])
    first = None
    for i, name in enumerate(names):
        row = rates[name]
        ax = fig.add_subplot(grid[i // cols, i % cols], sharey=first)
        first = first or ax
        dpmpb = [r for r in traces[name] if r.startswith("dpmpb")]
        best = min(dpmpb, key=lambda r: row["runs"][r]["E_z_integral_ms"])  # the others: the panel below
        for run in ("none", "pd_tuned", best):
            z = traces[name][run]
            ax.plot(np.arange(len(z)) * 0.01, z * 100, color=colors[run], lw=1.0,
                    label=("best " if len(dpmpb) > 1 and run == best else "") + _label(run, row))
        ax.axhline(0.0, color="0.8", lw=0.6)
        ax.set_title(f"{row['rate_hz']:.3g} Hz (period {row['period_s'] * 1e3:.0f} ms)", fontsize=9)
        ax.tick_params(labelsize=7.5)
        if i // cols == top_rows - 1:
            ax.set_xlabel("time after the push starts [s]", fontsize=8)
        if i % cols == 0:
            ax.set_ylabel(r"$z_x$ − offset [cm]" "\n" r"trial 1, every 10 ms", fontsize=8)
        ax.legend(fontsize=6.5, loc="upper right")
    ax = fig.add_subplot(grid[top_rows, :])
    hz = [rates[n]["rate_hz"] for n in names]
    for run in labels:
        pts = [(rates[n]["rate_hz"], rates[n]["runs"][run]) for n in names if run in rates[n]["runs"]]
        if not pts:
            continue
        x = np.array([p[0] for p in pts])
        y = np.array([p[1]["E_z_integral_ms"] for p in pts])
        e = np.nan_to_num([p[1]["E_z_integral_ms_std"] for p in pts])  # one trial: no spread, no bar
        # log axis: a fall's E_z is 10-20 x the others'; the lower bar stops short of zero
        ax.errorbar(x, y, yerr=(np.minimum(e, 0.9 * y), e), color=colors[run], marker="o", ms=4, capsize=3,
                    label=labels[run])
        fell = [p[0] for p in pts if p[1]["falls"]]
        ax.plot(fell, [rates[n]["runs"][run]["E_z_integral_ms"] for n in names
                       if run in rates[n]["runs"] and rates[n]["runs"][run]["falls"]], "x", color=colors[run], ms=9)
    ax.set_xscale("log")
    ax.set_yscale("log")
    values = [r["E_z_integral_ms"] + np.nan_to_num(r["E_z_integral_ms_std"]) for n in names
              for r in rates[n]["runs"].values()]
    ax.set_ylim(min(r["E_z_integral_ms"] for n in names for r in rates[n]["runs"].values()) / 1.3,
                max(values) * 2.6)  # room above the highest point and its bar for the legend
    lo, hi = ax.get_ylim()  # plain numbers (0.05, not 5 x 10^-2) at 1-2-5 steps inside the data's range
    ticks = [v for v in np.outer(10.0 ** np.arange(-3, 2), (1, 2, 3, 5)).ravel() if lo <= v <= hi]
    ax.set_yticks(ticks, [f"{v:g}" for v in ticks])
    ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xticks(hz, [f"{h:.3g}" for h in hz])
    ax.tick_params(labelsize=7.5)
    ax.set_xlabel("control rate [Hz]", fontsize=8)
    ax.set_ylabel(r"$\int |z_x - z_x^{offset}|\,dt$ over 6 s" "\n" r"[m s], log scale", fontsize=8)
    trials = rates[names[0]]["runs"]["none"]["trials"]
    ax.set_title(rf"$E_z$ as a time integral ({trials} trials, mean ± sd; × a fall)", fontsize=9)
    ax.legend(fontsize=6.5, loc="upper left", ncol=2)
    return fig


def plot_pd_rates(rates: dict[str, dict], traces: dict[str, dict[str, np.ndarray]],
                  commands: dict[str, dict[str, np.ndarray]], steps: dict[str, np.ndarray], shown_s: float = 3.0):
    """Per rate (columns): z_x − offset (top, every 10 ms) and theta_ref (middle, held over each control
    period) of trial 1 after the push, for the tuned PD reading z_x through its filter and, where the
    filter is longer than a period, the same gains reading z_x raw; the first ``shown_s`` seconds.
    Bottom: z_x after a step of theta_ref from standing (the plant at that period, no controller)."""
    names = list(rates)
    fig, axes = plt.subplots(3, len(names), figsize=(7.0, 6.4), sharey="row", layout="constrained", squeeze=False)
    for j, name in enumerate(names):
        row = rates[name]
        period = row["period_s"]
        for run in ("pd_tuned", "pd_tuned_raw"):
            if run not in commands[name]:
                continue
            z = traces[name][run]
            n = min(len(z), int(round(shown_s / 0.01)))
            style = dict(color=COLORS[run], lw=1.0, ls="-" if run == "pd_tuned" else "--")
            axes[0, j].plot(np.arange(n) * 0.01, z[:n] * 100, **style)
            u = np.asarray(commands[name][run], dtype=float)
            k = min(len(u), int(round(shown_s / period)))
            axes[1, j].step(np.arange(k + 1) * period, np.append(u[:k], u[k - 1]) * 1e3, where="post", **style)
        gains = row["pd_tuned"]
        axes[0, j].set_title(f"{row['rate_hz']:.3g} Hz, z_x over {gains['filter_steps']} period(s)\n"
                             f"$K_P$ {gains['kp']:+.2g}, $K_D$ {gains['kd']:+.2g}", fontsize=7.5)
        for ax in axes[:, j]:
            ax.axhline(0.0, color="0.8", lw=0.6)
            ax.tick_params(labelsize=7.5)
        axes[1, j].set_xlabel("after the push [s]", fontsize=7.5)
        axes[1, j].sharex(axes[0, j])
        step = rates[name]["step_response"]
        axes[2, j].plot(np.arange(1, len(steps[name]) + 1) * 0.01, steps[name] * 100, color="0.2", lw=1.0)
        axes[2, j].axhline(0.0, color="0.8", lw=0.6)
        axes[2, j].set_title(f"ramp {step['servo_ramp_s'] * 1e3:.0f} ms; dip {step['dip_m'] * 100:.1f} cm\n"
                             f"at {step['dip_s'] * 1e3:.0f} ms", fontsize=7.5)
        axes[2, j].set_xlabel(rf"after a {step['step_rad'] * 1e3:.0f} mrad step [s]", fontsize=7.5)
        axes[2, j].tick_params(labelsize=7.5)
    axes[0, 0].set_ylabel(r"$z_x$ − offset [cm]", fontsize=8)
    axes[1, 0].set_ylabel(r"$\theta^{ref}$ [mrad]", fontsize=8)
    axes[2, 0].set_ylabel(r"$z_x$ after a step [cm]", fontsize=8)
    handles = [matplotlib.lines.Line2D([], [], color=COLORS[r], lw=1.0, ls="-" if r == "pd_tuned" else "--",
                                       label=LABELS[r] + (", z_x through its filter" if r == "pd_tuned" else ""))
               for r in ("pd_tuned", "pd_tuned_raw")]
    fig.legend(handles=handles, loc="outside upper center", ncol=2, fontsize=7.5,
               title="The tuned PD at each rate, trial 1 (top: z_x, middle: its θ^ref); bottom: the plant alone",
               title_fontsize=8)
    return fig
