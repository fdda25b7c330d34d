"""The E9 standing-bias figure: designs sharing a model and p share a panel."""

import types

import matplotlib.pyplot as plt

from dpmpbkit.analysis.plotting_generalisation import _bias_panels, plot_standing_bias


def _result(biases: dict[str, float]):
    states = [{"spine_deg": sp, "offset_deg": off,
               "standing_z_error": {run: {"bias_m": b + 0.001 * off, "rms_m": 0.0} for run, b in biases.items()}}
              for sp in (0.0, 5.0) for off in (-5.0, 0.0, 5.0)]
    return types.SimpleNamespace(states=states, grid=((0.0, 5.0), (-5.0, 0.0, 5.0)),
                                 axis_labels=("spine pitch", "ankle offset"))


def test_designs_with_the_same_curve_share_a_panel_and_others_do_not():
    result = _result({"paper_online": 0.02, "paper_gated_online": 0.02, "ours_online": 0.0, "drawn_online": 0.0,
                      "paper_nearest": 0.05, "ours_nearest": 0.01})
    panels = _bias_panels(result)
    assert panels == [(["ours", "drawn"], "online"), (["paper", "paper_gated"], "online"),
                      (["ours"], "nearest"), (["paper"], "nearest")]
    fig = plot_standing_bias(result)
    assert sum(ax.get_visible() for ax in fig.axes) == 4  # a 2 x 2 grid, online p above
    assert "ours / drawn designs" in fig.axes[0].get_title()
    plt.close(fig)


def test_a_different_p_gives_its_own_panel():
    result = _result({"ours_online": 0.0, "drawn_online": 0.0})
    result.states[0]["standing_z_error"]["drawn_online"]["bias_m"] += 1e-9
    assert len(_bias_panels(result)) == 2


def test_an_ensemble_design_says_how_many_models_it_runs():
    result = _result({"paper_online": 0.02, "ours_online": 0.0})
    result.design_runs = {"paper": ["proposed"], "ours": ["ours", "ours_member1", "ours_member2"]}
    fig = plot_standing_bias(result)
    titles = [ax.get_title() for ax in fig.axes if ax.get_visible()]
    assert any(t.startswith("ours design (ensemble of 3 models):") for t in titles)
    assert any(t.startswith("paper design:") for t in titles)
    plt.close(fig)


def test_e10s_figure_names_and_colours_each_replanned_model_from_its_rows():
    """A slower model of any period is labelled and coloured from the rows' ``replanned``, not a fixed list."""
    import numpy as np

    from dpmpbkit.analysis.plotting_rate import plot_control_rate, run_styles

    def run(ez):
        return {"E_z_integral_ms": ez, "E_z_integral_ms_std": 0.001, "falls": 0, "trials": 2}

    rates = {"5hz": {"period_s": 0.2, "rate_hz": 5.0, "horizons": {"dpmpb": 6}, "runs": {
                 "none": run(0.07), "pd_tuned": run(0.04), "dpmpb": run(0.05)}},
             "25hz": {"period_s": 0.04, "rate_hz": 25.0, "horizons": {}, "runs": {
                 "none": run(0.07), "pd_tuned": run(0.03), "dpmpb_5hz_model": run(0.035)},
                 "replanned": {"dpmpb_5hz_model": {"n_step": 6, "model_steps": 5, "model_step_s": 0.2,
                                                   "model_period_s": 0.2}}}}
    labels, colors = run_styles(rates)
    assert labels["dpmpb_5hz_model"] == "DPMPB, the 5 Hz model re-planned every period"
    assert colors["dpmpb_5hz_model"] not in {colors[r] for r in ("none", "pd_tuned", "dpmpb")}
    traces = {name: {r: np.zeros(50) for r in row["runs"]} for name, row in rates.items()}
    fig = plot_control_rate(rates, traces)
    legend = [t.get_text() for t in fig.axes[-1].get_legend().get_texts()]
    assert "DPMPB, the 5 Hz model re-planned every period" in legend and len(legend) == 4
    plt.close(fig)
