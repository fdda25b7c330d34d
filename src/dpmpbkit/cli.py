"""Command line: ``python -m dpmpbkit --help``. Calls the same stage functions as the notebooks
(the arguments and their help: :mod:`dpmpbkit.cli_parser`).

Every option that has a key in params.yaml takes its default from there (``--params``);
a flag overrides that one value.
"""

from __future__ import annotations

import json
import os
import signal
import sys

from .cli_controllers import compile_notice, controller_factory, design_factory  # noqa: F401 (the CLI's API)
from .cli_checks import existing as _existing, writable as _writable
from .cli_parser import build_parser
from .config import ConfigError, load_params

# flag -> the params.yaml key whose value (and rule) it takes
FLAG_KEYS = {"force": "push.force_n", "duration": "push.duration_s", "link": "push.link", "trials": "push.trials",
             "steps": "push.steps", "c_f": "control.c_f", "c_l": "control.c_l", "c_u": "control.c_u", "seed": "seed",
             "shoe": "collect.shoe", "online_epochs": "online.n_epoch", "control_epochs": "control.n_epoch"}


ROBOT_WORDS = {"humanoid": "our humanoid", "myoleg": "MyoLeg"}  # --robot in messages


class Terminated(BaseException):
    """SIGTERM arrived."""


def flag_keys(robot: str = "humanoid") -> dict[str, str]:
    """FLAG_KEYS for ``robot``: on MyoLeg the push and shoe flags set myoleg_study's keys."""
    if robot == "humanoid":
        return FLAG_KEYS
    return {flag: f"myoleg_study.{key}" if key.startswith(("push.", "collect.")) else key for flag, key in FLAG_KEYS.items()}


def _params(args):
    """params.yaml with the flags of FLAG_KEYS that were given; a value breaking the key's rule
    is named by its flag: ``--force -5.0: must be >= 0 (the rule of push.force_n)``."""
    keys = flag_keys(getattr(args, "robot", "humanoid"))
    given = {key: getattr(args, flag) for flag, key in keys.items() if getattr(args, flag, None) is not None}
    try:
        return load_params(args.params, given)
    except ConfigError as exc:
        text = getattr(exc, "key_error", str(exc))
        for flag, key in keys.items():
            if key in given and (text.startswith(key + ":") or text.startswith(key + "[")):
                rule = text.split(":", 1)[1].strip()
                raise ConfigError(f"--{flag.replace('_', '-')} {given[key]}: {rule} (the rule of {key})") from None
        raise


def _cmd_check_params(args) -> int:
    load_params(args.params)
    print(f"{args.params}: valid")
    return 0


def _cmd_collect(args) -> int:
    from .stages import e1_collect
    from .study import study_of

    p = load_params(args.params)
    _writable(args.out, "--out", suffix=".npz")
    study = study_of(args.robot, p)
    result = e1_collect.run(args.method, args.experiment, p.seed, study.plant, study.collect, p.shoe_experiment,
                            study.drawn_states, progress=not args.quiet)
    e1_collect.save(result, args.out)
    print(json.dumps(result.metrics))
    return 0


def _cmd_train(args) -> int:
    from .stages import e2_train
    from .study import study_of

    p = load_params(args.params)
    _existing(args.data, "data file")
    _writable(args.out, "--out", suffix=".pt")
    _writable(args.curve, "--curve", suffix=".csv")
    study = study_of(args.robot, p)
    if args.run not in study.train_runs:
        where = "train_runs" if args.robot == "humanoid" else "myoleg_study.train_runs"
        raise ValueError(f"unknown training run {args.run!r}; params.yaml's {where} has {sorted(study.train_runs)}")
    from .data import Dataset

    collected_on = Dataset.load(args.data).robot
    if collected_on != study.plant.name:
        raise ValueError(f"--data {args.data}: collected on {collected_on}, not on {ROBOT_WORDS[args.robot]} "
                         f"(--robot {args.robot}); train on this robot's data or pass its --robot")
    curve = args.curve or str(args.out) + ".curve.csv"
    result = e2_train.run(args.run, p.train_runs, p.seed, p.model, study.train, args.data, progress=not args.quiet)
    e2_train.save(result, args.out, curve)
    print(json.dumps({**result.trained.evaluation, "train_seconds": result.train_seconds,
                      "pb": result.trained.pb.tolist()}, indent=1))
    return 0


def _cmd_push(args) -> int:
    from .analysis.metrics import push_metrics
    from .loops import push_test
    from .robot import TENSION

    p, study, body, factory, info = _push_setup(args)
    push = study.push
    record = push_test(study.plant, push, body, factory, push.force_n, push.trials, push.steps, p.seed,
                       duration_s=push.duration_s, link=push.link, progress=not args.quiet)
    if args.out:
        record.save(args.out)
    print(json.dumps({**push_metrics(record, TENSION), **info, "robot": study.plant.name, "body_state": body.name,
                      "force_n": push.force_n, "duration_s": push.duration_s, "link": push.link,
                      "trials": push.trials, "steps": push.steps, "seed": p.seed}, indent=1))
    return 0


def _check_shoe(p, robot: str, shoe: str) -> None:
    """ConfigError unless ``robot`` can stand on ``shoe`` (ours: params.yaml's shoes; MyoLeg: its one floor)."""
    shoes = list(p.shoes) if robot == "humanoid" else [p.myoleg.floor]
    if shoe not in shoes:
        raise ConfigError(f"--shoe {shoe}: unknown shoe ({ROBOT_WORDS[robot]} stands on {', '.join(shoes)})")


def _push_setup(args):
    """The params, study (robot), body state, push and controller of a push/render command line, checked."""
    from .robot import BodyState
    from .study import study_of

    if args.shoe is not None:
        _check_shoe(load_params(args.params), args.robot, args.shoe)
    p = _params(args)
    study = study_of(args.robot, p)
    if study.push.link not in study.plant.links:
        raise ValueError(f"--link {study.push.link}: no such link on {ROBOT_WORDS[args.robot]}; its links are "
                         f"{', '.join(study.plant.links)}")
    body = BodyState(args.spine, args.offset, args.elbow, study.collect.shoe)
    study.plant.check_body_state(body)
    if args.controller == "dpmpb":
        for path in args.model or []:
            _existing(path, "model file")
    suffix = None if args.command == "render" else ".npz"  # render's clip suffix: check_video_path
    _writable(args.out, "--out", overwrite=args.overwrite, suffix=suffix, overwrite_flag="--overwrite")
    if args.design is not None:
        given = [flag for flag, on in (("--controller", args.controller != "none"), ("--model", args.model),
                                       ("--pb-state", args.pb_state), ("--pb-online", args.pb_online),
                                       ("--pb-prior", args.pb_prior is not None), ("--kp", args.kp is not None),
                                       ("--kd", args.kd is not None)) if on]
        if given:
            raise ValueError(f"--design {args.design} is a whole controller: leave out {', '.join(given)}")
        model_dir = study.model_dir if args.model_dir is None else args.model_dir  # this robot's, unless given
        control_setup = study.control_setup_path if args.control_setup is None else args.control_setup
        factory, info = design_factory(p, args.design, body, model_dir, control_setup, seed=p.seed, study=study)
        return p, study, body, factory, info
    factory, info = controller_factory(p, args.controller, body, args.kp, args.kd, args.model, args.pb_state,
                                       args.pb_online, p.control, seed=p.seed, pb_prior=args.pb_prior, study=study)
    return p, study, body, factory, info


def _cmd_render(args) -> int:
    from .analysis.clips import check_video_path, clip_bytes, compose_clip
    from .analysis.metrics import push_metrics
    from .io import write_bytes
    from .loops.render import film_push
    from .robot import TENSION

    suffix = check_video_path(args.out or "")
    p, study, body, factory, info = _push_setup(args)
    push = study.push
    clip = film_push(study.plant, push, p.render, body, factory, push.force_n, push.steps, p.seed,
                     link=push.link, duration_s=push.duration_s)
    label = {"none": "None (theta_ref held at 0)", "pd": f"PD (K_P {args.kp:g}, K_D {args.kd:g})" if args.kp is not None
             else "PD", "dpmpb": "DPMPB"}[args.controller] + f", {body.label}, {push.force_n:g} N"
    if args.design is not None:
        label = f"{args.design}, {body.label}, {push.force_n:g} N"
    write_bytes(args.out, clip_bytes(compose_clip(clip, label, study.plant.control_period_s), p.render.fps,
                                     p.render.gif_colors, suffix))
    print(json.dumps({**push_metrics(clip.record, TENSION), **info, "robot": study.plant.name, "body_state": body.name,
                      "frames": len(clip.frames), "out": args.out}, indent=1))
    return 0


def _cmd_export_mjcf(args) -> int:
    from .io import write_text
    from .robot import BodyState
    from .robot.export import body_state_mjcf, myoleg_mjcf
    from .study import study_of

    p = load_params(args.params)
    study = study_of(args.robot, p)
    shoe = args.shoe or study.collect.shoe
    _check_shoe(p, args.robot, shoe)
    body = BodyState(args.spine, args.offset, args.elbow, shoe)
    study.plant.check_body_state(body)
    _writable(args.out, "--out", overwrite=args.force)
    xml = body_state_mjcf(p.robot, p.shoes, body) if args.robot == "humanoid" else myoleg_mjcf(p.myoleg, body)
    write_text(args.out, xml)
    print(f"{args.out}: {ROBOT_WORDS[args.robot]} in {body.label} (keyframe 'standing'); watch it with "
          f"python -m mujoco.viewer --mjcf {args.out}")
    return 0


def _cmd_claims(args) -> int:
    from .analysis.claims import evaluate_claims, render_markdown
    from .multiseed import (gather_experiments, load_seed_metrics, queue_seeds, save_seed_metrics, stage_metric_files,
                            sweep_seeds, workspace_metrics, write_claims)

    p = load_params(args.params)
    for seed in args.seeds:
        if not 0 <= seed < 2 ** 32:
            raise ValueError(f"--seeds {seed}: must be in [0, 2**32) (the rule of seed)")
    wrong = p.push.wrong_pb_states_deg
    if args.workspace:
        print(render_markdown(evaluate_claims([workspace_metrics()], wrong), [p.seed]))
        return 0
    others = [s for s in args.seeds if s != p.seed]
    if args.no_run:
        runs = load_seed_metrics(others)
        where = "metrics/seeds/seed-<n>/ (run them: claims without --no-run)"
    else:
        files = stage_metric_files(args.stages) if args.stages else None
        if args.executor != "queue":  # a sweep over the seed, each in its own working copy (dpmpbkit.sweep)
            runs = sweep_seeds(others, args.executor, args.jobs, args.address, args.stages, files) if others else {}
        else:
            if others:
                queue_seeds(others, jobs=args.jobs, stages=args.stages)
            runs = gather_experiments(others, files)
        for seed, run in runs.items():
            save_seed_metrics(seed, run)
        if files is not None:  # with the seed's other files, kept from before
            runs = load_seed_metrics(others)
        where = "`dvc exp show` and `dvc queue status`" if args.executor == "queue" else ".dvc/tmp/sweeps/seeds/"
    missing = sorted(set(others) - set(runs))
    if missing:
        raise RuntimeError(f"no metrics for seed(s) {missing}; see {where}")
    if p.seed in args.seeds:
        runs[p.seed] = workspace_metrics()
        if not runs[p.seed]:
            raise RuntimeError(f"no metrics of the workspace's seed {p.seed} in metrics/; run `make repro` first")
    print(write_claims(runs, wrong, readme="README.md" if args.update_readme else None))
    return 0


def _cmd_sweep(args) -> int:
    from .sweep import SweepFailed, sweep

    options = dict(executor=args.executor, jobs=args.jobs, address=args.address, run_cache=not args.no_run_cache)
    try:
        manifest = sweep(args.name, args.settings, args.seeds, stages=args.stages, report=args.report, **options)
    except SweepFailed as exc:  # not bad input: status 1, the failed tasks named (their logs printed above)
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(f"metrics/ablations/{args.name}/: {len(manifest['variants'])} variant(s), "
          f"{sum(len(s) for s in manifest['variants'].values())} task(s) in place")
    return 0


def _cmd_verify(args) -> int:
    from .verify import render, verify

    p = load_params(args.params)
    report = verify(".", args.rev, p.push.wrong_pb_states_deg)
    print(render(report, args.rtol, args.rev))
    return 0 if report.ok(args.rtol) else 1


def _cmd_bench(args) -> int:
    if (args.rate and args.parts != ["control"]) or (args.settings and args.parts != ["sweep"]):
        raise ValueError("--rate goes with bench control (--rate 100), -S with bench sweep (-S KEY=V1,V2 --stages STAGE)")
    if args.rate:  # E10's rates: the controller at each (bench_rates)
        from .bench_rates import print_rates

        return print_rates(load_params("params.yaml"), args.rate)
    if args.settings:  # a sweep that computes, timed on both executors (bench_sweep)
        from .bench_sweep import print_long_sweep

        return print_long_sweep(args.settings, args.seeds, args.stages)
    if "pin" in args.parts:  # the pinned numerics against the host's own (bench_pin), in fresh processes
        from .bench_pin import print_pin
        from .io import read_json, write_json

        r = print_pin()
        old = read_json("metrics/bench.json") if os.path.exists("metrics/bench.json") else {}
        write_json("metrics/bench.json", {**old, "pin": r})
    from .bench import main as bench_main

    rest = [part for part in args.parts if part != "pin"]
    return bench_main(rest) if rest else 0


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


COMMANDS = {"check-params": _cmd_check_params, "collect": _cmd_collect, "train": _cmd_train, "push": _cmd_push,
            "render": _cmd_render, "export-mjcf": _cmd_export_mjcf,
            "claims": _cmd_claims, "sweep": _cmd_sweep, "verify": _cmd_verify, "bench": _cmd_bench,
            "compile": _cmd_compile}


def _terminate(signum, frame):
    raise Terminated()


def main(argv: list[str] | None = None) -> int:
    """Run a subcommand. Bad input: one line ``error: ...`` and status 2, before anything is
    written; Ctrl-C: status 130, SIGTERM: 143 (every output is written atomically, so an
    interrupted run leaves nothing half-written)."""
    args = build_parser().parse_args(argv)
    func = COMMANDS[args.command]
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        code = func(args)
        sys.stdout.flush()  # here, so that a closed pipe is caught below and not at exit
        return code
    except BrokenPipeError:  # the reader of stdout went away (``... | head``): no traceback
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, as a shell tool killed by it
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
