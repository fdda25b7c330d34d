"""E10 (ours): balance control at control rates above the paper's 5 Hz.

The paper's limitation section: the iterative backpropagation limits control to about
15 Hz, 15 Hz was not much different from 5 Hz, and about 100 Hz would respond faster to
a disturbance, while prediction errors accumulate and a long horizon is needed at a high
rate. At every period of ``control_rate.periods_s`` the study keeps its seconds
(:func:`rate_setting`): 60 s of Proposed collection per body state of E1 with the command
changing as fast per second as at the base rate, a Proposed model trained on it (windows
of the same seconds; the base rate reuses E1/E2's data and model), and the push of
``push.*`` at (0, 0) on seeded trials met by every controller of that rate: None, a PD
tuned at that rate (E5's grid search; the base rate reuses E5's) reading z_x through a filter
of ``pd_filter_s`` (one period at 5 and 15 Hz), the same gains read raw where the filter is
longer than a period (``pd_tuned_raw``: the plain PD), DPMPB through the rate's own model (where
``train_epochs`` gives it one) with the trained p of (0, 0) at N_step = 6 and at the long horizon,
and DPMPB through each slower rate's model re-planned every period
(:func:`~dpmpbkit.names.replanned_run`, :class:`~dpmpbkit.control.MultiRateController`).
A rate above the base trains ``model_candidates`` models (other training seeds, the same data):
at every rate each DPMPB run takes the candidate with the fewest falls, then the lowest E_z, on
the tuned PD's own tuning trials there (:func:`~dpmpbkit.loops.choose_candidate`), as the PD's
gains are chosen; the push trials that score them are never seen by either choice.
The servo ramps alike at every rate (:class:`~dpmpbkit.robot.servo.CommandRamp`). E_z is compared as the time
integral of |z_x - z_x offset| (m s); at the base rate the paper's per-step sum is E5's.
The controller's wall time per step at each setting is a benchmark
(``python -m dpmpbkit bench control --rate``), not a result here: results repeat to the byte.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis.metrics import ZMP_BOUND_M, clearly_below, push_metrics, sample_std
from ..config import (CollectParams, ControlParams, ControlRateParams, OnlineParams, PushParams, RateSetting, RobotParams,
                      ShoeParams, TrainParams, rate_online, rate_setting)
from ..control import (HoldController, PDController, dpmpb_controller_factory, multirate_controller_factory,
                       pd_filter_steps)
from ..io import read_json, write_json
from ..loops import choose_candidate, online_end_points, push_test, trial_seeds, tune_pd
from ..model import OnlinePBAdapter, TrainedModel
from ..names import rate_model_run, rate_name, replanned_run
from ..robot import ROBOT_NAME, TENSION, BodyState, humanoid_kind
from ..seeding import stream_seed


MEASURE_PERIOD_S = 0.01  # z_x is measured every 10 ms at every control rate, for E_z as a time integral


def rate_model_file(index: int, period_s: float, candidate: int = 0) -> str:
    """The model file of candidate ``candidate`` of the rate ``periods_s[index]`` (with a model of its
    own): E2's at the base rate (its one candidate)."""
    return f"{'proposed' if index == 0 else rate_model_run(period_s, candidate)}.pt"


def load_candidates(model_dir: str | Path, index: int, period_s: float, rate: ControlRateParams) -> list:
    """The trained candidates of the rate ``periods_s[index]``: E2's one model at the base rate,
    ``rate.model_candidates`` of them above it."""
    n = rate.model_candidates if index else 1
    return [TrainedModel.load(Path(model_dir) / rate_model_file(index, period_s, k), ROBOT_NAME, period_s)
            for k in range(n)]


def replanned_model_steps(model_period_s: float, period_s: float) -> int:
    """A slower model's step in control periods, to the nearest: 15 Hz's 66 ms is 7 at 100 Hz."""
    return int(round(model_period_s / period_s))


class _FineZmp:
    """Records the noise-free z_x every ``every`` physics steps of each trial (the push
    test's ``on_trial_start``), from the first standing step; the robot's physics is the same."""

    def __init__(self, every: int):
        self.every, self.traces = every, []

    def attach(self, humanoid, trial: int) -> None:
        trace: list = []
        self.traces.append(trace)
        humanoid.frame_every_steps = self.every
        humanoid.frame_hook = lambda: trace.append(float(humanoid.zmp_true()[0]))


def integral_zmp_error(traces: list, standing_s: float, after_s: float) -> np.ndarray:
    """Per trial, the time integral (m s) of |z_x - z_x offset| over ``after_s`` seconds after
    the standing steps, from z_x measured every MEASURE_PERIOD_S (offset: its mean while
    standing); after a fall, as E_z does, every sample counts the ZMP bound."""
    n_stand, n_after = int(round(standing_s / MEASURE_PERIOD_S)), int(round(after_s / MEASURE_PERIOD_S))
    out = []
    for trace in traces:
        z = np.asarray(trace, dtype=float)
        err = np.abs(z[n_stand:n_stand + n_after] - z[:n_stand].mean())
        err = np.concatenate([err, np.full(n_after - len(err), ZMP_BOUND_M)])
        out.append(np.where(np.isfinite(err), err, ZMP_BOUND_M).sum() * MEASURE_PERIOD_S)
    return np.array(out)


STEP_RAD = 0.005  # the command step of the step response (theta_ref, from standing at 0)
STEP_SHOWN_S = 1.0


def step_response(setting: RateSetting, shoes: dict[str, ShoeParams], body: BodyState, seed: int) -> np.ndarray:
    """z_x - its standing mean (m), every MEASURE_PERIOD_S for STEP_SHOWN_S after theta_ref steps from 0
    to STEP_RAD at this rate's control period (the servo's ramp as the plant makes it at that period)."""
    humanoid = humanoid_kind(setting.robot, shoes)(body, seed)
    trace: list = []
    humanoid.frame_every_steps = int(round(MEASURE_PERIOD_S / setting.robot.timestep_s))
    humanoid.frame_hook = lambda: trace.append(float(humanoid.zmp_true()[0]))
    humanoid.reset()
    steps = int(round(STEP_SHOWN_S / setting.period_s))
    for _ in range(steps):
        humanoid.step(0.0)
    standing = len(trace)
    for _ in range(steps):
        humanoid.step(STEP_RAD)
    z = np.asarray(trace, dtype=float)
    return z[standing:] - z[standing - int(round(0.2 / MEASURE_PERIOD_S)):standing].mean()


@dataclass
class ControlRateResult:
    rates: dict[str, dict]  # rate name -> period, horizons, tuned gains, per controller metrics
    traces: dict[str, dict[str, np.ndarray]]  # rate name -> controller -> z_x - offset every 10 ms, trial 1
    commands: dict[str, dict[str, np.ndarray]]  # rate name -> PD run -> theta_ref every control period, trial 1
    steps: dict[str, np.ndarray]  # rate name -> z_x after a STEP_RAD command step, every 10 ms (step_response)
    summary: dict


def run(seed: int, robot: RobotParams, shoes: dict[str, ShoeParams], collect_params: CollectParams, train: TrainParams,
        online: OnlineParams, control: ControlParams, push: PushParams, rate: ControlRateParams, model_dir: str | Path,
        control_setup_path: str | Path, progress: bool = True) -> ControlRateResult:
    """E10: every controller at every rate, with the Proposed model of each rate that has one
    (``rate.train_epochs``) from ``model_dir`` (E2's proposed.pt at the base rate,
    :func:`~dpmpbkit.names.rate_model_run` at the others) and, at the base rate, E5's tuned PD
    (``control_setup_path``); and the online adaptation of p at each rate with a model (:func:`online_check`)."""
    import torch
    from tqdm import tqdm  # text bars (CLI); notebooks pass progress=False

    torch.set_num_threads(1)
    body = BodyState(push.body_state_deg[0], push.body_state_deg[1], 0.0, collect_params.shoe)
    rates, traces, commands, steps, slower = {}, {}, {}, {}, {}
    for index in tqdm(range(len(rate.periods_s)), desc="E10 control rates", disable=not progress):
        setting = rate_setting(index, robot, collect_params, train, push, rate)
        name, period = rate_name(setting.period_s), setting.period_s
        n_filter = pd_filter_steps(rate.pd_filter_s, period)
        if index == 0:
            tuned = read_json(control_setup_path)["pd_tuned"]
        else:
            tuned = tune_pd(humanoid_kind(setting.robot, shoes), setting.push, body, stream_seed(seed, "rate_pd_tuning", index),
                            progress=False, filter_steps=n_filter)
        controllers = {"none": HoldController,
                       "pd_tuned": lambda n=n_filter: PDController(tuned["kp"], tuned["kd"], period, filter_steps=n)}
        if n_filter > 1:  # the same gains on z_x read raw: the plain PD of one period's difference
            controllers["pd_tuned_raw"] = lambda: PDController(tuned["kp"], tuned["kd"], period)
        horizons, trained, chosen = {}, None, {}
        tuning_seed = stream_seed(seed, "rate_pd_tuning", index)  # the tuned PD's trials: they choose the candidate

        def choose(run_name: str, factories: list, models: list) -> int:
            if len(factories) == 1:
                return 0
            choice = choose_candidate(humanoid_kind(setting.robot, shoes), setting.push, body, factories, tuning_seed)
            chosen[run_name] = {**choice, "models": [m.run for m in models]}
            return choice["chosen"]

        if rate.own_model(index):
            candidates = load_candidates(model_dir, index, period, rate)
            trained = candidates[choose("dpmpb", [dpmpb_controller_factory(m.model, m.pb_of(body), control)
                                                  for m in candidates], candidates)]  # at the paper's N_step
            horizons["dpmpb"] = control.n_step  # the paper's N_step, and the long horizon where it differs
            if setting.long_horizon_steps != control.n_step:
                horizons["dpmpb_long"] = setting.long_horizon_steps
            for run_name, n_step in horizons.items():
                controllers[run_name] = dpmpb_controller_factory(trained.model, trained.pb_of(body),
                                                                 dataclasses.replace(control, n_step=n_step))
        replanned = {}
        for model_period, models in slower.items():
            k, run_name = replanned_model_steps(model_period, period), replanned_run(model_period)
            factories = [multirate_controller_factory(m.model, m.pb_of(body), control, k) for m in models]
            controllers[run_name] = factories[choose(run_name, factories, models)]
            replanned[run_name] = {"n_step": control.n_step, "model_steps": k, "model_step_s": k * period,
                                   "model_period_s": model_period}
        if trained is not None:
            slower[period] = candidates  # re-planned at every faster rate, chosen again there
        trial_seed = stream_seed(seed, "push_trials") if index == 0 else stream_seed(seed, "rate_push", index)
        row = {"period_s": period, "rate_hz": 1.0 / period, "own_model": trained is not None, "horizons": horizons,
               "pd_tuned": {"kp": tuned["kp"], "kd": tuned["kd"], "filter_steps": n_filter}, "runs": {}}
        if replanned:
            row["replanned"] = replanned
        if chosen:  # run -> the candidate it took and every candidate's tuning E_z and falls
            row["candidates"] = chosen
        traces[name], commands[name] = {}, {}
        for run_name, factory in controllers.items():
            fine = _FineZmp(int(round(MEASURE_PERIOD_S / robot.timestep_s)))
            rec = push_test(humanoid_kind(setting.robot, shoes), setting.push, body, factory, push.force_n, setting.push.trials,
                            setting.push.steps, trial_seed, on_trial_start=fine.attach)
            m = push_metrics(rec, TENSION)  # E_z: the paper's sum over control steps
            standing_s, after_s = setting.push.standing_steps * period, setting.push.steps * period
            ez = integral_zmp_error(fine.traces, standing_s, after_s)
            m.update({"E_z_integral_ms": float(ez.mean()), "E_z_integral_ms_std": sample_std(ez)})
            row["runs"][run_name] = m
            first = np.asarray(fine.traces[0], dtype=float)
            n_stand = int(round(standing_s / MEASURE_PERIOD_S))
            traces[name][run_name] = first[n_stand:] - first[:n_stand].mean()
            if run_name.startswith("pd"):
                commands[name][run_name] = rec.u[0]
        steps[name] = step_response(setting, shoes, body, trial_seeds(trial_seed, 0)[0])  # this rate's first trial's robot
        first_s = int(round(0.2 / MEASURE_PERIOD_S))  # the dip the wrong way, within 0.2 s of the step
        row["step_response"] = {"step_rad": STEP_RAD, "dip_m": float(steps[name][:first_s].min()),
                                "dip_s": float((np.argmin(steps[name][:first_s]) + 1) * MEASURE_PERIOD_S),
                                "after_1s_m": float(steps[name][-1]),
                                "servo_ramp_s": setting.robot.command_ramp_s}
        if trained is not None:
            row["online"] = online_check(trained, setting, rate_online(index, online, rate), shoes, body,
                                         seed, index, rate.online_repeats)
        rates[name] = row
    return ControlRateResult(rates, traces, commands, steps, summarise(rates))


def online_check(trained, setting: RateSetting, online: OnlineParams, shoes: dict[str, ShoeParams], body: BodyState,
                 seed: int, index: int, repeats: int) -> dict:
    """Online adaptation at one rate (``online`` from :func:`~dpmpbkit.config.rate_online`),
    ``repeats`` times from p = 0 in ``body`` with the collection's commands at that rate: how
    far the end p lies from the state's trained p, beside the RMS distance of the trained PBs
    from their mean (the scale of the model's PB space)."""
    seeds = [stream_seed(seed, "rate_online", index, r) for r in range(repeats)]
    ends, falls = online_end_points(lambda: OnlinePBAdapter(trained.model, np.zeros(trained.pb.shape[1]), online),
                                    body, seeds, online.control_steps, humanoid_kind(setting.robot, shoes),
                                    setting.collect)
    distances = [float(np.linalg.norm(end - trained.pb_of(body))) for end in ends]
    scale = float(np.sqrt(np.mean(np.sum((trained.pb - trained.pb.mean(axis=0)) ** 2, axis=1))))
    return {"buffer_samples": online.n_max, "buffer_s": online.n_max * setting.period_s, "updates": online.online_steps,
            "pb_distance_mean": float(np.mean(distances)), "pb_distance_max": float(np.max(distances)),
            "trained_pb_scale": scale, "falls": falls}


def best_dpmpb(row: dict) -> str:
    """The DPMPB run of a rate (its own model's horizons, slower models re-planned) with the lowest integral E_z."""
    return min((r for r in row["runs"] if r.startswith("dpmpb")), key=lambda r: row["runs"][r]["E_z_integral_ms"])


def summarise(rates: dict[str, dict]) -> dict:
    """Per rate: the integral E_z of every controller and which DPMPB horizon did better; C11's
    comparison: the best DPMPB at the fastest rate against DPMPB at the base rate."""
    names = list(rates)
    base, fast = rates[names[0]], rates[names[-1]]
    fast_best, base_best = best_dpmpb(fast), best_dpmpb(base)
    return {
        "E_z_integral_ms": {n: {r: m["E_z_integral_ms"] for r, m in row["runs"].items()} for n, row in rates.items()},
        "falls": {n: {r: m["falls"] for r, m in row["runs"].items()} for n, row in rates.items()},
        "best_dpmpb": {n: best_dpmpb(row) for n, row in rates.items()},
        "fastest_dpmpb_clearly_below_base": clearly_below(fast["runs"][fast_best], base["runs"][base_best],
                                                          "E_z_integral_ms"),
        "fastest_pd_clearly_below_base": clearly_below(fast["runs"]["pd_tuned"], base["runs"]["pd_tuned"],
                                                       "E_z_integral_ms"),
        # issue 36: the best DPMPB run against the tuned PD of its rate, either way
        "best_dpmpb_clearly_below_pd": {n: clearly_below(row["runs"][best_dpmpb(row)], row["runs"]["pd_tuned"],
                                                         "E_z_integral_ms") for n, row in rates.items()},
        "best_dpmpb_clearly_above_pd": {n: clearly_below(row["runs"]["pd_tuned"], row["runs"][best_dpmpb(row)],
                                                         "E_z_integral_ms") for n, row in rates.items()},
        # issue 36: the tuned PD at each rate at least as good as at the next slower rate (not clearly worse)
        "pd_not_clearly_worse_than_slower_rate": {
            n: not clearly_below(rates[slower]["runs"]["pd_tuned"], rates[n]["runs"]["pd_tuned"], "E_z_integral_ms")
            for slower, n in zip(names, names[1:])},
    }


def figures(result: ControlRateResult) -> dict:
    from ..analysis.plotting_rate import plot_control_rate, plot_pd_rates

    return {"sim_control_rate": plot_control_rate(result.rates, result.traces),
            "sim_control_rate_pd": plot_pd_rates(result.rates, result.traces, result.commands, result.steps)}


def save(result: ControlRateResult, metrics_path: str | Path, figure_path: str | Path, pd_figure_path: str | Path) -> None:
    """The metrics, E10's figure and the tuned PD's traces at every rate (filtered and raw)."""
    from ..analysis.plotting import save_figure

    write_json(metrics_path, {"rates": result.rates, "summary": result.summary})
    figs = figures(result)
    save_figure(figs["sim_control_rate"], figure_path)
    save_figure(figs["sim_control_rate_pd"], pd_figure_path)
