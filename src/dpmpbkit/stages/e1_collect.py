"""E1 (and E8's collection): drive the robot through a set of body states with one
collection policy of the paper (section II-B) and save the samples."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..analysis.metrics import collect_metrics
from ..config import COLLECTION_METHODS, CollectParams, DrawnStatesParams, ShoeExperimentParams
from ..data import Dataset
from ..loops import collect
from ..loops.collection import standing_drawn_states
from ..robot import PlantKind, drawn_body_states, shoe_body_state, shoe_state_names, sim_body_states
from ..seeding import collection_key, stream

# sim: the 9 body states of E1; shoes: the 12 shoe x posture states of E8; drawn: ours (E9),
# body states drawn continuously (drawn_states of params.yaml)
EXPERIMENTS = ("sim", "shoes", "drawn")


@dataclass
class CollectResult:
    method: str
    dataset: Dataset
    metrics: dict  # falls, steps kept, character of the commands (collect_metrics); drawn: the states redrawn
    control_period_s: float


def run(method: str, experiment: str, seed: int, plant: PlantKind,
        collect_params: CollectParams, shoe_experiment: ShoeExperimentParams, drawn: DrawnStatesParams,
        progress: bool = True) -> CollectResult:
    """Collect with ``method`` on ``plant`` in the body states of ``experiment`` ("sim", "shoes" or "drawn")."""
    if method not in COLLECTION_METHODS:
        raise ValueError(f"unknown collection method {method!r}; choose from {COLLECTION_METHODS}")
    if experiment not in EXPERIMENTS:
        raise ValueError(f"unknown collection experiment {experiment!r}; choose from {EXPERIMENTS}")
    if experiment == "sim":
        states = sim_body_states(collect_params)
    elif experiment == "shoes":
        states = [shoe_body_state(shoe_experiment, shoe_experiment.train_shoes, n)
                  for n in shoe_state_names(shoe_experiment)]
    else:
        states = drawn_body_states(drawn, collect_params.shoe, stream(seed, "drawn_states"))
    for body in states:
        plant.check_body_state(body)
    redraws = None
    if experiment == "drawn":  # a drawn state that cannot stand is redrawn in its strata (and recorded)
        states, redraws = standing_drawn_states(states, drawn, plant, seed)
    key = collection_key(COLLECTION_METHODS.index(method), experiment)
    dataset = collect(method, states, plant, collect_params, seed, key, progress=progress)
    metrics = collect_metrics(dataset)
    if redraws is not None:
        metrics = {**metrics, "redrawn_states": redraws,
                   "body_states_deg": [[b.spine_pitch_deg, b.ankle_offset_deg] for b in states]}
    return CollectResult(method, dataset, metrics, plant.control_period_s)


def figures(result: CollectResult) -> dict:
    from ..analysis.plotting import plot_collection

    return {"collection": plot_collection({result.method: result.dataset}, result.control_period_s)}


def save(result: CollectResult, out_path: str | Path, metrics_path: str | Path | None = None) -> None:
    """The data file, and with ``metrics_path`` the collection's metrics (drawn: the states redrawn)."""
    from ..io import write_json

    result.dataset.save(out_path)
    if metrics_path:
        write_json(metrics_path, result.metrics)
