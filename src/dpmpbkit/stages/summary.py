"""The study at a glance (metrics/summary.json): a dozen headline numbers read from the
metric files of E1-E11, and the claims of this run's seed (the table over seeds is
``python -m dpmpbkit claims``)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..analysis.claims import ClaimRow, evaluate_claims, read_metric_files  # noqa: F401 (re-exported)
from ..names import metric_file
from ..io import write_json

E5_CONTROLLERS = ("none", "pd_tuned", "proposed")  # E5's E_z of the baselines and the paper's model


@dataclass
class SummaryResult:
    summary: dict  # experiment -> quantity (its unit in the name) -> run: `dvc metrics show` gives a column each
    claims: list[ClaimRow]


def run(metrics_dir: str | Path, methods, wrong_pb_states_deg, designs) -> SummaryResult:
    """Headline numbers of the metric files in ``metrics_dir``: collection ``methods``, E6's
    ``wrong_pb_states_deg`` (for the claims) and E9's ``designs`` (their names)."""
    m = read_metric_files(metrics_dir)
    e9 = m["generalisation"]["summary"]
    e10 = m["control_rate"]["summary"]
    summary = {
        "E1": {"collection_falls": {k: m["collect"][k]["falls"] for k in methods}},
        "E2": {"heldout_mse_1step": {k: m["train"][k]["mse_1step"] for k in (*methods, "proposed_nopb")
                                     if k in m["train"]}},
        "E5": {"E_z_m": {k: m["control"][k]["E_z"] for k in E5_CONTROLLERS}},
        "E9": {"E_z_over_none": {"pd_tuned": e9["pd_tuned"]["mean_ratio"],
                                 **{f"{d}_online": e9[f"{d}_online"]["mean_ratio"] for d in designs}}},
        # the time integral of |z_x - offset|: metres times seconds
        "E10": {"E_z_integral_m_s": {rate: {run: ez[e10["best_dpmpb"][rate] if run == "dpmpb" else run]
                                            for run in ("none", "pd_tuned", "dpmpb")}
                                     for rate, ez in e10["E_z_integral_ms"].items()}},
    }
    if metric_file("control", "myoleg") in m:  # E11: E1-E9 on MyoLeg
        summary["E11"] = {"E5_E_z_m": {k: m[metric_file("control", "myoleg")][k]["E_z"] for k in E5_CONTROLLERS}}
    if metric_file("generalisation", "myoleg") in m:
        e11 = m[metric_file("generalisation", "myoleg")]["summary"]
        summary["E11"]["E9_E_z_over_none"] = {k: e11[k]["mean_ratio"] for k in ("pd_tuned", "ours_online") if k in e11}
    claims = evaluate_claims([m], wrong_pb_states_deg)
    measured = [c for c in claims if c.seeds]
    summary["claims"] = {"held": sum(c.held == c.seeds for c in measured), "measured": len(measured)}
    return SummaryResult(summary, claims)


def save(result: SummaryResult, summary_path: str | Path) -> None:
    write_json(summary_path, result.summary)
