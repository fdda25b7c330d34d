"""E5-E7: push tests at (0, 0) with every controller on the same seeded trials.

E5: the three DPMPB models (each with its trained p of the push state) against None,
the paper's PD gains and a PD tuned by grid search on trials of its own seed. E6: the
Proposed model with the wrong p that online adaptation reaches in other body states.
E7: the Proposed model under the loss weightings of ``push.cost_variants``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis.metrics import push_metrics
from ..config import CollectParams, ControlParams, OnlineParams, PushParams
from ..control import HoldController, PDController, dpmpb_controller_factory
from ..io import write_json
from ..loops import PushRecord, adapt_online, push_test, tune_pd
from ..model import OnlinePBAdapter, TrainedModel
from ..names import cost_variant_run, push_run_groups, wrong_pb_run
from ..robot import TENSION, BodyState, PlantKind
from ..seeding import stream_seed


@dataclass
class PushResult:
    records: dict[str, tuple[str, PushRecord]]  # run -> (description, raw trajectories)
    metrics: dict[str, dict]  # run -> E_z, E_f, falls (push_metrics)
    derived: dict  # the tuned PD's gains and search table, the wrong PBs of E6
    groups: dict[str, list[str]]  # E5 / E6 / E7 -> runs
    control_period_s: float


def controllers(seed: int, plant: PlantKind, collect: CollectParams,
                online: OnlineParams, control: ControlParams, push: PushParams, model_dir: str | Path,
                progress: bool = True) -> tuple[BodyState, dict, dict]:
    """Every controller of E5-E7 as run -> (description, controller factory); also the body
    pushed and what was derived on the way (tuned PD gains, the wrong PBs of E6)."""
    period = plant.control_period_s
    body = BodyState(push.body_state_deg[0], push.body_state_deg[1], 0.0, collect.shoe)
    runs = {"none": (r"None ($\theta^{ref}$ held at 0)", HoldController)}
    for name, (kp, kd) in (("pd1", push.pd1), ("pd2", push.pd2)):
        runs[name] = (f"{name.upper()}: $K_P$ = {kp:g} rad/m, $K_D$ = {kd:g} rad s/m",
                      lambda kp=kp, kd=kd: PDController(kp, kd, period))
    tuned = tune_pd(plant, push, body, stream_seed(seed, "pd_tuning"), progress=progress)
    runs["pd_tuned"] = (f"tuned PD (ours): $K_P$ = {tuned['kp']:g} rad/m, $K_D$ = {tuned['kd']:g} rad s/m",
                        lambda: PDController(tuned["kp"], tuned["kd"], period))
    derived = {"robot": plant.name, "pd_tuned": tuned, "wrong_pb": {}}  # the robot: the gains are this plant's
    trained = {m: TrainedModel.load(Path(model_dir) / f"{m}.pt", plant.name, period)
               for m in {*collect.methods, "proposed"}}
    for method in collect.methods:
        t = trained[method]
        runs[method] = (f"{method.capitalize()} model, trained p of ({push.body_state_deg[0]:g}°, "
                        f"{push.body_state_deg[1]:g}°)",
                        dpmpb_controller_factory(t.model, t.pb_of(body), control))
    proposed = trained["proposed"]
    for i, (spine, offset) in enumerate(push.wrong_pb_states_deg):
        wrong_body = BodyState(spine, offset, 0.0, collect.shoe)
        adapter = OnlinePBAdapter(proposed.model, np.zeros(proposed.pb.shape[1]), online)
        path, _, _ = adapt_online(adapter, wrong_body, stream_seed(seed, "wrong_pb", i), online.control_steps, plant,
                                  collect)
        name = wrong_pb_run(spine, offset)
        derived["wrong_pb"][name] = path[-1].tolist()
        runs[name] = (f"Proposed model, wrong p: online p of ({spine:g}°, {offset:g}°)",
                      dpmpb_controller_factory(proposed.model, path[-1], control))
    p0 = proposed.pb_of(body)
    for c_f, c_u in push.cost_variants:
        variant = dataclasses.replace(control, c_f=c_f, c_u=c_u)
        runs[cost_variant_run(c_f, c_u)] = (f"Proposed, loss weights $C_f$ = {c_f:g}, $C_l$ = {variant.c_l:g}, "
                                            f"$C_u$ = {c_u:g}",
                                            dpmpb_controller_factory(proposed.model, p0, variant))
    return body, runs, derived


def run(seed: int, plant: PlantKind, collect: CollectParams, online: OnlineParams,
        control: ControlParams, push: PushParams, model_dir: str | Path, progress: bool = True) -> PushResult:
    """Every controller of E5-E7 on the same seeded push trials of ``plant``."""
    import torch
    from tqdm import tqdm  # text bars (CLI); notebooks pass progress=False

    torch.set_num_threads(1)
    body, runs, derived = controllers(seed, plant, collect, online, control, push, model_dir, progress)
    records, metrics = {}, {}
    trial_seed = stream_seed(seed, "push_trials")  # the same trials for every controller
    for name, (desc, factory) in tqdm(runs.items(), desc="push tests", disable=not progress):
        rec = push_test(plant, push, body, factory, push.force_n, push.trials, push.steps, trial_seed)
        records[name] = (desc, rec)
        metrics[name] = push_metrics(rec, TENSION)
    return PushResult(records, metrics, derived, push_run_groups(collect.methods, push), plant.control_period_s)


FIGURES = {"E5": "sim_control1", "E6": "sim_control2", "E7": "sim_control3"}


def row_labels(result: PushResult) -> dict[str, str]:
    """Every run once, in the order of E5, E6, E7, in words (a run that two experiments share
    is the row of the first, naming both)."""
    labels: dict[str, str] = {}
    for key, names in result.groups.items():
        for name in names:
            if name in labels:
                continue
            desc = result.records[name][0].replace("$", "")
            same = next((k for k in labels if result.metrics[k] == result.metrics[name]), None)
            if same is not None:  # e.g. E7's (C_f, C_u) = (0, 3): the Proposed run of E5 again
                labels[same] += f" (= {key}: {desc})"
                continue
            labels[name] = f"{key}: {desc}"
    return labels


def figures(result: PushResult) -> dict:
    from ..analysis.plotting import plot_push_comparison

    return {FIGURES[key]: plot_push_comparison({n: result.records[n] for n in names}, result.metrics,
                                               result.control_period_s, show_tension=(key == "E7"),
                                               show_command=(key == "E7"))
            for key, names in result.groups.items()}


def save(result: PushResult, record_dir: str | Path, figure_paths: dict, metrics_path: str | Path,
         derived_path: str | Path) -> None:
    """Raw records (record_dir/<run>.npz), metrics, the derived setup and the three figures
    (``figure_paths``: sim_control1/2/3 -> path)."""
    from ..analysis.plotting import save_figure

    for name, (_, rec) in result.records.items():
        rec.save(Path(record_dir) / f"{name}.npz")
    write_json(metrics_path, result.metrics)
    write_json(derived_path, result.derived)
    for name, fig in figures(result).items():
        save_figure(fig, figure_paths[name])
