"""E2/E3 summary: held-out errors of every E2 model (metrics/train.json), the layout of
each method's trained PBs against the body-state grid (metrics/pb.json) and the PB map."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..analysis.pb_space import AffineStateReadout, grid_disparity
from ..config import TrainRunParams
from ..io import write_json
from ..model import TrainedModel
from ..robot import PlantKind


@dataclass
class PBMapResult:
    train_metrics: dict  # run -> {"mse_1step", "mse_<n>step"}
    pb_metrics: dict  # method -> Procrustes disparity and affine read-off errors
    maps: dict  # method -> (pb (K, N_p), grid (K, 2))
    seed: int
    spine_words: tuple[str, str]  # the plant's (robot/plant.py)


def run(seed: int, plant: PlantKind, methods, train_runs: dict[str, TrainRunParams], rollout_steps_eval: int,
        model_dir: str | Path) -> PBMapResult:
    """Read every E2 model on ``plant`` (the runs of ``train_runs`` trained on a collection method's data)."""
    n = rollout_steps_eval
    train_metrics, pb_metrics, maps = {}, {}, {}
    for run_name in (r for r, spec in train_runs.items() if spec.data in methods):
        trained = TrainedModel.load(Path(model_dir) / f"{run_name}.pt", plant.name, plant.control_period_s)
        ev = trained.evaluation
        train_metrics[run_name] = {"mse_1step": ev["mse_1step"], f"mse_{n}step": ev[f"mse_{n}step"]}
        if run_name in methods:
            pb, grid = trained.pb, trained.grid
            readout = AffineStateReadout(pb, grid)
            pb_metrics[run_name] = {"procrustes_disparity": grid_disparity(pb, grid),
                                    "affine_fit_error_deg": readout.fit_error,
                                    "affine_fit_error_spine_deg": float(readout.fit_error_per_coordinate[0]),
                                    "affine_fit_error_offset_deg": float(readout.fit_error_per_coordinate[1])}
            maps[run_name] = (pb, grid)
    return PBMapResult(train_metrics, pb_metrics, maps, seed, plant.spine_words)


def figures(result: PBMapResult) -> dict:
    from ..analysis.plotting import plot_pb_maps

    return {"sim_pb_map": plot_pb_maps(result.maps, result.pb_metrics, seed=result.seed, spine_words=result.spine_words)}


def save(result: PBMapResult, figure_path: str | Path, pb_metrics_path: str | Path,
         train_metrics_path: str | Path) -> None:
    from ..analysis.plotting import save_figure

    write_json(train_metrics_path, result.train_metrics)
    write_json(pb_metrics_path, result.pb_metrics)
    save_figure(figures(result)["sim_pb_map"], figure_path)
