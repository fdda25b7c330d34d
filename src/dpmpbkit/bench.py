"""Benchmarks that print figures: ``python -m dpmpbkit.bench [sim] [control] [ensemble] [kernels] [train]``.

``sim``: the simulator's real-time factor on one core (standing, and stepping with
changing commands as in collection) and the wall time of one method's collection of the
9 simulated body states.
``control``: one control step of the balance controller (paper settings) on recorded
states, fast and paper-style reference in the same process, and one online PB update;
writes ``metrics/bench.json``.
``control --rate HZ ...``: the same at the control rates of E10 (``control_rate``), with
that rate's model if it has been trained, at the paper's N_step and the rate's long
horizon: the control step (carry included) and one online PB update against half the
control period; added to ``metrics/bench.json`` under ``rates``.
``ensemble``: E9's ours design (its models, control rounds and online passes): the
ensemble's control step and one online update of its members.
``kernels``: the ideas inside the compiled rollout, each against what it replaced
(:mod:`dpmpbkit.bench_kernels`).
``train``: one training step in parts (forward, backward, AdamW; :mod:`dpmpbkit.bench_train`)
and the wall time of training one DPMPB at the default params.
``pin`` (:mod:`dpmpbkit.bench_pin`, run by the CLI): what pinning the numerics costs.
Everything runs on one thread, but ``sweep``: one small sweep (:mod:`dpmpbkit.sweep`) with the
local executor and with a local Ray on the same cores (Ray's overhead), into ``metrics/bench.json``.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import dataclasses  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402


def bench_sim(params) -> dict:

    from .config import COLLECTION_METHODS
    from .loops import collect
    from .robot import BodyState, Humanoid, humanoid_kind, sim_body_states
    from .seeding import collection_key

    robot = Humanoid(params.robot, params.shoes, BodyState(0.0, 0.0, 0.0, params.collect.shoe), seed=0)
    robot.reset()
    n_control = 300
    rng = np.random.default_rng(0)
    commands = np.clip(np.cumsum(rng.uniform(-0.005, 0.005, n_control)), -0.02, 0.02)
    t0 = time.perf_counter()
    for u in commands:
        robot.step(float(u))
    wall = time.perf_counter() - t0
    sim_time = n_control * params.robot.control_period_s
    t0 = time.perf_counter()
    dataset = collect("proposed", sim_body_states(params.collect), humanoid_kind(params.robot, params.shoes), params.collect,
                      params.seed, collection_key(COLLECTION_METHODS.index("proposed"), "sim"), progress=False)
    collect_wall = time.perf_counter() - t0
    n_states = len(dataset.body_states)
    return {
        "physics_step_us": wall / (n_control * robot.physics_steps_per_control) * 1e6,
        "real_time_factor": sim_time / wall,
        "collect_proposed_s": collect_wall,
        "collect_robot_time_s": n_states * params.collect.steps_per_state * params.robot.control_period_s,
        "collect_falls": int(dataset.falls.sum()),
    }


def bench_myoleg(params) -> dict:
    """MyoLeg (E11) on one core: its physics step with the muscle-length controller, real-time
    factor, and the cost of one E5 push trial (stand up, standing steps, push, steps)."""
    from .robot import BodyState, myoleg_kind

    kind = myoleg_kind(params.myoleg)
    body = BodyState(0.0, 0.0, 0.0, params.myoleg.floor)
    t0 = time.perf_counter()
    robot = kind(body, 0)
    robot.reset()
    first_s = time.perf_counter() - t0  # compile + settle, paid once per process and body state
    n_control = 100
    t0 = time.perf_counter()
    for u in np.clip(np.cumsum(np.random.default_rng(0).uniform(-0.003, 0.003, n_control)), -0.01, 0.01):
        robot.step(float(u))
    wall = time.perf_counter() - t0
    push = params.myoleg_study.push
    t0 = time.perf_counter()
    robot = kind(body, 1)
    robot.reset()
    robot.schedule_push(push.force_n, push.duration_s, link=push.link)
    for _ in range(push.standing_steps + push.steps):
        robot.step(0.0)
    trial_s = time.perf_counter() - t0
    standing = []  # E11's target: stands 60 s at every state of the grid on its posture controller alone
    c = params.myoleg_study.collect
    for lean in c.spine_pitch_deg:
        for offset in c.ankle_offset_deg:
            robot = kind(BodyState(lean, offset, 0.0, c.shoe), 2)
            z = [robot.reset()[0]]
            for _ in range(int(round(60.0 / kind.control_period_s))):
                z.append(robot.step(0.0)[0])
                if robot.fallen:
                    break
            standing.append({"lean_deg": lean, "offset_deg": offset, "fell": bool(robot.fallen),
                             "z_mean_m": float(np.mean(z)), "z_std_m": float(np.std(z))})
    return {"physics_step_us": wall / (n_control * robot.physics_steps_per_control) * 1e6,
            "real_time_factor": n_control * params.myoleg.control_period_s / wall, "first_reset_s": first_s,
            "push_trial_s": trial_s, "standing_60s": standing}


def _model_and_states(params, model_path=None):
    """The trained Proposed model and its recorded states if the pipeline has run, else an
    untrained model at the paper's sizes and states from a short collection."""
    from pathlib import Path

    import torch

    from .config import COLLECTION_METHODS
    from .data import Dataset
    from .loops import collect
    from .model import DPMPB, TrainedModel
    from .robot import sim_body_states
    from .seeding import collection_key

    data_path = Path("data/collect/proposed.npz")
    model_path = Path(model_path or "data/models/proposed.pt")
    if data_path.exists():
        data = Dataset.load(data_path)
    else:
        data = collect("proposed", sim_body_states(params.collect)[:1], humanoid_kind(params.robot, params.shoes),
                       params.collect,
                       params.seed, collection_key(COLLECTION_METHODS.index("proposed"), "sim"), progress=False)
    if model_path.exists():
        trained = TrainedModel.load(model_path)
        model, pb, source = trained.model, trained.pb[len(trained.pb) // 2], str(model_path)
    else:
        torch.manual_seed(0)
        model = DPMPB(data.s.shape[1], 1, params.model)
        model.set_normalisation(torch.as_tensor(data.s, dtype=torch.float32), torch.as_tensor(data.u, dtype=torch.float32))
        model.eval()
        pb, source = np.zeros(params.model.n_pb), "untrained, paper sizes"
    return model, pb, data, source


def _step_times_ms(controller, s, n: int) -> np.ndarray:
    """Milliseconds of each of ``n`` control steps of ``controller`` on the recorded states ``s``
    (after a reset and one untimed step)."""
    controller.reset(s[0, :2])
    controller.act(s[0])
    times = []
    for i in range(1, n + 1):
        t = time.perf_counter()
        controller.act(s[i % len(s)])
        times.append(time.perf_counter() - t)
    return np.array(times) * 1e3


BENCH_JSON_KEYS = ("control_ms_median", "control_ms_p90", "control_warmup_s", "reference_ms_median", "speedup",
                   "online_update_ms_median")


def bench_control(params, steps: int = 500, reference_steps: int = 20, control=None, model_path=None,
                  online=None, model_steps: int = 1, with_online: bool = True) -> dict:
    """The control step of the fast controller and of the paper-style reference (ms) at
    ``control`` (default params.control), and (``with_online``) one online PB update at ``online``
    (default params.online). ``model_steps`` > 1: the fast controller is a
    :class:`~dpmpbkit.control.MultiRateController` of that model step (its LSTM carry included)."""
    import torch

    from .control import GradientBalanceController, MultiRateController, ReferenceGradientController
    from .model import OnlinePBAdapter
    from .robot import STATE_LAYOUT

    torch.set_num_threads(1)
    model, pb, data, source = _model_and_states(params, model_path)
    params = params if control is None else dataclasses.replace(params, control=control)
    online = params.online if online is None else online  # a rate's online section: not params.online
    s = data.s[len(data.s) // 3:]
    t0 = time.perf_counter()
    fast = GradientBalanceController(model, pb, params.control, STATE_LAYOUT)
    if model_steps > 1:
        fast = MultiRateController(fast, model_steps)
    fast.reset(s[0, :2])
    fast.act(s[0])
    warmup = time.perf_counter() - t0

    fast_ms = _step_times_ms(fast, s, steps)
    t0 = time.perf_counter()
    reference = ReferenceGradientController(model, pb, params.control, STATE_LAYOUT)
    reference.reset(s[0, :2])
    reference.act(s[0])
    reference_warmup = time.perf_counter() - t0
    ref_ms = _step_times_ms(reference, s, reference_steps)
    online_ms = []
    if with_online:
        adapter = OnlinePBAdapter(model, np.zeros(params.model.n_pb), online)
        for i in range(online.n_thre + 60):
            t = time.perf_counter()
            if adapter.observe(s[i % len(s)], data.u[i % len(s), 0]):
                online_ms.append((time.perf_counter() - t) * 1e3)
    return {
        "model": source,
        "control_ms_median": float(np.median(fast_ms)),
        "control_ms_p90": float(np.percentile(fast_ms, 90)),
        "control_warmup_s": warmup,
        "reference_ms_median": float(np.median(ref_ms)),
        "reference_ms_p90": float(np.percentile(ref_ms, 90)),
        "reference_warmup_s": reference_warmup,
        "speedup": float(np.median(ref_ms) / np.median(fast_ms)),
        **({"online_update_ms_median": float(np.median(online_ms))} if with_online else {}),
    }


def bench_ensemble(params, steps: int = 300) -> dict:
    """E9's ``ours`` design at its control rate (ms): the control step of the ensemble of its
    models (the pipeline's model files) and one online update of every member, with the
    design's passes per sample and PB prior, on recorded states of its training data."""
    from pathlib import Path

    import torch

    from .config import design_settings
    from .control import balance_controller_factory
    from .data import Dataset
    from .model import TrainedModel, trained_online_adapter

    design = params.generalisation.designs["ours"]
    paths = [Path(f"data/models/{run}.pt") for run in design.runs]
    data_path = Path(f"data/collect/{params.train_runs[design.run].data}.npz")
    missing = [str(p) for p in paths + [data_path] if not p.exists()]
    if missing:
        raise FileNotFoundError(f"bench ensemble needs the pipeline's files ({', '.join(missing)}): run make repro")
    torch.set_num_threads(1)
    trained = [TrainedModel.load(p) for p in paths]
    data = Dataset.load(data_path)
    s = data.s[len(data.s) // 3:]
    control, online, prior = design_settings(params.generalisation, design.run, params.control, params.online)
    controller = balance_controller_factory([t.model for t in trained], [t.pb[0] for t in trained], control)()
    control_ms = _step_times_ms(controller, s, steps)
    adapter = trained_online_adapter(trained, online, prior)
    online_ms = []
    for i in range(online.n_thre + 30):
        t = time.perf_counter()
        if adapter.observe(s[i % len(s)], data.u[i % len(s), 0]):
            online_ms.append((time.perf_counter() - t) * 1e3)
    return {"members": len(trained), "online_epochs": online.n_epoch, "control_epochs": control.n_epoch,
            "period_ms": params.robot.control_period_s * 1e3,
            "control_ms_median": float(np.median(control_ms)), "control_ms_p90": float(np.percentile(control_ms, 90)),
            "online_update_ms_median": float(np.median(online_ms))}


def bench_train(params) -> dict:
    from pathlib import Path

    from .stages import e2_train

    result = e2_train.run("proposed", params.train_runs, params.seed, params.model, params.train,
                          Path("data/collect/proposed.npz"), progress=False)
    return {"train_s": result.train_seconds, "epochs": params.train.epochs}


def main(parts: list[str] | None = None) -> int:
    from .config import load_params

    parts = parts or ["sim"]
    params = load_params("params.yaml")
    for part in parts:
        if part == "sim":
            r = bench_sim(params)
            print("simulator (one core, dt = %.1f ms)" % (params.robot.timestep_s * 1e3))
            print(f"  physics step            {r['physics_step_us']:8.1f} us")
            print(f"  real-time factor        {r['real_time_factor']:8.1f} x")
            print(f"  collection, proposed    {r['collect_proposed_s']:8.1f} s wall for "
                  f"{r['collect_robot_time_s']:.0f} s of robot time (+ settling after resets), "
                  f"{r['collect_falls']} falls")
            m = bench_myoleg(params)
            print("MyoLeg (E11; one core, dt = %.1f ms, muscle-length controller every %.0f ms)"
                  % (params.myoleg.timestep_s * 1e3, params.myoleg.muscle_control_period_s * 1e3))
            print(f"  physics step            {m['physics_step_us']:8.1f} us")
            print(f"  real-time factor        {m['real_time_factor']:8.1f} x")
            print(f"  first reset             {m['first_reset_s']:8.2f} s (compile and settle; kept per process)")
            print(f"  one E5 push trial       {m['push_trial_s']:8.2f} s")
            stood = [x for x in m["standing_60s"] if not x["fell"]]
            print(f"  60 s standing, no input {len(stood)} of {len(m['standing_60s'])} grid states stood; centre of "
                  f"pressure {min(x['z_mean_m'] for x in m['standing_60s']) * 100:.1f} to "
                  f"{max(x['z_mean_m'] for x in m['standing_60s']) * 100:.1f} cm ahead of the ankle, sway (std) "
                  f"{max(x['z_std_m'] for x in m['standing_60s']) * 1000:.1f} mm at most")
        elif part == "control":
            from .io import read_json, write_json

            r = bench_control(params)
            c = params.control
            print(f"balance control step, one thread (N_step={c.n_step}, N_batch={c.n_batch}, "
                  f"N_epoch={c.n_epoch}; model: {r['model']})")
            print(f"  fast controller         {r['control_ms_median']:8.2f} ms median, "
                  f"{r['control_ms_p90']:.2f} ms p90 ({1e3 / r['control_ms_median']:.0f} Hz)")
            print(f"  first call (warm-up)    {r['control_warmup_s']:8.2f} s")
            print(f"  paper-style reference   {r['reference_ms_median']:8.2f} ms median, "
                  f"{r['reference_ms_p90']:.2f} ms p90 ({1e3 / r['reference_ms_median']:.0f} Hz), "
                  f"first call {r['reference_warmup_s']:.2f} s")
            print(f"  speed-up                {r['speedup']:8.1f} x")
            print(f"  online PB update        {r['online_update_ms_median']:8.2f} ms median")
            from .machine import cpu_model

            old = read_json("metrics/bench.json") if os.path.exists("metrics/bench.json") else {}
            write_json("metrics/bench.json", {**{k: r[k] for k in BENCH_JSON_KEYS}, "cpu": cpu_model(),
                                              **{k: old[k] for k in ("rates", "train_step", "sweep", "pin") if k in old}})
        elif part == "ensemble":
            r = bench_ensemble(params)
            print(f"E9's ours design, one thread: {r['members']} models, {r['control_epochs']} control rounds per step, "
                  f"{r['online_epochs']} online passes per sample")
            print(f"  ensemble control step   {r['control_ms_median']:8.2f} ms median, "
                  f"{r['control_ms_p90']:.2f} ms p90")
            print(f"  online update, members  {r['online_update_ms_median']:8.2f} ms median "
                  f"(the control period: {r['period_ms']:.0f} ms)")
        elif part == "kernels":
            from .bench_kernels import print_kernels

            print_kernels(params)
        elif part == "train":
            from .bench_train import print_train_step
            from .io import read_json, write_json
            from .machine import cpu_model

            step = print_train_step(params)
            old = read_json("metrics/bench.json") if os.path.exists("metrics/bench.json") else {}
            write_json("metrics/bench.json", {**old, "train_step": {**step, "cpu": cpu_model()}})
            r = bench_train(params)
            print(f"  training one DPMPB      {r['train_s']:8.1f} s ({r['epochs']} epochs, proposed data)")
        elif part == "sweep":
            from .bench_sweep import print_sweep

            print_sweep(params)
        else:
            print(f"unknown benchmark part {part!r}; known: sim, control, ensemble, kernels, train, sweep, pin",
                  file=sys.stderr)
            return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
