"""E10 (ours): the Proposed model at a faster control rate: Proposed collection in E1's 9
body states at period ``control_rate.periods_s[index]`` (60 s per state, the collection
constants rescaled by :func:`dpmpbkit.config.rate_setting`) and a Proposed DPMPB (the
paper's 1-step loss) trained on it with windows of the same seconds. The base rate
(index 0) is E1/E2's own data and model.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from ..config import (COLLECTION_METHODS, CollectParams, ControlRateParams, ModelParams, PushParams, RateSetting,
                      RobotParams, ShoeParams, TrainParams, rate_setting)
from ..io import write_csv
from ..loops import collect
from ..model import TrainedModel, evaluate, train_dpmpb
from ..names import rate_model_run
from ..robot import humanoid_kind, sim_body_states
from ..seeding import rate_collection_key, stream_seed


@dataclass
class RateModelResult:
    trained: TrainedModel
    collect_falls: int
    curve: list[dict]
    train_seconds: float
    setting: RateSetting


def run(index: int, candidate: int, seed: int, robot: RobotParams, shoes: dict[str, ShoeParams],
        collect_params: CollectParams, model: ModelParams, train: TrainParams, push: PushParams,
        rate: ControlRateParams, progress: bool = True) -> RateModelResult:
    """Collect with the Proposed policy in E1's 9 body states at period ``rate.periods_s[index]``
    and train candidate ``candidate`` of its Proposed models (the paper's 1-step loss) on it: the
    same data for every candidate, a training seed of its own."""
    import torch

    if not 0 < index < len(rate.periods_s):
        raise ValueError(f"rate index {index}: the base rate (0) reuses E1/E2; choose 1 .. {len(rate.periods_s) - 1}")
    if not rate.own_model(index):
        raise ValueError(f"rate index {index}: control_rate.train_epochs is null there (no model of its own)")
    if candidate < 0:  # one beyond control_rate.model_candidates is trained but not read (E10 reads the first ones)
        raise ValueError(f"candidate {candidate}: must be >= 0")
    setting = rate_setting(index, robot, collect_params, train, push, rate)
    method = COLLECTION_METHODS.index("proposed")
    data = collect("proposed", sim_body_states(setting.collect), humanoid_kind(setting.robot, shoes), setting.collect, seed,
                   rate_collection_key(method, index), progress=progress)
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    train_seed = stream_seed(seed, "rate_train", index, *([candidate] if candidate else []))  # candidate 0: the first model's
    result = train_dpmpb(data, model, setting.train, seed=train_seed, progress=progress)
    seconds = time.perf_counter() - t0
    held = data.split(setting.train.holdout_fraction, setting.train.holdout_block)
    evaluation = evaluate(result.model, result.pb, data, held, setting.train.rollout_steps_eval)
    trained = TrainedModel.from_training(result.model, rate_model_run(setting.period_s, candidate), "proposed", True, result.pb,
                                         data, seed, setting.train, evaluation)
    return RateModelResult(trained, int(data.falls.sum()), result.curve, seconds, setting)


def save(result: RateModelResult, model_path: str | Path, curve_path: str | Path) -> None:
    result.trained.save(model_path)
    write_csv(curve_path, result.curve)


def figures(result: RateModelResult) -> dict:
    from ..analysis.plotting import plot_training_curve

    return {"curve": plot_training_curve(result.curve, result.trained.run)}
