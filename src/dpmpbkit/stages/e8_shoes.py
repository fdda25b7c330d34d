"""E8, the paper's real-robot experiment emulated: the PB map of the shoe x posture states,
online adaptation from the start state's p at the test states, and the pushes (None vs
Proposed)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis.metrics import push_metrics
from ..config import CollectParams, ControlParams, OnlineParams, PushParams, RobotParams, ShoeExperimentParams, ShoeParams
from ..control import HoldController, dpmpb_controller_factory
from ..io import write_json
from ..loops import PushRecord, adapt_online, push_test
from ..model import OnlinePBAdapter, TrainedModel
from ..names import shoe_state_key
from ..robot import ROBOT_NAME, TENSION, humanoid_kind, shoe_body_state, shoe_state_name
from ..seeding import stream_seed


@dataclass
class ShoeResult:
    metrics: dict  # silhouettes, online end points, push metrics
    pb: np.ndarray  # the trained PBs (K, N_p)
    names: list[str]  # "<shoe>/<posture>" of each PB
    paths: dict[str, np.ndarray]  # test state -> p after every update
    records: dict[str, tuple[str, PushRecord]]  # "<state key>_<run>" -> (description, raw trajectories)
    seed: int
    control_period_s: float


def run(seed: int, robot: RobotParams, shoes: dict[str, ShoeParams], collect: CollectParams, online: OnlineParams,
        control: ControlParams, push: PushParams, shoe_experiment: ShoeExperimentParams, model_path: str | Path,
        progress: bool = True) -> ShoeResult:
    import torch
    from sklearn.metrics import silhouette_score
    from tqdm import tqdm  # text bars (CLI); notebooks pass progress=False

    torch.set_num_threads(1)
    e = shoe_experiment
    trained = TrainedModel.load(model_path, ROBOT_NAME, robot.control_period_s)
    model, pb = trained.model, trained.pb
    names = [shoe_state_name(e, b) for b in trained.body_states]
    shoe_of = [n.split("/")[0] for n in names]
    soles = [s.split("-")[0] for s in shoe_of]  # Hard / Soft
    metrics = {
        "silhouette_by_shoe": float(silhouette_score(pb, shoe_of)) if len(set(shoe_of)) > 1 else float("nan"),
        "silhouette_by_sole": float(silhouette_score(pb, soles)) if len(set(soles)) > 1 else float("nan"),
    }
    p_start = pb[names.index(e.online_start)]
    paths, online_rows = {}, {}
    for i, test in enumerate(tqdm(e.online_tests, desc="online (E8)", disable=not progress)):
        body = shoe_body_state(e, shoes, test)
        adapter = OnlinePBAdapter(model, p_start, online)
        path, _, falls = adapt_online(adapter, body, stream_seed(seed, "shoes_online", i), online.control_steps,
                                      humanoid_kind(robot, shoes), collect)
        paths[test] = path[online.n_thre:]
        dist = np.linalg.norm(pb - path[-1], axis=1)
        row = {"nearest_trained_state": names[int(np.argmin(dist))], "dist_to_nearest_trained_pb": float(dist.min()),
               "falls": falls,
               "dist_to_shoe": {s: float(dist[[k for k, n in enumerate(shoe_of) if n == s]].min())
                                for s in e.train_shoes}}
        if test in names:
            j = names.index(test)
            row["dist_to_matching_trained_pb"] = float(dist[j])
            row["start_dist_to_matching_trained_pb"] = float(np.linalg.norm(pb[j] - p_start))
        row["nearest_shoe"] = min(row["dist_to_shoe"], key=row["dist_to_shoe"].get)
        online_rows[shoe_state_key(test)] = row
    metrics["online"] = online_rows
    records, push_rows = {}, {}
    for i, (state, force, c_f, c_l, c_u) in enumerate(e.pushes):
        body = shoe_body_state(e, shoes, state)
        weights = dataclasses.replace(control, c_f=c_f, c_l=c_l, c_u=c_u)
        trial_seed = stream_seed(seed, "shoes_push", i)
        runs = {"none": (r"None ($\theta^{ref}$ held at 0)", HoldController),
                "proposed": (f"Proposed, trained p; $C_f$ = {c_f:g}, $C_l$ = {c_l:g}, $C_u$ = {c_u:g}",
                             dpmpb_controller_factory(model, pb[names.index(state)], weights))}
        key = shoe_state_key(state)
        push_rows[key] = {"force_n": force}
        for run_name, (desc, factory) in runs.items():
            rec = push_test(humanoid_kind(robot, shoes), push, body, factory, force, push.trials, push.steps, trial_seed)
            push_rows[key][run_name] = push_metrics(rec, TENSION)
            records[f"{key}_{run_name}"] = (f"emulated {state}, {force:g} N push\n{desc}", rec)
    metrics["pushes"] = push_rows
    return ShoeResult(metrics, pb, names, paths, records, seed, robot.control_period_s)


def figures(result: ShoeResult) -> dict:
    from ..analysis.plotting import plot_push_comparison, plot_shoe_pb_map

    flat = {f"{state}_{r}": row[r] for state, row in result.metrics["pushes"].items() for r in ("none", "proposed")}
    return {"act_pb": plot_shoe_pb_map(result.pb, result.names, result.paths, seed=result.seed),
            "act_control": plot_push_comparison(result.records, flat, result.control_period_s)}


def save(result: ShoeResult, record_dir: str | Path, figure_pb: str | Path, figure_control: str | Path,
         metrics_path: str | Path) -> None:
    from ..analysis.plotting import save_figure

    for name, (_, rec) in result.records.items():
        rec.save(Path(record_dir) / f"{name}.npz")
    write_json(metrics_path, result.metrics)
    figs = figures(result)
    save_figure(figs["act_pb"], figure_pb)
    save_figure(figs["act_control"], figure_control)
