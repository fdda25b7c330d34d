"""The experiments of the paper, as functions the notebooks and the CLI call."""

from __future__ import annotations

from pathlib import Path

from .collection import Dataset, collect, sim_body_states
from .config import COLLECTION_METHODS, Params
from .io import write_json
from .metrics import collect_metrics


def run_collection(params: Params, method: str, out_path: str | Path, progress: bool = True) -> Dataset:
    """E1 for one method: collect the 9 simulated body states and save them to ``out_path``."""
    if method not in COLLECTION_METHODS:
        raise ValueError(f"unknown collection method {method!r}; choose from {COLLECTION_METHODS}")
    dataset = collect(method, sim_body_states(params), params, COLLECTION_METHODS.index(method), progress=progress)
    dataset.save(out_path)
    return dataset


def summarise_collection(params: Params, data_dir: str | Path, figure_path: str | Path, metrics_path: str | Path):
    """E1 summary: figures/sim_collect.png and metrics/collect.json from the collected data."""
    from .plotting import plot_collection, save_figure

    data_dir = Path(data_dir)
    datasets = {m: Dataset.load(data_dir / f"{m}.npz") for m in params.collect.methods}
    metrics = {m: collect_metrics(ds) for m, ds in datasets.items()}
    fig = plot_collection(datasets, params.robot.control_period_s)
    save_figure(fig, figure_path)
    write_json(metrics_path, metrics)
    return metrics, datasets
