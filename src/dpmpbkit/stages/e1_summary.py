"""E1 summary: the three collection methods side by side (Fig. "sim-collect") and
metrics/collect.json."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..analysis.metrics import collect_metrics
from ..data import Dataset
from ..io import write_json
from ..robot import PlantKind


@dataclass
class SummaryResult:
    datasets: dict[str, Dataset]
    metrics: dict[str, dict]  # method -> collect_metrics
    control_period_s: float
    spine_words: tuple[str, str]  # the plant's (robot/plant.py)


def run(methods, plant: PlantKind, data_dir: str | Path) -> SummaryResult:
    """Read <data_dir>/<method>.npz of every method (collected on ``plant``)."""
    datasets = {m: Dataset.load(Path(data_dir) / f"{m}.npz") for m in methods}
    return SummaryResult(datasets, {m: collect_metrics(ds) for m, ds in datasets.items()}, plant.control_period_s,
                         plant.spine_words)


def figures(result: SummaryResult) -> dict:
    from ..analysis.plotting import plot_collection

    return {"sim_collect": plot_collection(result.datasets, result.control_period_s, result.spine_words)}


def save(result: SummaryResult, figure_path: str | Path, metrics_path: str | Path) -> None:
    from ..analysis.plotting import save_figure

    write_json(metrics_path, result.metrics)
    save_figure(figures(result)["sim_collect"], figure_path)
