"""E9 (ours): balance control at body states between and beyond the trained ones.

At every (spine, offset) of a grid, the push of ``push.*`` with: None, the tuned PD of E5,
and for each training design (``generalisation.designs``: the paper's 3 x 3 grid, our
drawn states; the validity gate on or off, holding theta_ref = 0 or handing over to the
tuned PD where it holds) DPMPB with p found online in that state (from p = 0, then the push;
ours with a Gaussian prior on p, ``online_pb_prior``) and DPMPB with the trained p of the
nearest trained state. Every controller at a state meets the same seeded trials; the
validity gate's pulse criterion compares with the model's response at its trained states
(:func:`pulse_reference`). A design with ``members`` uses an ensemble of models (ours):
each member's p adapted online on the same samples, the controller on their mean loss,
the gate on their mean prediction. Also per state: the
model's 1-step z_x error while standing (its bias says whether the model knows this body)
and the spread of online p over repeats from different seeds.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import controllers
from ..analysis.metrics import clearly_below, mean_and_se, push_metrics
from ..config import CollectParams, ControlParams, GeneralisationParams, OnlineParams, PushParams
from ..io import write_json
from ..loops import push_test
from ..parallel import ordered_map
from ..robot import TENSION, BodyState, PlantKind, nearest_state_index
from ..seeding import stream_seed

@dataclass
class GeneralisationResult:
    states: list[dict]  # one per grid state: runs, standing errors, online p
    summary: dict  # per controller: mean and worst ratio to None, falls, states better / worse
    trained_states: dict[str, list[list[float]]]  # design -> its training body states (spine, offset)
    grid: tuple[tuple[float, ...], tuple[float, ...]]  # (spine values, offset values)
    pulse_reference_m: dict[str, list[float]]  # training run (an ensemble's first) -> the gate's reference
    pulse_reference_left_out: dict[str, list[str]]  # that run -> trained states left out of it (the robot fell standing)
    design_runs: dict[str, list[str]]  # design -> the training runs of its models (several: an ensemble)
    axis_labels: tuple[str, str]  # the robot's names of the grid's axes (spine pitch / torso lean, offset)


def standing_z_error(models, pbs, plant: PlantKind, body: BodyState, steps: int, seed: int) -> dict:
    """The 1-step z_x prediction error (m) of ``models`` (one, or an ensemble: their mean
    prediction), ``pbs[k]`` for ``models[k]``, while the robot stands at theta_ref = 0 in
    ``body``, teacher-forced along the real trajectory; the first 3 steps (LSTM warm-up) left out."""
    humanoid = plant(body, seed)
    s = [humanoid.reset()]
    for _ in range(steps):
        s.append(humanoid.step(0.0))
    s = np.array(s)
    errors = []
    for model, pb in zip(models, pbs):
        mean, std = model.s_mean.double().numpy(), model.s_std.double().numpy()
        u_n = np.full(steps, (0.0 - float(model.u_mean[0])) / float(model.u_std[0]))
        engine = model.rollout_engine()
        preds, _ = engine.sequence((s[:-1] - mean) / std, u_n, np.asarray(pb, dtype=np.float64),
                                   engine.initial_hidden())
        errors.append((np.asarray(preds[:, 0], dtype=np.float64) * std[0] + mean[0] - s[1:, 0])[3:])
    err = np.mean(errors, axis=0)
    return {"bias_m": float(err.mean()), "rms_m": float(np.sqrt(np.mean(err ** 2)))}


@dataclass(frozen=True)
class _StudyParams:
    """The sections of params.yaml a design is built from (``controllers.load`` reads these)."""

    seed: int
    collect: CollectParams
    online: OnlineParams
    control: ControlParams
    push: PushParams
    generalisation: GeneralisationParams


def online_spread(ends, members: int) -> float:
    """The largest distance between end points of online p from different seeds (PB units);
    for an ensemble, per member (each has its own p space), averaged over the members."""
    ends = np.asarray(ends).reshape(len(ends), members, -1)
    return float(np.mean([max(np.linalg.norm(a - b) for a in ends[:, k] for b in ends[:, k])
                          for k in range(members)]))


def _state_job(c: dict, job: tuple[int, float, float]) -> dict:
    """Everything E9 measures at one body state; ``c``: what every state's job reads (:func:`run`)."""
    import torch

    torch.set_num_threads(1)
    index, spine, offset = job
    plant, collect, push, g = (c[k] for k in ("plant", "collect", "push", "g"))
    body = BodyState(spine, offset, 0.0, collect.shoe)
    trial_seed = stream_seed(c["seed"], "generalisation_push", index)

    def pushed(factory):
        return push_metrics(push_test(plant, push, body, factory, push.force_n, g.trials, push.steps,
                                      trial_seed), TENSION)

    baselines = c["baselines"]
    row = {"spine_deg": spine, "offset_deg": offset, "runs": {name: pushed(d.factory()) for name, d in baselines.items()},
           "standing_z_error": {}, "online_pb": {}, "online_spread": {}, "online_falls": {}, "trained": {}}
    online: dict[tuple, tuple] = {}  # per model(s) (end points, falls): the designs sharing them share online p
    standing: dict[tuple, dict] = {}  # per (model(s), kind of p): and their standing error
    for name, design in c["designs"].items():
        trained, runs, models = design.trained, design.runs, [t.model for t in design.trained]
        if runs not in online:
            online[runs] = design.adapt(body, [stream_seed(c["seed"], "generalisation_online", index, r)
                                               for r in range(g.online_repeats)])
        ends, falls = online[runs]
        row["online_pb"][name] = ends.tolist()  # an ensemble's: the members' p one after the other
        row["online_falls"][name] = int(falls)
        row["online_spread"][name] = online_spread(ends, len(trained))
        grid = trained[0].grid
        near = nearest_state_index(grid, (spine, offset))
        row["trained"][name] = bool(np.allclose(grid[near], (spine, offset)))
        for kind, pbs in (("online", ends[0].reshape(len(trained), -1)), ("nearest", design.nearest_pb(body))):
            gates: list = []
            m = pushed(design.factory(pbs, gates))
            if design.pulse is not None:
                m["gate_held_steps"] = int(sum(x.held_steps for x in gates))
                m["gate_clipped_steps"] = int(sum(x.clipped_steps for x in gates))
                m["gate_pulse_correlation"] = float(np.mean([c for x in gates for c in x.pulse_correlations]))
            row["runs"][f"{name}_{kind}"] = m
            if (runs, kind) not in standing:
                standing[runs, kind] = standing_z_error(models, pbs, plant, body, g.standing_steps, trial_seed)
            row["standing_z_error"][f"{name}_{kind}"] = standing[runs, kind]
    none = row["runs"]["none"]
    for m in row["runs"].values():
        m["ratio_to_none"] = m["E_z"] / none["E_z"]
    return row


def summarise(states: list[dict]) -> dict:
    """Per controller: mean and worst E_z / E_z(None), falls, and the states where it is
    clearly (> 2 SE) better or worse than None, and better than the tuned PD; with the
    validity gate, also the states where the gate never held (the model acted in every
    trial) and the mean ratio there."""
    summary = {}
    for name in states[0]["runs"]:
        ratios = [s["runs"][name]["ratio_to_none"] for s in states]
        summary[name] = {
            "mean_ratio": float(np.mean(ratios)), "worst_ratio": float(np.max(ratios)),
            "falls": int(sum(s["runs"][name]["falls"] for s in states)),
            "diverged": int(sum(s["runs"][name]["diverged"] for s in states)),
            "states_better_than_none": int(sum(clearly_below(s["runs"][name], s["runs"]["none"]) for s in states)),
            "states_worse_than_none": int(sum(clearly_below(s["runs"]["none"], s["runs"][name]) for s in states)),
            "states_better_than_pd": int(sum(clearly_below(s["runs"][name], s["runs"]["pd_tuned"]) for s in states)),
            "states": len(states),
        }
        gap = [s["runs"][name]["ratio_to_none"] - s["runs"]["pd_tuned"]["ratio_to_none"] for s in states]
        summary[name]["mean_ratio_minus_pd"] = float(np.mean(gap))  # < 0: better than the tuned PD on average
        summary[name]["mean_ratio_minus_pd_se"] = mean_and_se(gap)[1] if len(gap) > 1 else None
        if "gate_held_steps" in states[0]["runs"][name]:  # gated: where the model itself acted in every trial
            acted = [s["runs"][name]["ratio_to_none"] for s in states if s["runs"][name]["gate_held_steps"] == 0]
            summary[name]["states_model_acted"] = len(acted)
            summary[name]["mean_ratio_model_acted"] = float(np.mean(acted)) if acted else None
    for design in states[0]["online_spread"]:
        spreads = [s["online_spread"][design] for s in states]
        summary[f"{design}_online"]["online_spread_max"] = float(np.max(spreads))
        summary[f"{design}_online"]["online_spread_mean"] = float(np.mean(spreads))
        summary[f"{design}_online"]["online_adaptation_falls"] = int(sum(s["online_falls"][design] for s in states))
        for kind in ("online", "nearest"):
            bias = [abs(s["standing_z_error"][f"{design}_{kind}"]["bias_m"]) for s in states]
            summary[f"{design}_{kind}"]["standing_z_bias_max_m"] = float(np.max(bias))
            summary[f"{design}_{kind}"]["standing_z_bias_rms_m"] = float(np.sqrt(np.mean(np.square(bias))))
    return summary


def run(seed: int, plant: PlantKind, collect: CollectParams, online: OnlineParams,
        control: ControlParams, push: PushParams, generalisation: GeneralisationParams, model_dir: str | Path,
        control_setup_path: str | Path, progress: bool = True) -> GeneralisationResult:
    """E9 on ``plant`` over the grid of ``generalisation``, with the tuned PD of E5 (metrics/control_setup.json)."""
    from tqdm import tqdm  # text bars (CLI); notebooks pass progress=False

    g = generalisation
    params = _StudyParams(seed, collect, online, control, push, generalisation)
    models: dict = {}  # every model loaded once, the gate's references computed once per model set
    references: dict = {}
    designs = {name: controllers.load(name, params, model_dir, control_setup_path, models, references, plant)
               for name in g.designs}
    baselines = {name: controllers.load(name, params, model_dir, control_setup_path, plant=plant)
                 for name in controllers.BASELINES}
    context = dict(seed=seed, plant=plant, collect=collect, online=online, control=control, push=push,
                   g=g, designs=designs, baselines=baselines)
    jobs = [(i, sp, off) for i, (sp, off) in enumerate((sp, off) for sp in g.spine_pitch_deg
                                                       for off in g.ankle_offset_deg)]
    bar = tqdm(total=len(jobs), desc="E9 body states", disable=not progress)
    states = ordered_map(_state_job, context, jobs, g.executor, g.workers, lambda done: bar.update(1))
    bar.close()
    trained_states = {name: d.trained[0].grid.tolist() for name, d in designs.items()}
    return GeneralisationResult(states, summarise(states), trained_states,
                                (tuple(g.spine_pitch_deg), tuple(g.ankle_offset_deg)),
                                {runs[0]: ref.response.tolist() for runs, ref in references.items()},
                                {runs[0]: list(ref.left_out) for runs, ref in references.items()},
                                {name: list(d.runs) for name, d in g.designs.items()}, plant.axis_labels)


def row_labels(result: GeneralisationResult) -> dict[str, str]:
    """Every controller of the summary, in words."""
    from ..analysis.plotting_generalisation import CONTROLLER_LABELS

    labels = {"none": "None (theta_ref held at 0)"}
    for run in result.summary:
        if run in CONTROLLER_LABELS:
            labels[run] = CONTROLLER_LABELS[run]
        elif run != "none":
            design, _, kind = run.rpartition("_")
            labels[run] = f"{design} design: {CONTROLLER_LABELS.get(kind, kind)}"
    return labels


def figures(result: GeneralisationResult) -> dict:
    from ..analysis.plotting_generalisation import plot_generalisation, plot_standing_bias

    return {"sim_generalisation": plot_generalisation(result, "online"),
            "sim_generalisation_nearest": plot_generalisation(result, "nearest"),
            "sim_generalisation_bias": plot_standing_bias(result)}


def save(result: GeneralisationResult, metrics_path: str | Path, states_path: str | Path, figure_path: str | Path,
         nearest_figure_path: str | Path, bias_figure_path: str | Path) -> None:
    """The summary (metrics_path), every state's runs, standing errors and online p
    (states_path), and the three figures (online p, nearest trained p, standing bias)."""
    from ..analysis.plotting import save_figure

    write_json(metrics_path, {"summary": result.summary})
    write_json(states_path, {"states": result.states, "trained_states": result.trained_states,
                             "pulse_reference_m": result.pulse_reference_m,
                             "pulse_reference_left_out": result.pulse_reference_left_out,
                             "design_runs": result.design_runs,
                             "grid": {"spine_pitch_deg": list(result.grid[0]),
                                      "ankle_offset_deg": list(result.grid[1])}})
    figs = figures(result)
    save_figure(figs["sim_generalisation"], figure_path)
    save_figure(figs["sim_generalisation_nearest"], nearest_figure_path)
    save_figure(figs["sim_generalisation_bias"], bias_figure_path)
