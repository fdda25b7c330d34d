"""Command line: ``python -m dpmpbkit --help``. Calls the same stage functions as the notebooks.

Every option that has a key in params.yaml takes its default from there (``--params``);
a flag overrides that one value.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
from pathlib import Path

from .config import COLLECTION_METHODS, ConfigError, load_params

# flag -> the params.yaml key whose value (and rule) it takes
FLAG_KEYS = {"force": "push.force_n", "duration": "push.duration_s", "link": "push.link", "trials": "push.trials",
             "steps": "push.steps", "c_f": "control.c_f", "c_l": "control.c_l", "c_u": "control.c_u", "seed": "seed",
             "shoe": "collect.shoe"}


class Terminated(BaseException):
    """SIGTERM arrived."""


def _params(args):
    """params.yaml with the flags of FLAG_KEYS that were given; a value breaking the key's rule
    is named by its flag: ``--force -5.0: must be >= 0 (the rule of push.force_n)``."""
    given = {key: getattr(args, flag) for flag, key in FLAG_KEYS.items() if getattr(args, flag, None) is not None}
    try:
        return load_params(args.params, given)
    except ConfigError as exc:
        text = str(exc)
        for flag, key in FLAG_KEYS.items():
            if key in given and (text.startswith(key + ":") or text.startswith(key + "[")):
                rule = text.split(":", 1)[1].strip()
                raise ConfigError(f"--{flag.replace('_', '-')} {given[key]}: {rule} (the rule of {key})") from None
        raise


def _finite(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def _existing(path: str | None, what: str) -> None:
    if path is not None and not Path(path).exists():
        raise FileNotFoundError(f"{what} {path} does not exist")


def _writable(path: str | None, flag: str) -> None:
    """The folder of an output file exists and can be written, checked before any work."""
    if path is None:
        return
    folder = Path(path).parent
    if not folder.is_dir() or not os.access(folder, os.W_OK):
        raise ValueError(f"{flag} {path}: cannot write there (the folder {folder} must exist and be writable)")


def _cmd_check_params(args) -> int:
    load_params(args.params)
    print(f"{args.params}: valid")
    return 0


def _cmd_collect(args) -> int:
    from .stages import e1_collect

    p = load_params(args.params)
    _writable(args.out, "--out")
    result = e1_collect.run(args.method, args.experiment, p.seed, p.robot, p.shoes, p.collect, p.shoe_experiment,
                            p.drawn_states,
                            progress=not args.quiet)
    e1_collect.save(result, args.out)
    print(json.dumps(result.metrics))
    return 0


def _cmd_train(args) -> int:
    from .stages import e2_train

    p = load_params(args.params)
    _existing(args.data, "data file")
    _writable(args.out, "--out")
    _writable(args.curve, "--curve")
    if args.run not in p.train_runs:
        raise ValueError(f"unknown training run {args.run!r}; params.yaml's train_runs has {sorted(p.train_runs)}")
    curve = args.curve or str(args.out) + ".curve.csv"
    result = e2_train.run(args.run, p.train_runs, p.seed, p.model, p.train, args.data, progress=not args.quiet)
    e2_train.save(result, args.out, curve)
    print(json.dumps({**result.trained.evaluation, "train_seconds": result.train_seconds,
                      "pb": result.trained.pb.tolist()}, indent=1))
    return 0


def _pair(text: str) -> tuple[float, float]:
    try:
        a, b = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected two numbers as SPINE,OFFSET, got {text!r}") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise argparse.ArgumentTypeError(f"expected two finite numbers as SPINE,OFFSET, got {text!r}")
    return a, b


def controller_factory(p, kind: str, body, kp=None, kd=None, model_path=None, pb_state_deg=None,
                       pb_online: bool = False, control=None, seed: int = 0):
    """A controller factory by name, as the command line builds it: ``none``, ``pd`` or ``dpmpb``.

    ``dpmpb`` needs ``model_path`` and either ``pb_state_deg`` (the trained p of that
    (spine, offset)) or ``pb_online`` (p adapted online from 0 in ``body`` first, as in E4).
    Returns (factory, info) where info says what was used.
    """
    import numpy as np

    from .control import HoldController, PDController, dpmpb_controller_factory
    from .loops import adapt_online
    from .model import OnlinePBAdapter, TrainedModel

    if kind == "none":
        return HoldController, {"controller": "none"}
    if kind == "pd":
        if kp is None or kd is None:
            raise ValueError("a pd controller needs both --kp and --kd")
        period = p.robot.control_period_s
        return (lambda: PDController(kp, kd, period)), {"controller": "pd", "kp": kp, "kd": kd}
    if kind != "dpmpb":
        raise ValueError(f"unknown controller {kind!r}; choose none, pd or dpmpb")
    if model_path is None:
        raise ValueError("a dpmpb controller needs a model file (--model data/models/proposed.pt)")
    if (pb_state_deg is None) == (not pb_online):
        raise ValueError("a dpmpb controller needs exactly one of --pb-state SPINE,OFFSET or --pb-online")
    trained = TrainedModel.load(model_path)
    if pb_online:
        adapter = OnlinePBAdapter(trained.model, np.zeros(trained.pb.shape[1]), p.online)
        path, _, falls = adapt_online(adapter, body, seed, p.online.control_steps, p.robot, p.shoes, p.collect)
        pb, source = path[-1], f"online in {body.name} ({falls} falls while adapting)"
    else:
        pb, source = trained.pb_of(pb_state_deg), f"trained p of {tuple(pb_state_deg)}"
    control = p.control if control is None else control
    info = {"controller": "dpmpb", "model": str(model_path), "pb": [float(x) for x in pb], "pb_source": source,
            "c_f": control.c_f, "c_l": control.c_l, "c_u": control.c_u}
    return dpmpb_controller_factory(trained.model, pb, control), info


def _cmd_push(args) -> int:
    from .analysis.metrics import push_metrics
    from .loops import push_test
    from .robot import LINKS, TENSION, BodyState, check_body_state

    if args.shoe is not None:
        shoes = load_params(args.params).shoes
        if args.shoe not in shoes:
            raise ConfigError(f"--shoe {args.shoe}: unknown shoe (params.yaml's shoes are {', '.join(shoes)})")
    p = _params(args)
    push, control = p.push, p.control
    force, duration, link, trials, steps, seed = (push.force_n, push.duration_s, push.link, push.trials, push.steps,
                                                  p.seed)
    if link not in LINKS:
        raise ValueError(f"--link {link}: no such link (the robot's links are {', '.join(LINKS)})")
    check_body_state(args.spine, args.offset, args.elbow)
    if args.controller == "dpmpb":
        _existing(args.model, "model file")
    _writable(args.out, "--out")
    body = BodyState(args.spine, args.offset, args.elbow, p.collect.shoe)
    factory, info = controller_factory(p, args.controller, body, args.kp, args.kd, args.model, args.pb_state,
                                       args.pb_online, control, seed=seed)
    record = push_test(p.robot, p.shoes, push, body, factory, force, trials, steps, seed, duration_s=duration,
                       link=link, progress=not args.quiet)
    if args.out:
        record.save(args.out)
    print(json.dumps({**push_metrics(record, TENSION), **info, "body_state": body.name, "force_n": force,
                      "duration_s": duration, "link": link, "trials": trials, "steps": steps, "seed": seed},
                     indent=1))
    return 0


def _cmd_claims(args) -> int:
    from .analysis.claims import evaluate_claims, render_markdown
    from .multiseed import gather_experiments, queue_seeds, workspace_metrics, write_claims

    p = load_params(args.params)
    wrong = p.push.wrong_pb_states_deg
    if args.workspace:
        print(render_markdown(evaluate_claims([workspace_metrics()], wrong), [p.seed]))
        return 0
    if not args.no_run:
        queue_seeds(args.seeds, jobs=args.jobs)
    runs = gather_experiments(args.seeds)
    missing = sorted(set(args.seeds) - set(runs))
    if missing:
        raise RuntimeError(f"no finished experiment for seed(s) {missing}; see `dvc exp show` and `dvc queue status`")
    if args.with_workspace:
        if p.seed in runs:
            raise ValueError(f"--with-workspace: the workspace's seed {p.seed} is also in --seeds")
        runs[p.seed] = workspace_metrics()
    print(write_claims(runs, wrong, readme=None if args.no_readme else "README.md"))
    return 0


def _cmd_bench(args) -> int:
    from .bench import main as bench_main

    return bench_main(args.parts)


def _cmd_compile(args) -> int:
    """Compile every numba kernel (model engine, controller loss) into numba's disk cache."""
    import time

    import numpy as np

    from .control import GradientBalanceController
    from .model import DPMPB, warm_up
    from .robot import N_STATE, STATE_LAYOUT, ZMP

    p = load_params(args.params)
    t0 = time.perf_counter()
    warm_up(p.model, N_STATE, p.control.n_step, p.control.n_batch)
    controller = GradientBalanceController(DPMPB(N_STATE, 1, p.model), np.zeros(p.model.n_pb), p.control, STATE_LAYOUT)
    controller.reset(np.zeros(ZMP.stop - ZMP.start))
    for _ in range(2):
        controller.act(np.zeros(N_STATE))
    print(f"numba kernels of dpmpbkit ready in {time.perf_counter() - t0:.1f} s")
    return 0


class _OneLineParser(argparse.ArgumentParser):
    """Bad arguments: one line ``error: ...`` and status 2 (no usage dump)."""

    def error(self, message):
        self.exit(2, f"error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _OneLineParser(prog="python -m dpmpbkit", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("check-params", help="validate a params.yaml and exit")
    p.add_argument("--params", default="params.yaml")
    p.set_defaults(func=_cmd_check_params)

    p = sub.add_parser("collect", help="E1: collect the simulated body states with one method (or E8's shoe states)")
    p.add_argument("method", choices=COLLECTION_METHODS)
    p.add_argument("--experiment", choices=["sim", "shoes", "drawn"], default="sim",
                   help="sim: the 9 states of E1; shoes: the 12 shoe x posture states of E8; drawn: ours, drawn_states")
    p.add_argument("--params", default="params.yaml")
    p.add_argument("--out", required=True, help="output .npz")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_collect)

    p = sub.add_parser("train", help="E2: train one DPMPB on collected data (a run of the train stage)")
    p.add_argument("run", help="a training run of params.yaml's train_runs (random, gradual, proposed, "
                               "proposed_nopb, shoes); *_nopb keeps p at 0")
    p.add_argument("--params", default="params.yaml")
    p.add_argument("--data", required=True, help="collected .npz")
    p.add_argument("--out", required=True, help="model file (.pt)")
    p.add_argument("--curve", help="loss curve .csv (default: next to the model)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_train)

    p = sub.add_parser("push", help="a push test on any body state with any controller; prints the metrics as JSON")
    p.add_argument("--params", default="params.yaml")
    p.add_argument("--spine", type=_finite, default=0.0, help="spine pitch theta_s-p [deg]")
    p.add_argument("--offset", type=_finite, default=0.0, help="ankle calibration offset theta^offset_a-p [deg]")
    p.add_argument("--elbow", type=_finite, default=0.0, help="elbow pitch theta_e-p [deg]")
    p.add_argument("--shoe", help="a shoe of params.yaml (default: collect.shoe)")
    p.add_argument("--force", type=float, help="push force [N] (default: push.force_n)")
    p.add_argument("--duration", type=float, help="push duration [s] (default: push.duration_s)")
    p.add_argument("--link", help="the link pushed: chest, torso, pelvis, ... (default: push.link)")
    p.add_argument("--controller", choices=["none", "pd", "dpmpb"], default="none")
    p.add_argument("--kp", type=_finite, help="pd: K_P [rad/m]")
    p.add_argument("--kd", type=_finite, help="pd: K_D [rad/(m/s)]")
    p.add_argument("--model", help="dpmpb: a trained model file, e.g. data/models/proposed.pt")
    p.add_argument("--pb-state", type=_pair, metavar="SPINE,OFFSET", help="dpmpb: use the trained p of this state")
    p.add_argument("--pb-online", action="store_true", help="dpmpb: adapt p online from 0 in this body state first")
    p.add_argument("--c-f", type=float, help="dpmpb: C_f (default: control.c_f)")
    p.add_argument("--c-l", type=float, help="dpmpb: C_l (default: control.c_l)")
    p.add_argument("--c-u", type=float, help="dpmpb: C_u (default: control.c_u)")
    p.add_argument("--trials", type=int, help="push trials (default: push.trials)")
    p.add_argument("--steps", type=int, help="control steps after the push starts (default: push.steps)")
    p.add_argument("--seed", type=int, help="seed of the trials (default: seed)")
    p.add_argument("--out", help="save the raw trajectories (.npz)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_push)

    p = sub.add_parser("claims", help="the claims table: over seeds via DVC's experiment queue, "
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
    p.add_argument("--params", default="params.yaml")
    p.set_defaults(func=_cmd_compile)
    return parser


def _terminate(signum, frame):
    raise Terminated()


def main(argv: list[str] | None = None) -> int:
    """Run a subcommand. Bad input: one line ``error: ...`` and status 2, before anything is
    written; Ctrl-C: status 130, SIGTERM: 143 (every output is written atomically, so an
    interrupted run leaves nothing half-written)."""
    args = build_parser().parse_args(argv)
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        return args.func(args)
    except (ConfigError, FileNotFoundError, ValueError, RuntimeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted (Ctrl-C); nothing half-written was left", file=sys.stderr)
        return 130
    except Terminated:
        print("error: terminated (SIGTERM); nothing half-written was left", file=sys.stderr)
        return 143
    finally:
        signal.signal(signal.SIGTERM, previous)
