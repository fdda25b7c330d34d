"""The command line's arguments and help (``python -m dpmpbkit <command> --help``): plain
text, every default shown (for options backed by params.yaml, its value there), an
example per command. Parsing only; :mod:`dpmpbkit.cli` runs the commands."""

from __future__ import annotations

import argparse
import math

from .config import COLLECTION_METHODS, load_params
from .robot.mjcf import LINKS

DESCRIPTION = """dpmpbkit: the study "Learning of Balance Controller Considering Changes in Body State
for Musculoskeletal Humanoids" rebuilt in MuJoCo. Every command calls the same stage
functions as the pipeline's notebooks; options backed by params.yaml take their default
from there (--params), and a flag overrides that one value under the same rule."""


class _Formatter(argparse.RawDescriptionHelpFormatter):
    """Descriptions and examples as written; "(default: ...)" after every option that has one."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "default:" in text or action.default is None or action.default is False or action.default is argparse.SUPPRESS or action.required:
            return text
        if isinstance(action.default, list):
            return f"{text} (default: {' '.join(map(str, action.default))})"
        return text + " (default: %(default)s)"


class OneLineParser(argparse.ArgumentParser):
    """Bad arguments: one line ``error: ...`` and status 2 (no usage dump)."""

    def error(self, message):
        self.exit(2, f"error: {message} (see {self.prog} --help)\n")


def finite(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def pair(text: str) -> tuple[float, float]:
    try:
        a, b = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected two numbers as SPINE,OFFSET, got {text!r}") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise argparse.ArgumentTypeError(f"expected two finite numbers as SPINE,OFFSET, got {text!r}")
    return a, b


def _defaults_from(params_path: str = "params.yaml"):
    """params.yaml of the working folder, to show its values in the help (None if unreadable)."""
    try:
        return load_params(params_path)
    except Exception:  # help must work anywhere; the command itself reports a bad file
        return None


def build_parser() -> argparse.ArgumentParser:
    p0 = _defaults_from()

    def of(text: str, value) -> str:  # "... (default: push.force_n of params.yaml, now 30)"
        return f"{text} (default: {value[0]} of params.yaml" + (f", now {value[1]})" if p0 else ")")

    def val(getter):
        return getter(p0) if p0 else None

    parser = OneLineParser(prog="python -m dpmpbkit", description=DESCRIPTION, formatter_class=_Formatter,
                           epilog="python -m dpmpbkit <command> --help shows each command's options and an example.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="<command>")

    def command(name, help_text, example, description=None):
        return sub.add_parser(name, help=help_text, description=description or help_text, formatter_class=_Formatter,
                              epilog="example:\n  " + example)

    def params_option(p):
        p.add_argument("--params", default="params.yaml", help="the params file")

    def robot_option(p, what: str):
        p.add_argument("--robot", choices=["humanoid", "myoleg"], default="humanoid",
                       help=f"ours, or MyoLeg (E11: {what})")

    p = command("check-params", "validate a params file and exit", "python -m dpmpbkit check-params --params my.yaml")
    params_option(p)

    p = command("collect", "E1: collect data in the simulated body states with one collection method (or E8's "
                "shoe states, or our drawn states)",
                "python -m dpmpbkit collect proposed --out /tmp/proposed.npz")
    p.add_argument("method", choices=COLLECTION_METHODS, help="the collection method (paper section II-B)")
    p.add_argument("--experiment", choices=["sim", "shoes", "drawn"], default="sim",
                   help="sim: the 9 states of E1; shoes: the 12 shoe x posture states of E8; drawn: ours "
                        "(drawn_states of params.yaml)")
    p.add_argument("--robot", choices=["humanoid", "myoleg"], default="humanoid",
                   help="ours, or MyoLeg (E11: myoleg_study's collect and drawn_states)")
    params_option(p)
    p.add_argument("--out", required=True, help="output data file (.npz)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")

    runs = ", ".join(p0.train_runs) if p0 else "see params.yaml"
    p = command("train", "E2: train one DPMPB (weights W and one parametric bias p_k per body state) on collected data",
                "python -m dpmpbkit train proposed --data /tmp/proposed.npz --out /tmp/proposed.pt")
    p.add_argument("run", help=f"a training run of params.yaml's train_runs ({runs}); a run with learn_pb false "
                               "keeps every p at 0")
    params_option(p)
    robot_option(p, "data collected on MyoLeg, a run of myoleg_study.train_runs, myoleg_study.train_epochs")
    p.add_argument("--data", required=True, help="collected data file (.npz)")
    p.add_argument("--out", required=True, help="model file to write (.pt)")
    p.add_argument("--curve", help="loss curve .csv (default: <out>.curve.csv)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")

    shoes = ", ".join(p0.shoes) if p0 else "see params.yaml"

    def push_options(p, trials: bool, out_help: str):
        params_option(p)
        robot_option(p, "myoleg_study's push and collect.shoe are the defaults of --force, --duration, --link, "
                        "--trials, --steps and --shoe; --spine is the torso lean; models trained on MyoLeg, "
                        "--model-dir data/myoleg/models, --control-setup metrics/myoleg_control_setup.json")
        p.add_argument("--spine", type=finite, default=0.0, help="spine pitch theta_s-p [deg]")
        p.add_argument("--offset", type=finite, default=0.0, help="ankle calibration offset theta^offset_a-p [deg]")
        p.add_argument("--elbow", type=finite, default=0.0, help="elbow pitch theta_e-p [deg]")
        p.add_argument("--shoe", help=of(f"the shoe, one of {shoes}", ("collect.shoe", val(lambda q: q.collect.shoe))))
        p.add_argument("--force", type=float, help=of("push force [N]", ("push.force_n", val(lambda q: q.push.force_n))))
        p.add_argument("--duration", type=float,
                       help=of("push duration [s]", ("push.duration_s", val(lambda q: q.push.duration_s))))
        p.add_argument("--link", help=of(f"the link pushed, one of {', '.join(LINKS)}",
                                         ("push.link", val(lambda q: q.push.link))))
        designs = ", ".join(["none", "pd_tuned", *(p0.generalisation.designs if p0 else [])])
        p.add_argument("--design", metavar="NAME", help=f"one of the study's controllers, as E9 runs it ({designs}; "
                       "dpmpbkit.controllers): replaces --controller, --model, --pb-*, --kp/--kd")
        p.add_argument("--model-dir", help="--design: the folder of the model files (default: the robot's, "
                       "data/models or data/myoleg/models)")
        p.add_argument("--control-setup", help="--design: E5's tuned PD gains, as the robot's push stage writes them "
                       "(default: metrics/control_setup.json or metrics/myoleg_control_setup.json)")
        p.add_argument("--controller", choices=["none", "pd", "dpmpb"], default="none",
                       help="none: theta_ref held at 0; pd: PD on z_x; dpmpb: the learned balance controller")
        p.add_argument("--kp", type=finite, help="pd: K_P [rad/m] (required with pd; E5 tuned: metrics/control_setup.json)")
        p.add_argument("--kd", type=finite, help="pd: K_D [rad/(m/s)] (required with pd)")
        p.add_argument("--model", nargs="+", metavar="FILE",
                       help="dpmpb: a trained model file, e.g. data/models/proposed.pt; several files trained on the "
                            "same data: their ensemble (E9's ours: data/models/ours.pt data/models/ours_member1.pt "
                            "data/models/ours_member2.pt)")
        p.add_argument("--pb-state", type=pair, metavar="SPINE,OFFSET", help="dpmpb: use the trained p of this (spine, offset) in the run's elbow and shoe")
        p.add_argument("--pb-online", action="store_true", help="dpmpb: adapt p online from 0 in this body state first")
        p.add_argument("--online-epochs", type=int, help=of(
            "dpmpb --pb-online: passes over the buffer per new sample, N^online_epoch (E9's ours design: "
            "generalisation.online_epochs)", ("online.n_epoch", val(lambda q: q.online.n_epoch))))
        p.add_argument("--pb-prior", type=finite, metavar="LAMBDA", help=(
            "dpmpb --pb-online: weight of a Gaussian prior on online p centred on the model's trained p (ours; "
            "E9's ours design: generalisation.online_pb_prior; default: 0, the paper's online p)"))
        p.add_argument("--control-epochs", type=int, help=of(
            "dpmpb: gradient rounds per control step, N^control_epoch (E9's ours design: "
            "generalisation.control_epochs)", ("control.n_epoch", val(lambda q: q.control.n_epoch))))
        p.add_argument("--c-f", type=float, help=of("dpmpb: loss weight C_f", ("control.c_f", val(lambda q: q.control.c_f))))
        p.add_argument("--c-l", type=float, help=of("dpmpb: loss weight C_l", ("control.c_l", val(lambda q: q.control.c_l))))
        p.add_argument("--c-u", type=float, help=of("dpmpb: loss weight C_u", ("control.c_u", val(lambda q: q.control.c_u))))
        if trials:
            p.add_argument("--trials", type=int, help=of("push trials", ("push.trials", val(lambda q: q.push.trials))))
        p.add_argument("--steps", type=int,
                       help=of("control steps after the push starts", ("push.steps", val(lambda q: q.push.steps))))
        p.add_argument("--seed", type=int, help=of("seed of the trials", ("seed", val(lambda q: q.seed))))
        p.add_argument("--out", required=not trials, help=out_help)
        p.add_argument("--overwrite", action="store_true",
                       help="replace --out if it exists (--force is the push force here)")
        p.add_argument("--quiet", action="store_true", help="no progress bar")

    p = command("push", "a push test at any body state with any controller; prints the metrics (E_z, E_f, falls) as "
                "JSON", "python -m dpmpbkit push --spine 2.5 --offset -1 --design ours --trials 3   # E9's design, "
                "with its validity gate\n  python -m dpmpbkit push --controller dpmpb --model data/models/proposed.pt "
                "--pb-state 0,0")
    push_options(p, True, "save the raw trajectories (.npz)")

    p = command("render", "film one push trial (the first trial of push with the same options) as a GIF or MP4: "
                "the push arrow, the ZMP in the support polygon, z_x and theta_ref strips, E_z",
                "python -m dpmpbkit render --controller dpmpb --model data/models/proposed.pt --pb-state 0,0 "
                "--out push.gif")
    push_options(p, False, "the clip to write: .gif (animated GIF) or .mp4 (H.264), by the suffix")

    p = command("export-mjcf", "write the robot in one body state as an MJCF file (the settled standing state as "
                "keyframe 'standing'), for python -m mujoco.viewer --mjcf FILE",
                "python -m dpmpbkit export-mjcf --spine 5 --offset -2 --shoe Soft-Pink --out robot.xml")
    params_option(p)
    robot_option(p, "--spine is the torso lean; the meshes stay in the installed myo_sim package, the "
                    "muscle-length controller is not in the file")
    p.add_argument("--spine", type=finite, default=0.0, help="spine pitch theta_s-p [deg]")
    p.add_argument("--offset", type=finite, default=0.0, help="ankle calibration offset theta^offset_a-p [deg]")
    p.add_argument("--elbow", type=finite, default=0.0, help="elbow pitch theta_e-p [deg]")
    p.add_argument("--shoe", help=of(f"the shoe, one of {shoes}", ("collect.shoe", val(lambda q: q.collect.shoe))))
    p.add_argument("--out", required=True, help="the MJCF file to write (.xml); an existing file only with --force")
    p.add_argument("--force", action="store_true", help="overwrite --out if it exists")


    p = command("claims", "the claims table over seeds (DVC's experiment queue) into metrics/claims.md",
                "python -m dpmpbkit claims --seeds 0 1 2 --jobs 2\n"
                "  python -m dpmpbkit claims --no-run --update-readme   # from the committed seed files",
                description="The paper's claims checked over several seeds. The workspace's own seed "
                "(params.yaml: seed) is read from metrics/ (the last make repro); every other seed is run "
                "as a DVC experiment (dvc exp run --queue -S seed=N) and its metric files are kept in "
                "metrics/seeds/seed-N/. Writes metrics/claims.md; the README only with --update-readme.")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="seeds of the table")
    p.add_argument("--jobs", type=int, default=1, help="seeds run in parallel (by the queue, or the sweep's executor)")
    from .sweep_executors import EXECUTORS

    p.add_argument("--executor", choices=["queue", *EXECUTORS], default="queue",
                   help="queue: DVC's experiment queue; local or ray: a sweep over the seed (python -m dpmpbkit "
                   "sweep), each seed in its own working copy, here or on Ray (--address)")
    p.add_argument("--address", help="with --executor ray: a running cluster's address (e.g. auto)")
    p.add_argument("--stages", nargs="+", metavar="STAGE",
                   help="run only these stages (and what they need) per seed, and keep only the metric files they "
                   "write; the seed's other files in metrics/seeds/seed-N/ stay (e.g. myoleg_push "
                   "myoleg_generalisation: E11 alone)")
    p.add_argument("--no-run", action="store_true",
                   help="run nothing: the other seeds from metrics/seeds/seed-N/ (committed)")
    p.add_argument("--update-readme", action="store_true", help="also write the table into README.md's claims block")
    p.add_argument("--workspace", action="store_true", help="only print the table of the workspace's metrics (one seed)")
    params_option(p)

    p = command("sweep", "an ablation: the pipeline (or some stages) per variant of params x seed, each in its own "
                "working copy, on this machine or a Ray cluster; metric files into metrics/ablations/NAME/",
                "python -m dpmpbkit sweep epochs -S control.n_epoch=2,4 --seeds 0 1 2 --stages push "
                "--report control/proposed/e_z_mean\n"
                "  python -m dpmpbkit sweep epochs -S control.n_epoch=2,4 --seeds 0 1 2 --stages push "
                "--executor ray --address auto",
                description="Each variant (one value of every -S key) x seed runs `dvc repro` of --stages (and "
                "what they need; every stage without) in its own copy of the project under "
                ".dvc/tmp/sweeps/NAME/. The metric files of the stages it ran land in "
                "metrics/ablations/NAME/<variant>/seed-<n>/ with manifest.json (the command, the variants, the "
                "report's values). A task whose code, params and seed did not change is not run again; a task "
                "that fails is named with its log, the others' files are kept (exit 1).")
    p.add_argument("name", help="the sweep's name: its folder under metrics/ablations/")
    p.add_argument("-S", "--set", dest="settings", action="append", default=[], metavar="KEY=V1,V2",
                   help="a params.yaml key (dotted) and its values, read as YAML; repeat for more keys")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="the seeds of every variant")
    p.add_argument("--stages", nargs="+", metavar="STAGE", help="run only these stages (and what they need)")
    p.add_argument("--report", nargs="+", metavar="REF", default=[],
                   help="the values the report's ablation table shows, as references into a seed's metric "
                   "files (e.g. control/proposed/e_z_mean)")
    p.add_argument("--executor", choices=list(EXECUTORS), default="local",
                   help="local: --jobs tasks at a time here; ray: Ray tasks (a local Ray, or --address)")
    p.add_argument("--jobs", type=int, default=2, help="tasks at a time (local), CPUs of a local Ray")
    p.add_argument("--address", help="with --executor ray: a running cluster's address (e.g. auto)")
    p.add_argument("--no-run-cache", action="store_true",
                   help="run every stage of a new working copy (by default a stage run before with the same "
                   "code, deps and params, by the project or another task, is restored from DVC's run-cache)")

    from .verify import SPREAD_RTOL

    p = command("verify", "compare this work tree's metrics and figures with the committed ones",
                "make repro && python -m dpmpbkit verify\n"
                "  python -m dpmpbkit verify --rtol 0.05   # also fail on any value moved by more than 5 %",
                description="Reproduction check after make repro: every value of metrics/*.json and "
                "metrics/curves/*.csv against git's committed version, the figures' bytes, and the claim "
                "verdicts. The last line says what to conclude: 'reproduced: byte-identical' (any x86-64 machine "
                "with AVX2 and FMA), 'reproduced: N values moved, no verdict changed' (another architecture), or "
                "'FAILED: ...' (status 1: a changed verdict, a missing or broken file, a value NaN on one side only; "
                f"with --rtol, a value moved beyond it, spreads over trials beyond {SPREAD_RTOL:g}).")
    p.add_argument("--rev", default="HEAD", help="the git revision holding the committed results")
    p.add_argument("--rtol", type=finite, default=None,
                   help="also fail on a value moved by more than this, relative (default: values may move)")
    params_option(p)

    p = command("bench", "benchmarks that print figures: sim (physics), control (the balance controller against "
                "the paper-style loop), ensemble (E9's ours: its models' ensemble), kernels, train, sweep (the "
                "local executor against a local Ray), pin (the pinned numerics against the host's own)",
                "python -m dpmpbkit bench control\n"
                "  python -m dpmpbkit bench control --rate 100   # E10: at 100 Hz, both horizons\n"
                "  python -m dpmpbkit bench sweep -S control_rate.trials=3,5 --seeds 0 1 --stages control_rate")
    p.add_argument("parts", nargs="*", default=["sim"], choices=["sim", "control", "ensemble", "kernels", "train", "sweep", "pin"],
                   help="what to measure")
    p.add_argument("--rate", type=finite, nargs="+", metavar="HZ",
                   help="with control: E10's control rates to measure (control_rate.periods_s, e.g. 5 15 50 100)")
    p.add_argument("-S", "--set", dest="settings", action="append", default=[], metavar="KEY=V1,V2",
                   help="with sweep: time this sweep instead (as the sweep command's -S), every stage run, once on "
                   "each executor")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="with sweep -S: the seeds of every variant")
    p.add_argument("--stages", nargs="+", metavar="STAGE", help="with sweep -S: only these stages (and what they need)")

    p = command("compile", "compile the numba kernels into their disk cache (make does this once)",
                "python -m dpmpbkit compile")
    params_option(p)
    return parser
