"""The experiments of the paper, as functions the notebooks and the CLI call."""

from __future__ import annotations

from pathlib import Path

from .collection import Dataset, collect, sim_body_states
from .config import COLLECTION_METHODS, Params
from .io import write_csv, write_json, write_npz
from .metrics import collect_metrics


COLLECTION_EXPERIMENTS = ("sim", "shoes")


def run_collection(params: Params, method: str, out_path: str | Path, progress: bool = True,
                   experiment: str = "sim") -> Dataset:
    """Collect with one method and save to ``out_path``: ``experiment="sim"`` is E1 (the 9
    simulated body states), ``"shoes"`` the 12 shoe x posture states of E8."""
    if method not in COLLECTION_METHODS:
        raise ValueError(f"unknown collection method {method!r}; choose from {COLLECTION_METHODS}")
    if experiment not in COLLECTION_EXPERIMENTS:
        raise ValueError(f"unknown collection experiment {experiment!r}; choose from {COLLECTION_EXPERIMENTS}")
    if experiment == "sim":
        states, key = sim_body_states(params), COLLECTION_METHODS.index(method)
    else:
        states, key = [shoe_body_state(params, n) for n in shoe_state_names(params)], 10 + COLLECTION_METHODS.index(method)
    dataset = collect(method, states, params, key, progress=progress)
    dataset.save(out_path)
    return dataset


def shoe_state_names(params: Params) -> list[str]:
    """The 12 trained states of E8, "<shoe>/<posture>"."""
    e = params.shoe_experiment
    return [f"{shoe}/{posture}" for shoe in e.train_shoes for posture in e.postures]


def shoe_body_state(params: Params, name: str):
    """"<shoe>/<posture>" (e.g. "Soft-Pink/U") as a body state (no calibration offset)."""
    from .sim import BodyState

    shoe, _, posture = name.partition("/")
    postures = params.shoe_experiment.postures
    if shoe not in params.shoes or posture not in postures:
        raise ValueError(f"{name!r} is not <shoe>/<posture> with a shoe of {sorted(params.shoes)} "
                         f"and a posture of {sorted(postures)}")
    spine, elbow = postures[posture]
    return BodyState(spine, 0.0, elbow, shoe)


def summarise_collection(params: Params, data_dir: str | Path, figure_path: str | Path, metrics_path: str | Path):
    """E1 summary: figures/sim_collect.png and metrics/collect.json from the collected data."""
    from .plotting import plot_collection, save_figure

    data_dir = Path(data_dir)
    datasets = {m: Dataset.load(data_dir / f"{m}.npz") for m in params.collect.methods}
    metrics = {m: collect_metrics(ds) for m, ds in datasets.items()}
    fig = plot_collection(datasets, params.robot.control_period_s)
    save_figure(fig, figure_path)
    write_json(metrics_path, metrics)
    return metrics, datasets


# ---------------------------------------------------------------- E2: training

# A training run: (collection method whose data it uses, whether p is learnt).
TRAIN_RUNS = {
    "random": ("random", True),
    "gradual": ("gradual", True),
    "proposed": ("proposed", True),
    "proposed_nopb": ("proposed", False),
    "shoes": ("proposed", True),  # E8: the 12 shoe x posture states
}


def sequences_of(dataset: Dataset):
    """The collected samples as training sequences."""
    from .training import Sequences

    return Sequences(dataset.s, dataset.u, dataset.state_index, dataset.segment)


def run_seed(seed: int, *keys: int) -> int:
    """A reproducible integer seed for one part of the study (independent per key)."""
    import numpy as np

    return int(np.random.SeedSequence([seed, *keys]).generate_state(1)[0])


def run_training(params: Params, run: str, data_path, model_path, curve_path, progress: bool = True) -> dict:
    """E2 for one run: train a DPMPB, evaluate it on the held-out data, save model and loss curve.

    The saved model carries the trained PBs, the body states they belong to, the params
    it was trained with and its held-out errors (``load_model(...)[1]``).
    """
    import dataclasses
    import time

    import torch

    from .model import save_model
    from .training import evaluate, train_dpmpb

    if run not in TRAIN_RUNS:
        raise ValueError(f"unknown training run {run!r}; choose from {sorted(TRAIN_RUNS)}")
    method, learn_pb = TRAIN_RUNS[run]
    dataset = Dataset.load(data_path)
    data = sequences_of(dataset)
    torch.set_num_threads(1)  # fastest for this model size, and the same numbers on any machine
    t0 = time.perf_counter()
    result = train_dpmpb(data, params.model, params.train, seed=run_seed(params.seed, 100, list(TRAIN_RUNS).index(run)),
                         learn_pb=learn_pb, progress=progress)
    train_s = time.perf_counter() - t0
    held = data.split(params.train.holdout_fraction, params.train.holdout_block)
    evaluation = evaluate(result.model, result.pb, data, held, params.train.rollout_steps_eval)
    extra = {
        "run": run,
        "method": method,
        "learn_pb": learn_pb,
        "pb": result.pb.tolist(),
        "body_states": [dataclasses.asdict(b) for b in dataset.body_states],
        "seed": params.seed,
        "train_params": dataclasses.asdict(params.train),
        "evaluation": evaluation,
    }  # no wall times in the file: the same params give the same bytes
    save_model(result.model, model_path, extra)
    write_csv(curve_path, result.curve)
    return {**evaluation, "train_seconds": train_s, "pb": result.pb}


# ---------------------------------------------------------------- E3: the PB map


def load_trained(model_dir, run: str):
    """A trained model, its PBs (K, N_p) and body-state grid (K, 2) as (spine, offset) in degrees."""
    import numpy as np

    from .model import load_model

    model, extra = load_model(Path(model_dir) / f"{run}.pt")
    pb = np.asarray(extra["pb"], dtype=float)
    grid = np.array([[b["spine_pitch_deg"], b["ankle_offset_deg"]] for b in extra["body_states"]], dtype=float)
    return model, pb, grid, extra


def summarise_pb(params: Params, model_dir, figure_path, pb_metrics_path, train_metrics_path):
    """E2/E3 summary: metrics/train.json (held-out errors of every run), metrics/pb.json, PB-map figure."""
    from .pb_space import AffineStateReadout, grid_disparity
    from .plotting import plot_pb_maps, save_figure

    n = params.train.rollout_steps_eval
    train_metrics, pb_metrics, maps = {}, {}, {}
    for run in (r for r in TRAIN_RUNS if r != "shoes"):
        _, pb, grid, extra = load_trained(model_dir, run)
        ev = extra["evaluation"]
        train_metrics[run] = {"mse_1step": ev["mse_1step"], f"mse_{n}step": ev[f"mse_{n}step"]}
        if run in params.collect.methods:
            readout = AffineStateReadout(pb, grid)
            pb_metrics[run] = {"procrustes_disparity": grid_disparity(pb, grid),
                               "affine_fit_error_deg": readout.fit_error,
                               "affine_fit_error_spine_deg": float(readout.fit_error_per_coordinate[0]),
                               "affine_fit_error_offset_deg": float(readout.fit_error_per_coordinate[1])}
            maps[run] = (pb, grid)
    write_json(train_metrics_path, train_metrics)
    write_json(pb_metrics_path, pb_metrics)
    fig = plot_pb_maps(maps, pb_metrics, seed=params.seed)
    save_figure(fig, figure_path)
    return train_metrics, pb_metrics


# ---------------------------------------------------------------- E4: online adaptation of p


def adapt_online(model, params: Params, body, p0, seed: int, steps: int | None = None, policy: str = "proposed"):
    """Move the robot in ``body`` as during collection and adapt p online from ``p0``.

    Runs ``n_thre + online_steps`` control steps (so ``online_steps`` updates of p).
    Returns the p after every control step (steps + 1, N_p), starting with ``p0``, the
    buffer loss after every update, and the falls (after a fall the robot is stood up
    again and the buffer emptied, so no transition crosses the reset).
    """
    import numpy as np

    from .online import OnlinePBAdapter
    from .policies import make_policy
    from .sim import Humanoid

    online = params.online
    steps = online.n_thre + online.online_steps if steps is None else steps
    seeds = np.random.SeedSequence(seed).spawn(2)
    robot = Humanoid(params.robot, params.shoes, body, seed=int(seeds[0].generate_state(1)[0]))
    command = make_policy(policy, params.collect, seed=int(seeds[1].generate_state(1)[0]))
    adapter = OnlinePBAdapter(model, p0, online)
    obs = robot.reset()
    path, losses, falls = [adapter.pb], [], 0
    for _ in range(steps):
        theta = command.next()
        if adapter.observe(obs, theta):
            losses.append(adapter.last_loss)
        path.append(adapter.pb)
        obs = robot.step(theta)
        if robot.fallen:
            falls += 1
            command.restart_command()
            adapter.reset_buffer()
            obs = robot.reset()
    return np.array(path), np.array(losses), falls


def run_online(params: Params, model_dir, figure_path, metrics_path, trajectories_path, progress: bool = True):
    """E4: online p from 0 at the test states, for every method; figures/sim_pb.png and metrics/online.json."""
    import numpy as np
    from tqdm.auto import tqdm

    from .pb_space import AffineStateReadout, grid_disparity
    from .plotting import plot_pb_maps, save_figure
    from .sim import BodyState

    tests = [tuple(t) for t in params.online.test_states_deg]
    metrics, maps, trajectories, pb_metrics, arrays = {}, {}, {}, {}, {}
    jobs = [(m, t) for m in params.collect.methods for t in tests]
    bar = tqdm(jobs, desc="online", disable=not progress)
    loaded = {}
    for method, (spine, offset) in bar:
        if method not in loaded:
            loaded[method] = load_trained(model_dir, method)
        model, pb, grid, _ = loaded[method]
        maps[method] = (pb, grid)
        pb_metrics[method] = {"procrustes_disparity": grid_disparity(pb, grid)}
        body = BodyState(spine, offset, 0.0, params.collect.shoe)
        key = f"{spine:g}_{offset:g}"
        seed = run_seed(params.seed, 200, params.collect.methods.index(method), tests.index((spine, offset)))
        path, losses, falls = adapt_online(model, params, body, np.zeros(pb.shape[1]), seed)
        readout = AffineStateReadout(pb, grid)
        final = path[-1]
        read = readout(final)[0]
        dist = np.linalg.norm(pb - final, axis=1)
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
        trajectories.setdefault(method, []).append((f"({spine:g}, {offset:g})", path[params.online.n_thre:]))
        arrays[f"{method}/{key}"] = path
    write_json(metrics_path, metrics)
    write_npz(trajectories_path, arrays)
    fig = plot_pb_maps(maps, pb_metrics, seed=params.seed, trajectories=trajectories)
    save_figure(fig, figure_path)
    return metrics


# ---------------------------------------------------------------- E5-E7: push tests


def state_layout():
    """Where z, f and l sit in the simulator's state vector."""
    from .controller import StateLayout
    from .sim import LENGTH, TENSION, ZMP

    return StateLayout(ZMP, TENSION, LENGTH)


def trained_pb_of(pb, grid, state_deg) -> "np.ndarray":
    """The trained p of the body state (spine, offset) in degrees; an error if it was not trained."""
    import numpy as np

    hit = np.flatnonzero(np.all(np.isclose(grid, np.asarray(state_deg, dtype=float)), axis=1))
    if not len(hit):
        raise ValueError(f"body state {tuple(state_deg)} is not one of the trained states {grid.tolist()}")
    return pb[hit[0]]


def dpmpb_controller_factory(model, pb, control):
    """Controllers of paper section II-E for one model and p (a new one per trial)."""
    from .controller import GradientBalanceController

    layout = state_layout()
    return lambda: GradientBalanceController(model, pb, control, layout)


def tune_pd(params: Params, body, seed: int, progress: bool = True) -> dict:
    """The strongest PD we can honestly make: grid search of (K_P, K_D) on push trials of their own seed.

    Returns the best gains and the table of mean E_z for every pair (falls count as the
    E_z of a trial that kept the fallen state to the end).
    """
    import itertools

    from tqdm.auto import tqdm

    from .controller import PDController
    from .metrics import zmp_error
    from .push import push_test

    push, period = params.push, params.robot.control_period_s
    table = []
    pairs = list(itertools.product(push.pd_tuning_kp, push.pd_tuning_kd))
    for kp, kd in tqdm(pairs, desc="tune PD", disable=not progress):
        rec = push_test(params, body, lambda: PDController(kp, kd, period), push.force_n, push.pd_tuning_trials,
                        push.steps, seed)
        table.append({"kp": kp, "kd": kd, "E_z": float(zmp_error(rec.s, rec.z_offset, rec.fall_step).mean()),
                      "falls": rec.falls})
    best = min(table, key=lambda r: (r["falls"], r["E_z"]))
    return {"kp": best["kp"], "kd": best["kd"], "tuning_E_z": best["E_z"], "table": table}


def push_runs(params: Params, model_dir, progress: bool = True) -> dict:
    """Every controller of E5-E7 as run name -> (description, controller factory).

    Also returns what was derived on the way (tuned PD gains, the wrong PBs of E6).
    """
    import dataclasses

    import numpy as np

    from .controller import HoldController, PDController
    from .sim import BodyState

    push, period = params.push, params.robot.control_period_s
    body = BodyState(push.body_state_deg[0], push.body_state_deg[1], 0.0, params.collect.shoe)
    runs = {"none": ("None (theta_ref held)", HoldController)}
    for name, (kp, kd) in (("pd1", push.pd1), ("pd2", push.pd2)):
        runs[name] = (f"PD K_P={kp:g}, K_D={kd:g}", lambda kp=kp, kd=kd: PDController(kp, kd, period))
    tuned = tune_pd(params, body, run_seed(params.seed, 300), progress=progress)
    runs["pd_tuned"] = (f"tuned PD K_P={tuned['kp']:g}, K_D={tuned['kd']:g}",
                        lambda: PDController(tuned["kp"], tuned["kd"], period))
    derived = {"pd_tuned": tuned, "wrong_pb": {}}
    trained = {method: load_trained(model_dir, method) for method in {*params.collect.methods, "proposed"}}
    for method in params.collect.methods:
        model, pb, grid, _ = trained[method]
        p = trained_pb_of(pb, grid, push.body_state_deg)
        runs[method] = (f"{method} model, p of {tuple(push.body_state_deg)}",
                        dpmpb_controller_factory(model, p, params.control))
    model, pb, grid, _ = trained["proposed"]
    for i, (spine, offset) in enumerate(push.wrong_pb_states_deg):
        wrong_body = BodyState(spine, offset, 0.0, params.collect.shoe)
        path, _, _ = adapt_online(model, params, wrong_body, np.zeros(pb.shape[1]), run_seed(params.seed, 310, i))
        name = f"proposed_pb_{spine:g}_{offset:g}".replace("-", "m")
        derived["wrong_pb"][name] = path[-1].tolist()
        runs[name] = (f"proposed model, online p of ({spine:g}, {offset:g})",
                      dpmpb_controller_factory(model, path[-1], params.control))
    p0 = trained_pb_of(pb, grid, push.body_state_deg)
    for c_f, c_u in push.cost_variants:
        control = dataclasses.replace(params.control, c_f=c_f, c_u=c_u)
        runs[f"proposed_cf{c_f:g}_cu{c_u:g}"] = (f"proposed, C_f={c_f:g}, C_l={control.c_l:g}, C_u={c_u:g}",
                                                 dpmpb_controller_factory(model, p0, control))
    return {"body": body, "runs": runs, "derived": derived}


def run_push(params: Params, model_dir, record_dir, figure_paths: dict, metrics_path, derived_path,
             progress: bool = True) -> dict:
    """E5-E7: every controller on the same seeded push trials; raw records, three figures, metrics."""
    from tqdm.auto import tqdm

    from .metrics import push_metrics
    from .plotting import plot_push_comparison, save_figure
    from .push import push_test
    from .sim import TENSION

    import torch

    torch.set_num_threads(1)
    push = params.push
    setup = push_runs(params, model_dir, progress=progress)
    records, metrics = {}, {}
    trial_seed = run_seed(params.seed, 400)  # the same trials for every controller
    for name, (desc, factory) in tqdm(setup["runs"].items(), desc="push tests", disable=not progress):
        rec = push_test(params, setup["body"], factory, push.force_n, push.trials, push.steps, trial_seed)
        rec.save(Path(record_dir) / f"{name}.npz")
        records[name] = (desc, rec)
        metrics[name] = push_metrics(rec, TENSION)
    write_json(metrics_path, metrics)
    write_json(derived_path, setup["derived"])
    period = params.robot.control_period_s
    groups = {
        "E5": ["random", "gradual", "proposed", "none", "pd1", "pd2", "pd_tuned"],
        "E6": ["proposed"] + [n for n in records if n.startswith("proposed_pb_")],
        "E7": [n for n in records if n.startswith("proposed_cf")],
    }
    for key, names in groups.items():
        fig = plot_push_comparison({n: records[n] for n in names}, metrics, period, show_tension=(key == "E7"))
        save_figure(fig, figure_paths[key])
    return metrics


def controller_factory(params: Params, kind: str, body=None, kp: float | None = None, kd: float | None = None,
                       model_path=None, pb_state_deg=None, pb_online: bool = False, control=None, seed: int = 0):
    """A controller factory by name, as the command line builds it: ``none``, ``pd`` or ``dpmpb``.

    ``dpmpb`` needs ``model_path`` and either ``pb_state_deg`` (the trained p of that
    (spine, offset)) or ``pb_online`` (p adapted online from 0 in ``body`` first, as in E4).
    Returns (factory, info) where info says what was used.
    """
    import numpy as np

    from .controller import HoldController, PDController
    from .model import load_model

    if kind == "none":
        return HoldController, {"controller": "none"}
    if kind == "pd":
        if kp is None or kd is None:
            raise ValueError("a pd controller needs both --kp and --kd")
        return (lambda: PDController(kp, kd, params.robot.control_period_s)), {"controller": "pd", "kp": kp, "kd": kd}
    if kind != "dpmpb":
        raise ValueError(f"unknown controller {kind!r}; choose none, pd or dpmpb")
    if model_path is None:
        raise ValueError("a dpmpb controller needs a model file (--model data/models/proposed.pt)")
    if (pb_state_deg is None) == (not pb_online):
        raise ValueError("a dpmpb controller needs exactly one of --pb-state SPINE,OFFSET or --pb-online")
    model, extra = load_model(model_path)
    pb = np.asarray(extra["pb"], dtype=float)
    grid = np.array([[b["spine_pitch_deg"], b["ankle_offset_deg"]] for b in extra["body_states"]], dtype=float)
    if pb_online:
        path, _, falls = adapt_online(model, params, body, np.zeros(pb.shape[1]), seed)
        p, source = path[-1], f"online in {body.name} ({falls} falls while adapting)"
    else:
        p, source = trained_pb_of(pb, grid, pb_state_deg), f"trained p of {tuple(pb_state_deg)}"
    control = params.control if control is None else control
    info = {"controller": "dpmpb", "model": str(model_path), "pb": [float(x) for x in p], "pb_source": source,
            "c_f": control.c_f, "c_l": control.c_l, "c_u": control.c_u}
    return dpmpb_controller_factory(model, p, control), info


# ---------------------------------------------------------------- E8: shoes and postures


def _key(name: str) -> str:
    return name.replace("/", "_")


def run_shoe_experiment(params: Params, model_path, record_dir, figure_pb, figure_control, metrics_path,
                        progress: bool = True) -> dict:
    """E8 emulated: the PB map of the 12 shoe x posture states, online adaptation from
    Hard-Bare/U's p at the test states, and the two pushes (None vs Proposed)."""
    import dataclasses

    import numpy as np
    import torch
    from sklearn.metrics import silhouette_score
    from tqdm.auto import tqdm

    from .controller import HoldController
    from .metrics import push_metrics
    from .model import load_model
    from .plotting import plot_push_comparison, plot_shoe_pb_map, save_figure
    from .push import push_test
    from .sim import TENSION

    torch.set_num_threads(1)
    e = params.shoe_experiment
    model, extra = load_model(model_path)
    pb = np.asarray(extra["pb"], dtype=float)
    names = [f"{b['shoe']}/{_posture_of(params, b)}" for b in extra["body_states"]]
    shoes = [n.split("/")[0] for n in names]
    soles = [s.split("-")[0] for s in shoes]  # Hard / Soft
    metrics = {
        "silhouette_by_shoe": float(silhouette_score(pb, shoes)) if len(set(shoes)) > 1 else float("nan"),
        "silhouette_by_sole": float(silhouette_score(pb, soles)) if len(set(soles)) > 1 else float("nan"),
    }
    p_start = pb[names.index(e.online_start)]
    paths, online = {}, {}
    for i, test in enumerate(tqdm(e.online_tests, desc="online (E8)", disable=not progress)):
        body = shoe_body_state(params, test)
        path, _, falls = adapt_online(model, params, body, p_start, run_seed(params.seed, 500, i))
        paths[test] = path[params.online.n_thre:]
        end = path[-1]
        dist = np.linalg.norm(pb - end, axis=1)
        row = {"nearest_trained_state": names[int(np.argmin(dist))], "dist_to_nearest_trained_pb": float(dist.min()),
               "falls": falls,
               "dist_to_shoe": {s: float(dist[[k for k, n in enumerate(shoes) if n == s]].min()) for s in e.train_shoes}}
        if test in names:
            j = names.index(test)
            row["dist_to_matching_trained_pb"] = float(dist[j])
            row["start_dist_to_matching_trained_pb"] = float(np.linalg.norm(pb[j] - p_start))
        row["nearest_shoe"] = min(row["dist_to_shoe"], key=row["dist_to_shoe"].get)
        online[_key(test)] = row
    metrics["online"] = online
    records, push_rows = {}, {}
    for i, (state, force, c_f, c_l, c_u) in enumerate(e.pushes):
        body = shoe_body_state(params, state)
        control = dataclasses.replace(params.control, c_f=c_f, c_l=c_l, c_u=c_u)
        seed = run_seed(params.seed, 600, i)
        runs = {"none": ("None", HoldController),
                "proposed": (f"Proposed, trained p, C=({c_f:g}, {c_l:g}, {c_u:g})",
                             dpmpb_controller_factory(model, pb[names.index(state)], control))}
        push_rows[_key(state)] = {"force_n": force}
        for run, (desc, factory) in runs.items():
            rec = push_test(params, body, factory, force, params.push.trials, params.push.steps, seed)
            rec.save(Path(record_dir) / f"{_key(state)}_{run}.npz")
            m = push_metrics(rec, TENSION)
            push_rows[_key(state)][run] = m
            records[f"{_key(state)}_{run}"] = (f"{state}, {force:g} N: {desc}", rec)
    metrics["pushes"] = push_rows
    write_json(metrics_path, metrics)
    save_figure(plot_shoe_pb_map(pb, names, paths, seed=params.seed), figure_pb)
    flat = {k: m for state, row in push_rows.items() for k, m in
            ((f"{state}_{r}", row[r]) for r in ("none", "proposed"))}
    save_figure(plot_push_comparison(records, flat, params.robot.control_period_s), figure_control)
    return metrics


def _posture_of(params: Params, body: dict) -> str:
    for name, (spine, elbow) in params.shoe_experiment.postures.items():
        if spine == body["spine_pitch_deg"] and elbow == body["elbow_pitch_deg"]:
            return name
    return f"spine{body['spine_pitch_deg']:+g}_elbow{body['elbow_pitch_deg']:+g}"
