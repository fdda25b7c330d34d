"""Command line: ``python -m dpmpbkit --help``. Calls the same functions as the notebooks."""

from __future__ import annotations

import argparse
import json
import sys

from .config import COLLECTION_METHODS, ConfigError, load_params
from .experiments import TRAIN_RUNS


def _cmd_check_params(args) -> int:
    load_params(args.params)
    print(f"{args.params}: valid")
    return 0


def _cmd_collect(args) -> int:
    from .experiments import run_collection
    from .metrics import collect_metrics

    params = load_params(args.params)
    dataset = run_collection(params, args.method, args.out, progress=not args.quiet, experiment=args.experiment)
    print(json.dumps(collect_metrics(dataset)))
    return 0


def _cmd_train(args) -> int:
    from .experiments import run_training

    params = load_params(args.params)
    curve = args.curve or str(args.out) + ".curve.csv"
    result = run_training(params, args.run, args.data, args.out, curve, progress=not args.quiet)
    print(json.dumps({k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in result.items()}, indent=1))
    return 0


def _pair(text: str) -> tuple[float, float]:
    try:
        a, b = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected two numbers as SPINE,OFFSET, got {text!r}") from None
    return a, b


def _cmd_push(args) -> int:
    import dataclasses

    from .experiments import controller_factory
    from .metrics import push_metrics
    from .push import push_test
    from .sim import TENSION, BodyState

    params = load_params(args.params)
    if args.shoe not in params.shoes:
        raise ConfigError(f"--shoe: unknown shoe {args.shoe!r}; params.yaml has {sorted(params.shoes)}")
    body = BodyState(args.spine, args.offset, args.elbow, args.shoe)
    control = dataclasses.replace(params.control, **{k: v for k, v in
                                  (("c_f", args.c_f), ("c_l", args.c_l), ("c_u", args.c_u)) if v is not None})
    factory, info = controller_factory(params, args.controller, body, args.kp, args.kd, args.model, args.pb_state,
                                       args.pb_online, control, seed=args.seed)
    record = push_test(params, body, factory, args.force, args.trials, args.steps, args.seed,
                       duration_s=args.duration, link=args.link, progress=not args.quiet)
    if args.out:
        record.save(args.out)
    print(json.dumps({**push_metrics(record, TENSION), **info, "body_state": body.name, "force_n": args.force,
                      "duration_s": args.duration, "link": args.link, "trials": args.trials, "steps": args.steps,
                      "seed": args.seed}, indent=1))
    return 0


def _cmd_claims(args) -> int:
    from .claims import evaluate_claims, render_markdown
    from .multiseed import gather_experiments, queue_seeds, workspace_metrics, write_claims

    if args.workspace:
        seed = load_params(args.params).seed
        print(render_markdown(evaluate_claims([workspace_metrics()]), [seed]))
        return 0
    if not args.no_run:
        queue_seeds(args.seeds, jobs=args.jobs)
    runs = gather_experiments(args.seeds)
    missing = sorted(set(args.seeds) - set(runs))
    if missing:
        raise RuntimeError(f"no finished experiment for seed(s) {missing}; see `dvc exp show` and `dvc queue status`")
    if args.with_workspace:
        seed = load_params(args.params).seed
        if seed in runs:
            raise ValueError(f"--with-workspace: the workspace's seed {seed} is also in --seeds")
        runs[seed] = workspace_metrics()
    print(write_claims(runs, readme=None if args.no_readme else "README.md"))
    return 0


def _cmd_bench(args) -> int:
    from .bench import main as bench_main

    return bench_main(args.parts)


def _cmd_compile(args) -> int:
    """Compile every numba kernel (model engine, controller loss) into numba's disk cache."""
    import time

    import numpy as np

    from .config import ControlParams, ModelParams
    from .controller import GradientBalanceController
    from .experiments import state_layout
    from .fast_rollout import warm_up
    from .model import DPMPB

    t0 = time.perf_counter()
    warm_up()
    controller = GradientBalanceController(DPMPB(26, 1, ModelParams()), np.zeros(2), ControlParams(), state_layout())
    controller.reset(np.zeros(2))
    for _ in range(2):
        controller.act(np.zeros(26))
    print(f"numba kernels of dpmpbkit ready in {time.perf_counter() - t0:.1f} s")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m dpmpbkit", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("check-params", help="validate a params.yaml and exit")
    p.add_argument("--params", default="params.yaml")
    p.set_defaults(func=_cmd_check_params)

    p = sub.add_parser("collect", help="E1: collect the simulated body states with one method (or E8's shoe states)")
    p.add_argument("method", choices=COLLECTION_METHODS)
    p.add_argument("--experiment", choices=["sim", "shoes"], default="sim",
                   help="sim: the 9 states of E1; shoes: the 12 shoe x posture states of E8")
    p.add_argument("--params", default="params.yaml")
    p.add_argument("--out", required=True, help="output .npz")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_collect)

    p = sub.add_parser("train", help="E2: train one DPMPB on collected data (a run of the train stage)")
    p.add_argument("run", choices=sorted(TRAIN_RUNS), help="which model; *_nopb keeps p at 0")
    p.add_argument("--params", default="params.yaml")
    p.add_argument("--data", required=True, help="collected .npz")
    p.add_argument("--out", required=True, help="model file (.pt)")
    p.add_argument("--curve", help="loss curve .csv (default: next to the model)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_train)

    p = sub.add_parser("push", help="a push test on any body state with any controller; prints the metrics as JSON")
    p.add_argument("--params", default="params.yaml")
    p.add_argument("--spine", type=float, default=0.0, help="spine pitch theta_s-p [deg]")
    p.add_argument("--offset", type=float, default=0.0, help="ankle calibration offset theta^offset_a-p [deg]")
    p.add_argument("--elbow", type=float, default=0.0, help="elbow pitch theta_e-p [deg]")
    p.add_argument("--shoe", default="Hard-Bare", help="a shoe of params.yaml")
    p.add_argument("--force", type=float, default=30.0, help="push force [N]")
    p.add_argument("--duration", type=float, default=0.2, help="push duration [s]")
    p.add_argument("--link", default="chest", help="the link pushed (chest, torso, pelvis, ...)")
    p.add_argument("--controller", choices=["none", "pd", "dpmpb"], default="none")
    p.add_argument("--kp", type=float, help="pd: K_P [rad/m]")
    p.add_argument("--kd", type=float, help="pd: K_D [rad/(m/s)]")
    p.add_argument("--model", help="dpmpb: a trained model file, e.g. data/models/proposed.pt")
    p.add_argument("--pb-state", type=_pair, metavar="SPINE,OFFSET", help="dpmpb: use the trained p of this state")
    p.add_argument("--pb-online", action="store_true", help="dpmpb: adapt p online from 0 in this body state first")
    p.add_argument("--c-f", type=float, help="dpmpb: C_f (default from params.yaml)")
    p.add_argument("--c-l", type=float, help="dpmpb: C_l")
    p.add_argument("--c-u", type=float, help="dpmpb: C_u")
    p.add_argument("--trials", type=int, default=5)
    p.add_argument("--steps", type=int, default=30, help="control steps after the push starts")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", help="save the raw trajectories (.npz)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_push)

    p = sub.add_parser("claims", help="the claims table (SPEC 8): over seeds via DVC's experiment queue, "
                                      "or --workspace for the last make repro")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--jobs", type=int, default=1, help="experiments run in parallel by the queue")
    p.add_argument("--no-run", action="store_true", help="only gather experiments that have already run")
    p.add_argument("--no-readme", action="store_true", help="do not update the README's table")
    p.add_argument("--workspace", action="store_true", help="print the table of the workspace's metrics (one seed)")
    p.add_argument("--with-workspace", action="store_true",
                   help="add the workspace's own run (the seed of params.yaml; run `make repro` first) to --seeds")
    p.add_argument("--params", default="params.yaml")
    p.set_defaults(func=_cmd_claims)

    p = sub.add_parser("bench", help="benchmarks that print figures (same as python -m dpmpbkit.bench)")
    p.add_argument("parts", nargs="*", default=["sim"])
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser("compile", help="compile the numba kernels into their disk cache (make does this once)")
    p.set_defaults(func=_cmd_compile)

    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ConfigError, FileNotFoundError, ValueError, RuntimeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
