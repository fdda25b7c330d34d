"""E11, measured before the grid: what each body change does to MyoLeg.

Every body change the issue names (torso lean and ankle offset at the E1 grid's extremes,
a torso load, plantarflexor weakness) meets E5's push with None (theta_ref held at 0) on
E5's seeded trials, so the trials differ only by the body change; E_z's change from the
nominal body is given in standard errors of the difference. And the centre of pressure's
response to a step of theta_ref, sampled finer than the control period: the
non-minimum-phase start that makes the usual PD sign wrong on this plant (SPEC 11).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis.metrics import difference_se, exceeds_two_se, push_metrics
from ..config import CollectParams, MyoLegBodyChangeParams, MyoLegParams, PushParams
from ..control import HoldController
from ..io import write_json
from ..loops import push_test
from ..robot import TENSION, BodyState, myoleg_kind
from ..robot.myoleg import MyoLeg
from ..seeding import stream_seed


@dataclass
class BodyChangeResult:
    metrics: dict  # change -> E_z, E_z_std, falls, stands, standing CoP, change of E_z from nominal and its SE
    step: dict  # "plus" / "minus" -> {"time_s", "cop_forward_m"}; "summary" -> the step response in numbers
    control_period_s: float


def changes(collect: CollectParams, body_changes: MyoLegBodyChangeParams) -> dict[str, dict]:
    """name -> (lean, offset, load kg, load forward m, plantarflexor scale) of every body change measured."""
    nominal = dict(lean_deg=0.0, offset_deg=0.0, load_kg=0.0, load_forward_m=0.0, plantarflexor_scale=1.0)
    out = {"nominal": nominal}
    for lean in sorted({min(collect.spine_pitch_deg), max(collect.spine_pitch_deg)} - {0.0}):
        out[f"lean {lean:+g} deg"] = dict(nominal, lean_deg=lean)
    for offset in sorted({min(collect.ankle_offset_deg), max(collect.ankle_offset_deg)} - {0.0}):
        out[f"offset {offset:+g} deg"] = dict(nominal, offset_deg=offset)
    for kg, forward in body_changes.loads:
        out[f"load {kg:g} kg, {forward * 100:g} cm ahead"] = dict(nominal, load_kg=kg, load_forward_m=forward)
    for scale in body_changes.plantarflexor_scales:
        out[f"plantarflexors x{scale:g}"] = dict(nominal, plantarflexor_scale=scale)
    return out


def _kind(myoleg: MyoLegParams, change: dict):
    load = (change["load_kg"], change["load_forward_m"], change["plantarflexor_scale"])
    return dataclasses.replace(myoleg_kind(myoleg), make=lambda body, seed: MyoLeg(myoleg, body, seed, *load))


def _step_response(myoleg: MyoLegParams, body: BodyState, theta: float, p: MyoLegBodyChangeParams,
                   seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(time after the step (s), forward CoP change from its value at the step (m)), noise-free CoP."""
    robot = MyoLeg(myoleg, body, seed)
    robot.reset()
    for _ in range(5):  # a second of standing at theta_ref = 0
        robot.step(0.0)
    forward = np.array(myoleg_kind(myoleg).forward_xy)
    times, cop = [], []
    every = max(1, int(round(p.sample_s / myoleg.timestep_s)))

    def sample():
        times.append(len(times) * every * myoleg.timestep_s)
        cop.append(float(forward @ robot.zmp_true()))
    robot.frame_hook, robot.frame_every_steps = sample, every
    for _ in range(int(round(p.step_s / myoleg.control_period_s))):
        robot.step(theta)
    cop = np.array(cop)
    return np.array(times), cop - cop[0]


def run(seed: int, myoleg: MyoLegParams, collect: CollectParams, push: PushParams,
        body_changes: MyoLegBodyChangeParams) -> BodyChangeResult:
    """Push every body change with None on E5's trials; the CoP's response to +-step_rad."""
    trial_seed = stream_seed(seed, "push_trials")
    metrics = {}
    for name, change in changes(collect, body_changes).items():
        body = BodyState(change["lean_deg"], change["offset_deg"], 0.0, collect.shoe)
        try:
            record = push_test(_kind(myoleg, change), push, body, HoldController, push.force_n, body_changes.trials,
                               push.steps, trial_seed)
        except RuntimeError as exc:  # it cannot stand still: a measurement too
            metrics[name] = {**change, "stands": False, "why": str(exc)}
            continue
        m = push_metrics(record, TENSION)
        metrics[name] = {**change, "stands": True, "E_z": m["E_z"], "E_z_std": m["E_z_std"], "falls": m["falls"],
                         "trials": m["trials"], "standing_cop_forward_m": float(record.z_offset[:, 0].mean())}
    base = metrics["nominal"]
    for m in metrics.values():
        if m.get("stands"):
            se = difference_se(m["E_z_std"], m["trials"], base["E_z_std"], base["trials"])
            m["E_z_change"] = m["E_z"] - base["E_z"]
            m["E_z_change_se"] = se
            m["clearly_changed"] = exceeds_two_se(abs(m["E_z_change"]), se)
    body = BodyState(0.0, 0.0, 0.0, collect.shoe)
    step_seed = stream_seed(seed, "step_response")
    step = {}
    for sign, label in ((1.0, "plus"), (-1.0, "minus")):
        t, cop = _step_response(myoleg, body, sign * body_changes.step_rad, body_changes, step_seed)
        step[label] = {"time_s": t.tolist(), "cop_forward_m": cop.tolist()}
    t, cop = np.array(step["plus"]["time_s"]), np.array(step["plus"]["cop_forward_m"])
    final = float(cop[-int(round(1.0 / body_changes.sample_s)):].mean())  # the last second's mean
    wrong = int(np.argmin(np.sign(final) * cop))  # the farthest the CoP goes the other way
    step["summary"] = {"step_rad": body_changes.step_rad, "final_shift_m": final,
                       "wrong_way_m": float(cop[wrong]) if np.sign(final) * cop[wrong] < 0 else 0.0,
                       "wrong_way_time_s": float(t[wrong]),
                       "peak_m": float(cop[np.argmax(np.sign(final) * cop)]),
                       "peak_time_s": float(t[np.argmax(np.sign(final) * cop)])}
    return BodyChangeResult(metrics, step, myoleg.control_period_s)


def figures(result: BodyChangeResult) -> dict:
    from ..analysis.plotting_myoleg import plot_body_changes

    return {"myoleg_body_changes": plot_body_changes(result.metrics, result.step, result.control_period_s)}


def save(result: BodyChangeResult, figure_path: str | Path, metrics_path: str | Path) -> None:
    from ..analysis.plotting import save_figure

    write_json(metrics_path, {"changes": result.metrics, "step_response": result.step["summary"]})
    save_figure(figures(result)["myoleg_body_changes"], figure_path)
