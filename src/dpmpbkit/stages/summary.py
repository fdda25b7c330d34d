"""The study at a glance (metrics/summary.json): a dozen headline numbers read from the
metric files of E1-E10, and the claims of this run's seed (the table over seeds is
``python -m dpmpbkit claims``)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..analysis.claims import ClaimRow, evaluate_claims
from ..io import read_json, write_json

# the metric files the claims read (metrics/<name>.json)
METRIC_FILES = ("collect", "train", "pb", "online", "control", "shoes", "generalisation", "control_rate")
E5_CONTROLLERS = ("none", "pd_tuned", "proposed")  # E5's E_z of the baselines and the paper's model


@dataclass
class SummaryResult:
    summary: dict  # nested two levels deep, so `dvc metrics show` prints one column per number
    claims: list[ClaimRow]


def read_metric_files(metrics_dir: str | Path) -> dict:
    """metrics/<name>.json of every file the claims read that exists, by name."""
    files = {}
    for name in METRIC_FILES:
        path = Path(metrics_dir) / f"{name}.json"
        if path.exists():
            files[name] = read_json(path)
    return files


def run(metrics_dir: str | Path, methods, wrong_pb_states_deg, designs) -> SummaryResult:
    """Headline numbers of the metric files in ``metrics_dir``: collection ``methods``, E6's
    ``wrong_pb_states_deg`` (for the claims) and E9's ``designs`` (their names)."""
    m = read_metric_files(metrics_dir)
    summary = {
        "collect_falls": {k: m["collect"][k]["falls"] for k in methods},
        "mse_1step": {k: m["train"][k]["mse_1step"] for k in (*methods, "proposed_nopb") if k in m["train"]},
        "E5_E_z_m": {k: m["control"][k]["E_z"] for k in E5_CONTROLLERS},
    }
    e9 = m["generalisation"]["summary"]
    summary["E9_ratio_to_none"] = {"pd_tuned": e9["pd_tuned"]["mean_ratio"],
                                   **{f"{d}_online": e9[f"{d}_online"]["mean_ratio"] for d in designs}}
    e10 = m["control_rate"]["summary"]
    summary["E10_E_z_integral_ms"] = {f"{rate}_{run}": ez[e10["best_dpmpb"][rate] if run == "dpmpb" else run]
                                      for rate, ez in e10["E_z_integral_ms"].items() for run in ("none", "pd_tuned", "dpmpb")}
    claims = evaluate_claims([m], wrong_pb_states_deg)
    measured = [c for c in claims if c.seeds]
    summary["claims"] = {"held": sum(c.held == c.seeds for c in measured), "measured": len(measured)}
    return SummaryResult(summary, claims)


def save(result: SummaryResult, summary_path: str | Path) -> None:
    write_json(summary_path, result.summary)
