"""E2 (and E8's model): train one DPMPB, W and one p_k per body state, on one run's data,
and evaluate it on the held-out blocks."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from ..config import ModelParams, TrainParams, TrainRunParams
from ..data import Dataset
from ..io import write_csv
from ..model import TrainedModel, evaluate, train_dpmpb
from ..seeding import stream_seed


@dataclass
class TrainStageResult:
    trained: TrainedModel
    curve: list[dict]  # train and held-out MSE per epoch
    train_seconds: float  # wall time (shown, never written into a result file)


def run(run_name: str, train_runs: dict[str, TrainRunParams], seed: int, model_params: ModelParams,
        train_params: TrainParams, data_path: str | Path, progress: bool = True) -> TrainStageResult:
    """Train the run ``run_name`` of ``train_runs`` on the data at ``data_path``."""
    import torch

    if run_name not in train_runs:
        raise ValueError(f"unknown training run {run_name!r}; choose from {sorted(train_runs)}")
    spec = train_runs[run_name]
    dataset = Dataset.load(data_path)
    torch.set_num_threads(1)  # fastest for this model size, and the same numbers on any machine
    t0 = time.perf_counter()
    result = train_dpmpb(dataset, model_params, train_params,
                         seed=stream_seed(seed, "train", list(train_runs).index(run_name)), learn_pb=spec.learn_pb,
                         open_loop_steps=spec.open_loop_steps, progress=progress)
    train_seconds = time.perf_counter() - t0
    held = dataset.split(train_params.holdout_fraction, train_params.holdout_block)
    evaluation = evaluate(result.model, result.pb, dataset, held, train_params.rollout_steps_eval)
    trained = TrainedModel.from_training(result.model, run_name, spec.method, spec.learn_pb, result.pb, dataset, seed,
                                         train_params, evaluation)
    return TrainStageResult(trained, result.curve, train_seconds)


def figures(result: TrainStageResult) -> dict:
    from ..analysis.plotting import plot_training_curve

    return {"curve": plot_training_curve(result.curve, result.trained.run)}


def save(result: TrainStageResult, model_path: str | Path, curve_path: str | Path) -> None:
    result.trained.save(model_path)
    write_csv(curve_path, result.curve)
