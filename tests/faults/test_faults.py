"""Bad input and simulator faults, tried as a user would: every one ends in one line
``error: ...`` and a non-zero status before any output file appears, and a diverged
simulation is always a fall."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml

from conftest import PARAMS, ROOT, push_with, standing


def run(*args, cwd, timeout=300):
    out = subprocess.run([sys.executable, "-m", "dpmpbkit", *args], cwd=cwd, capture_output=True, text=True,
                         timeout=timeout)
    return out.returncode, out.stdout, out.stderr


def one_line_error(err: str) -> str:
    lines = [line for line in err.strip().splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture(scope="module")
def work(tmp_path_factory, params_dict):
    folder = tmp_path_factory.mktemp("faults")
    (folder / "params.yaml").write_text(yaml.safe_dump(params_dict))
    return folder


@pytest.mark.parametrize("flags, says", [
    (["--force", "-5"], "--force -5.0: must be >= 0 (the rule of push.force_n)"),
    (["--force", "nan"], "--force nan: must be finite"),
    (["--force", "inf"], "--force inf: must be finite"),
    (["--trials", "0"], "--trials 0: must be >= 1"),
    (["--steps", "0"], "--steps 0: must be >= 1"),
    (["--duration", "0"], "--duration 0.0: must be > 0"),
    (["--c-u", "-1"], "--c-u -1.0: must be >= 0"),
    (["--online-epochs", "0"], "--online-epochs 0: must be >= 1 (the rule of online.n_epoch)"),
    (["--control-epochs", "0"], "--control-epochs 0: must be >= 1 (the rule of control.n_epoch)"),
    (["--kp", "nan", "--kd", "0", "--controller", "pd"], "--kp: must be a finite number"),
    (["--pb-state", "0,nan", "--controller", "dpmpb", "--model", "m.pt"], "two finite numbers"),
    (["--spine", "50"], "spine pitch 50 deg (must be in"),
    (["--offset", "-20"], "ankle offset -20 deg"),
    (["--shoe", "Flip-Flop"], "--shoe Flip-Flop: unknown shoe"),
    (["--link", "head"], "--link head: no such link"),
    (["--out", "no/such/folder/rec.npz"], "cannot write there"),
    (["--controller", "dpmpb", "--model", "missing.pt", "--pb-online"], "model file missing.pt does not exist"),
    (["--controller", "pd", "--kp", "0.01"], "needs both --kp and --kd"),
    (["--design", "best"], "--design best: unknown design; choose one of none, pd_tuned, "),
    (["--design", "ours", "--model", "m.pt"], "--design ours is a whole controller: leave out --model"),
    (["--design", "ours"], "data/models/ours.pt does not exist"),
])
def test_bad_push_options_are_one_line_errors_and_write_nothing(work, flags, says):
    before = set(os.listdir(work))
    code, out, err = run("push", *flags, "--out", "rec.npz", "--quiet", cwd=work) if "--out" not in flags else \
        run("push", *flags, "--quiet", cwd=work)
    assert code == 2, err
    assert says in one_line_error(err)
    assert set(os.listdir(work)) == before  # no output file, no MUJOCO_LOG.TXT


@pytest.mark.parametrize("args, says", [
    (["sweep", "--rate", "100"], "--rate goes with bench control"),
    (["control", "-S", "control.n_epoch=2,4"], "-S with bench sweep"),
    (["sweep", "-S", "control.no_such_key=1,2"], "-S control.no_such_key: params.yaml has no control.no_such_key"),
    (["sweep", "-S", "control.n_epoch"], "-S control.n_epoch: expected key=value"),
])
def test_bad_bench_options_are_one_line_errors_before_any_work(work, args, says):
    before = set(os.listdir(work))
    code, _, err = run("bench", *args, cwd=work)
    assert code == 2, err
    assert says in one_line_error(err)
    assert set(os.listdir(work)) == before  # nothing measured, no metrics/bench.json


def test_a_reader_that_goes_away_ends_the_command_without_a_traceback(work):
    proc = subprocess.Popen([sys.executable, "-m", "dpmpbkit", "check-params"], cwd=work, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    proc.stdout.close()  # as `python -m dpmpbkit push ... | head -1` does once head has its line
    err = proc.stderr.read()
    assert proc.wait(timeout=120) == 141 and "Traceback" not in err, err


def test_a_yaml_syntax_error_names_file_line_and_column(work):
    (work / "broken.yaml").write_text("seed: 0\nrobot:\n  timestep_s: [0.002\n")
    code, _, err = run("check-params", "--params", "broken.yaml", cwd=work)
    line = one_line_error(err)
    assert code == 2 and line.startswith("error: broken.yaml:") and line.count(":") >= 4, line


@pytest.mark.parametrize("content, why", [(os.urandom(4000), "not a dpmpbkit model file"),
                                          (b"", "not a dpmpbkit model file")])
def test_a_corrupt_model_file_is_named(work, content, why):
    (work / "bad.pt").write_bytes(content)
    code, _, err = run("push", "--controller", "dpmpb", "--model", "bad.pt", "--pb-state", "0,0", "--quiet",
                       cwd=work)
    line = one_line_error(err)
    assert code == 2 and "bad.pt" in line and why in line, line


def test_a_truncated_model_file_and_a_foreign_one_are_named(work, tmp_path):
    import torch

    from conftest import PARAMS as P
    from dpmpbkit.model import DPMPB, TrainedModel
    from dpmpbkit.robot import ROBOT_NAME, STATE_LABELS, BodyState

    model = DPMPB(26, 1, P.model)
    TrainedModel(model, "x", "proposed", True, np.zeros((1, P.model.n_pb)), [BodyState(0.0, 0.0, 0.0, "Hard-Bare")],
                 0, P.train, {}, ROBOT_NAME, P.robot.control_period_s, STATE_LABELS).save(work / "good.pt")
    data = (work / "good.pt").read_bytes()
    (work / "cut.pt").write_bytes(data[: len(data) // 2])
    torch.save({"weights": torch.zeros(3)}, work / "other.pt")
    for name, why in (("cut.pt", "not a dpmpbkit model"), ("other.pt", "format version")):
        code, _, err = run("push", "--controller", "dpmpb", "--model", name, "--pb-state", "0,0", "--quiet",
                           cwd=work)
        line = one_line_error(err)
        assert code == 2 and name in line and why in line, line
    assert TrainedModel.load(work / "good.pt").pb.shape == (1, P.model.n_pb)


def test_a_model_file_cannot_run_code_on_load(work):
    import pickle

    class Evil:
        def __reduce__(self):
            return (os.system, ("touch PWNED",))

    import torch

    torch.save({"format_version": 1, "x": Evil()}, work / "evil.pt", pickle_module=pickle)
    code, _, err = run("push", "--controller", "dpmpb", "--model", "evil.pt", "--pb-state", "0,0", "--quiet",
                       cwd=work)
    assert code == 2 and "evil.pt" in one_line_error(err)
    assert not (work / "PWNED").exists()


@pytest.mark.parametrize("content", [os.urandom(3000), b"PK\x03\x04 truncated"])
def test_a_corrupt_data_file_is_named(work, content):
    (work / "bad.npz").write_bytes(content)
    code, _, err = run("train", "proposed", "--data", "bad.npz", "--out", "m.pt", "--quiet", cwd=work)
    line = one_line_error(err)
    assert code == 2 and "bad.npz: not a dpmpbkit data file" in line, line
    assert not (work / "m.pt").exists()


def test_a_data_file_of_the_wrong_shape_is_named(work):
    np.savez(work / "wrong.npz", s=np.zeros((5, 26)), u=np.zeros(5))
    code, _, err = run("train", "proposed", "--data", "wrong.npz", "--out", "m.pt", "--quiet", cwd=work)
    line = one_line_error(err)
    assert code == 2 and "wrong.npz: not a dpmpbkit data file (no array" in line, line


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupting_a_run_exits_with_one_line_and_leaves_no_file(work, sig, status):
    out = f"long_{status}.npz"
    # 20 000 trials take far longer than the test waits: the signal always arrives inside them
    # As from a terminal: a job started in the background of a script inherits SIGINT ignored
    # (POSIX), and Python then never raises KeyboardInterrupt; give the child the default.
    proc = subprocess.Popen([sys.executable, "-m", "dpmpbkit", "push", "--trials", "20000", "--out", out, "--quiet"],
                            cwd=work, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(6)  # past the imports, inside the trials
    assert proc.poll() is None, "the run ended before the signal"
    proc.send_signal(sig)
    try:
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == status, err
    assert "interrupted" in one_line_error(err) or "terminated" in one_line_error(err)
    assert not (work / out).exists() and not list(work.glob("*.tmp"))


def test_a_diverged_simulation_is_a_fall_never_a_good_trial(work):
    from dpmpbkit.analysis.metrics import push_metrics
    from dpmpbkit.control import HoldController
    from dpmpbkit.robot import TENSION

    rec = push_with(PARAMS, standing(), HoldController, 1e9, trials=2, steps=5, seed=0)
    m = push_metrics(rec, TENSION)
    assert m["falls"] == 2 and m["diverged"] == 2 and rec.diverged.all()
    assert m["E_z"] == pytest.approx(5 * 0.14)  # every step from the divergence counts the ZMP bound
    assert not (ROOT / "MUJOCO_LOG.TXT").exists() and not (work / "MUJOCO_LOG.TXT").exists()
    ok = push_with(PARAMS, standing(), HoldController, 30.0, trials=1, steps=5, seed=0)
    assert ok.falls == 0 and not ok.diverged.any()


def test_a_diverging_collection_is_a_reset_counted_apart(monkeypatch):
    import dataclasses

    from dpmpbkit.loops import collection
    from dpmpbkit.robot import Humanoid, sim_body_states

    class Blown(Humanoid):
        """Pushed with 1e9 N at the 4th control step after every stand-up."""

        def reset(self):
            self.steps_since_reset = 0
            return super().reset()

        def step(self, theta_ref):
            self.steps_since_reset += 1
            if self.steps_since_reset == 4:
                self.schedule_push(1e9, 0.2)
            return super().step(theta_ref)

    from dpmpbkit.config import COLLECTION_METHODS
    from dpmpbkit.robot import humanoid_kind
    from dpmpbkit.seeding import collection_key

    p = dataclasses.replace(PARAMS, robot=dataclasses.replace(PARAMS.robot, settle_s=0.5),
                            collect=dataclasses.replace(PARAMS.collect, steps_per_state=10, spine_pitch_deg=(0.0,),
                                                        ankle_offset_deg=(0.0,)))
    kind = dataclasses.replace(humanoid_kind(p.robot, p.shoes), make=lambda body, seed: Blown(p.robot, p.shoes, body, seed))
    ds = collection.collect("proposed", sim_body_states(p.collect), kind, p.collect, p.seed,
                            collection_key(COLLECTION_METHODS.index("proposed"), "sim"), progress=False)
    assert ds.diverged.tolist() == [2] and ds.falls.tolist() == [0]  # steps 4 and 8 blow up; reset each time
    assert len(np.unique(ds.segment)) == 3 and np.isfinite(ds.s).all()
    assert not ds.transition_mask()[[3, 7]].any()  # no kept transition crosses a reset
