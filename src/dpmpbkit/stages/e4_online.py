"""E4: online adaptation of p from 0 at the test states, for every collection method's
model (paper section II-D), and the PB maps with the paths of p (Fig. "sim-pb")."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis.pb_space import AffineStateReadout, grid_disparity
from ..config import CollectParams, OnlineParams
from ..io import write_json, write_npz
from ..loops import adapt_online
from ..model import OnlinePBAdapter, TrainedModel
from ..names import state_key
from ..robot import BodyState, PlantKind
from ..seeding import stream_seed


@dataclass
class OnlineResult:
    metrics: dict  # method -> state key -> read-off error, distances to the trained PBs, losses, falls
    maps: dict  # method -> (pb, grid)
    trajectories: dict  # method -> [(label, p after every update)]
    paths: dict  # "<method>/<state key>" -> p after every control step
    seed: int
    spine_words: tuple[str, str]  # the plant's (robot/plant.py)


def run(seed: int, plant: PlantKind, collect: CollectParams, online: OnlineParams, model_dir: str | Path,
        progress: bool = True) -> OnlineResult:
    """Adapt p online on ``plant`` at every state of ``online.test_states_deg`` with every method's model."""
    from tqdm import tqdm  # text bars (CLI); notebooks pass progress=False

    tests = [tuple(t) for t in online.test_states_deg]
    metrics, maps, trajectories, paths = {}, {}, {}, {}
    loaded = {}
    for method, (spine, offset) in tqdm([(m, t) for m in collect.methods for t in tests], desc="online",
                                        disable=not progress):
        if method not in loaded:
            loaded[method] = TrainedModel.load(Path(model_dir) / f"{method}.pt", plant.name, plant.control_period_s)
        trained = loaded[method]
        pb, grid = trained.pb, trained.grid
        maps[method] = (pb, grid)
        body = BodyState(spine, offset, 0.0, collect.shoe)
        key = state_key(spine, offset)
        stream = stream_seed(seed, "online", collect.methods.index(method), tests.index((spine, offset)))
        adapter = OnlinePBAdapter(trained.model, np.zeros(pb.shape[1]), online)
        path, losses, falls = adapt_online(adapter, body, stream, online.control_steps, plant, collect)
        read = AffineStateReadout(pb, grid)(path[-1])[0]
        dist = np.linalg.norm(pb - path[-1], axis=1)
        nearest = int(np.argmin(dist))
        matching = int(np.argmin(np.linalg.norm(grid - np.array([spine, offset]), axis=1)))
        metrics.setdefault(method, {})[key] = {
            "state_error_deg": float(np.linalg.norm(read - np.array([spine, offset]))),
            "read_state_deg": [float(read[0]), float(read[1])],
            "dist_to_nearest_trained_pb": float(dist[nearest]),
            "nearest_trained_state_deg": grid[nearest].tolist(),
            "dist_to_matching_trained_pb": float(dist[matching]),
            "matching_trained_state_deg": grid[matching].tolist(),
            "buffer_loss_first": float(losses[0]) if len(losses) else float("nan"),
            "buffer_loss_last": float(losses[-1]) if len(losses) else float("nan"),
            "falls": falls,
        }
        trajectories.setdefault(method, []).append((f"({spine:g}, {offset:g})", path[online.n_thre:]))
        paths[f"{method}/{key}"] = path
    return OnlineResult(metrics, maps, trajectories, paths, seed, plant.spine_words)


def row_labels(result: OnlineResult) -> dict[str, str]:
    """The rows of the metrics (method / state key) in words."""
    from ..analysis.plotting import METHOD_LABELS

    labels = {}
    for method, states in result.metrics.items():
        for key in states:
            spine, offset = key.split("_")
            labels[f"{method} / {key}"] = f"{METHOD_LABELS.get(method, method)} model at ({spine}°, {offset}°)"
    return labels


def figures(result: OnlineResult) -> dict:
    from ..analysis.plotting import plot_pb_maps

    pb_metrics = {m: {"procrustes_disparity": grid_disparity(pb, grid)} for m, (pb, grid) in result.maps.items()}
    return {"sim_pb": plot_pb_maps(result.maps, pb_metrics, seed=result.seed, trajectories=result.trajectories,
                                   spine_words=result.spine_words)}


def save(result: OnlineResult, figure_path: str | Path, metrics_path: str | Path,
         trajectories_path: str | Path) -> None:
    from ..analysis.plotting import save_figure

    write_json(metrics_path, result.metrics)
    write_npz(trajectories_path, result.paths)
    save_figure(figures(result)["sim_pb"], figure_path)
