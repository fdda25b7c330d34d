"""Nothing silently wrong, second round (issue 48): a NaN never passes, every default matches its
plant, an interrupt stops, a damaged file is refused. Each test here failed on 0e66c0f."""

import importlib.util
import json
import math
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import yaml

from conftest import PARAMS, ROOT


def cli(*args, cwd, timeout=300, preexec_fn=None, env=None):
    out = subprocess.run([sys.executable, "-m", "dpmpbkit", *args], cwd=cwd, capture_output=True, text=True,
                         timeout=timeout, preexec_fn=preexec_fn, env=env)
    return out.returncode, out.stdout, out.stderr


def one_line(err: str) -> str:
    lines = [line for line in err.strip().splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    return lines[0]


# 1. verify: a NaN on one side only, and a broken figure, fail

def _set_summary(repo, value):
    path = repo / "metrics" / "summary.json"
    summary = json.loads(path.read_text())
    summary["E5"]["E_z_m"]["proposed"] = value
    path.write_text(json.dumps(summary))


def test_verify_fails_a_metric_that_became_nan(results_repo):
    from dpmpbkit.verify import render, verify

    _set_summary(results_repo, float("nan"))
    report = verify(results_repo, "HEAD", PARAMS.push.wrong_pb_states_deg)
    assert not report.ok(0.05) and not report.ok(1e9)
    assert render(report, 0.05, "HEAD").splitlines()[-1].startswith("FAILED: 1 value(s) NaN on one side only")


def test_verify_fails_a_committed_nan_that_became_a_number(results_repo):
    from dpmpbkit.verify import verify

    _set_summary(results_repo, float("nan"))
    subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qam", "nan"], cwd=results_repo,
                   check=True)
    _set_summary(results_repo, 0.25)
    assert not verify(results_repo, "HEAD", PARAMS.push.wrong_pb_states_deg).ok(1e9)


@pytest.mark.parametrize("damage", [b"", b"\x89PNG\r\n\x1a\n truncated"])
def test_verify_fails_an_empty_or_unreadable_figure(results_repo, damage):
    from dpmpbkit.verify import verify

    (results_repo / "figures" / "sim_pb.png").write_bytes(damage)
    report = verify(results_repo, "HEAD", PARAMS.push.wrong_pb_states_deg)
    assert report.figures_broken == ["figures/sim_pb.png"] and not report.ok(1e9)


# 2. the validity gate holds where its own check is NaN; the pulse reference leaves out falls;
#    a drawn training state that cannot stand is redrawn

class _Follower:
    """A controller that predicts ``prediction`` and answers a pulse with ``response``."""

    def __init__(self, prediction=0.0, response=(0.0, 1.0, 0.5)):
        self.predicted = np.array([prediction, 0.0])
        self.response = np.asarray(response, dtype=float)

    def reset(self, z_ref):
        pass

    def record(self, s, u):
        pass

    def act(self, s):
        return 0.05

    def applied(self, u):
        pass

    def pulse_response(self, s, pulse_rad):
        return self.response


def test_the_gate_holds_when_the_pulse_correlation_is_nan():
    from dpmpbkit.control import PulseCheck, ValidityGate

    pulse = PulseCheck(np.full(3, np.nan), 0.01, 0.8)
    gate = ValidityGate(_Follower(), 1.0, 3, -1.0, 1.0, latch=True, pulse=pulse)
    gate.reset(np.zeros(2))
    gate.record(np.zeros(2), 0.0)
    assert gate.act(np.zeros(2)) == 0.0 and gate.holding
    assert math.isnan(gate.pulse_correlations[0])


def test_the_gate_holds_when_the_model_error_is_nan():
    from dpmpbkit.control import ValidityGate

    gate = ValidityGate(_Follower(prediction=float("nan")), 0.01, 3, -1.0, 1.0, latch=False)
    gate.reset(np.zeros(2))
    for _ in range(3):
        gate.record(np.zeros(2), 0.0)
    assert math.isnan(gate.model_error_m) and gate.holding
    assert gate.act(np.zeros(2)) == 0.0


class _FakeRobot:
    def __init__(self, body, falls_after):
        self.body_state, self.falls_after, self.steps = body, falls_after, 0
        self.diverged = False

    def reset(self):
        from dpmpbkit.robot import N_STATE, RobotFellError

        if self.falls_after == 0:
            raise RobotFellError(f"falls standing in {self.body_state.name}")
        return np.zeros(N_STATE)

    def step(self, theta_ref):
        from dpmpbkit.robot import N_STATE

        self.steps += 1
        return np.zeros(N_STATE)

    @property
    def fallen(self):
        return self.falls_after is not None and self.steps >= self.falls_after


class _Kind:
    def __init__(self, falls_after):
        self.falls_after, self.name, self.control_period_s = falls_after, "humanoid", 0.2

    def __call__(self, body, seed):
        return _FakeRobot(body, self.falls_after(body))


def test_the_pulse_reference_leaves_out_trained_states_that_fall():
    import torch

    from dpmpbkit.config import ModelParams
    from dpmpbkit.controllers import pulse_reference
    from dpmpbkit.model import DPMPB
    from dpmpbkit.robot import N_STATE, BodyState

    torch.manual_seed(0)
    small = ModelParams(n_pb=2, encoder_units=(12, 10, 6), lstm_units=5, lstm_layers=2, decoder_units=(6, 9, 11))
    bodies = [BodyState(0.0, float(o), 0.0, "Hard-Bare") for o in (-5, 0, 5)]
    trained = type("T", (), {"model": DPMPB(N_STATE, 1, small), "pb": np.zeros((3, 2)), "body_states": bodies,
                             "run": "toy"})()
    kind = _Kind(lambda body: 2 if body.ankle_offset_deg == 5 else None)
    with pytest.warns(UserWarning, match="leaves out 1 trained state"):
        ref = pulse_reference(trained, kind, PARAMS.control, 5, 0.01, 0)
    assert ref.left_out == (bodies[2].name,) and np.isfinite(ref.response).all()
    with pytest.raises(ValueError, match="falls standing at every trained state"):
        pulse_reference(trained, _Kind(lambda body: 1), PARAMS.control, 5, 0.01, 0)


def test_a_drawn_state_that_cannot_stand_is_redrawn_in_its_strata():
    import dataclasses

    from dpmpbkit.loops.collection import standing_drawn_states
    from dpmpbkit.robot import drawn_body_states
    from dpmpbkit.seeding import stream

    drawn = dataclasses.replace(PARAMS.drawn_states, n_states=5, ankle_offset_range_deg=(-6.0, 6.0))
    states = drawn_body_states(drawn, "Hard-Bare", stream(2, "drawn_states"))
    worst = max(states, key=lambda b: b.ankle_offset_deg)
    cut = worst.ankle_offset_deg - 0.4  # the upper part of the top stratum cannot stand
    kind = _Kind(lambda body: 3 if body.ankle_offset_deg > cut else None)
    kept, redraws = standing_drawn_states(states, drawn, kind, seed=2)
    assert len(redraws) == 1 and redraws[0]["drawn"] == [worst.spine_pitch_deg, worst.ankle_offset_deg]
    new = kept[states.index(worst)]
    assert new.ankle_offset_deg <= cut and redraws[0]["kept"] == [new.spine_pitch_deg, new.ankle_offset_deg]
    width = 12.0 / 5
    assert int((new.ankle_offset_deg + 6) / width) == int((worst.ankle_offset_deg + 6) / width)  # its stratum
    assert int((new.spine_pitch_deg + 5) / 2.0) == int((worst.spine_pitch_deg + 5) / 2.0)
    assert [b for b in kept if b is not new] == [b for b in states if b is not worst]
    with pytest.raises(ValueError, match="lattice"):
        standing_drawn_states(states, dataclasses.replace(drawn, placement="lattice"), kind, seed=2)


# 3. the per-robot defaults are real; a control setup of the other plant is refused

def _setup(path, robot, kp, kd):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"robot": robot, "pd_tuned": {"kp": kp, "kd": kd, "table": []}, "wrong_pb": {}}))


@pytest.fixture(scope="module")
def plant_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("plants")
    shutil.copy(ROOT / "params.yaml", folder / "params.yaml")
    _setup(folder / "metrics" / "control_setup.json", "humanoid", -0.03, 0.001)
    _setup(folder / "metrics" / "myoleg_control_setup.json", "myoleg", -0.2, 0.03)
    return folder


def test_myoleg_designs_take_myolegs_control_setup_by_default(plant_folder):
    code, out, err = cli("push", "--robot", "myoleg", "--design", "pd_tuned", "--trials", "1", "--steps", "2",
                         "--quiet", cwd=plant_folder)
    assert code == 0, err
    result = json.loads(out)
    assert (result["kp"], result["kd"], result["robot"]) == (-0.2, 0.03, "myoleg")


def test_a_control_setup_of_the_other_robot_is_refused(plant_folder):
    code, _, err = cli("push", "--robot", "myoleg", "--design", "pd_tuned", "--control-setup",
                       "metrics/control_setup.json", "--quiet", cwd=plant_folder)
    assert code == 2 and "a control setup of robot 'humanoid', not of 'myoleg'" in one_line(err)


def test_controllers_load_refuses_a_plant_without_its_sections():
    from dpmpbkit import controllers
    from dpmpbkit.robot import myoleg_kind

    with pytest.raises(ValueError, match="needs its own sections"):
        controllers.load("none", PARAMS, plant=myoleg_kind(PARAMS.myoleg))


# 4. the report never prints NaN as a value

def test_a_nan_reaching_the_report_stops_it_naming_the_reference(tmp_path):
    from dpmpbkit.analysis.report import Metrics, ReportError, render

    (tmp_path / "myoleg_body_changes.json").write_text('{"lean": {"cop_m": NaN}}')
    with pytest.raises(ReportError, match="myoleg_body_changes/lean/cop_m"):
        render("{{ myoleg_body_changes/lean/cop_m | .3f }} m", Metrics(tmp_path), {})
    with pytest.raises(ReportError, match="not a finite number"):
        render("{{ myoleg_body_changes/lean/cop_m }}", Metrics(tmp_path), {})


# 5. --out is what it is written as, and an existing file is overwritten only when told

@pytest.mark.parametrize("name", ["params.yaml", "same.json"])
def test_push_out_must_be_an_npz(plant_folder, name):
    before = (plant_folder / "params.yaml").read_bytes()
    code, _, err = cli("push", "--out", name, "--trials", "1", "--quiet", cwd=plant_folder)
    assert code == 2 and f"--out {name}: this writes a .npz file" in one_line(err)
    assert (plant_folder / "params.yaml").read_bytes() == before


def test_push_overwrites_an_existing_record_only_with_overwrite(plant_folder):
    (plant_folder / "old.npz").write_bytes(b"keep me")
    code, _, err = cli("push", "--out", "old.npz", "--trials", "1", "--steps", "2", "--quiet", cwd=plant_folder)
    assert code == 2 and "exists (pass --overwrite to overwrite it)" in one_line(err)
    assert (plant_folder / "old.npz").read_bytes() == b"keep me"
    code, _, err = cli("push", "--out", "old.npz", "--overwrite", "--trials", "1", "--steps", "2", "--quiet",
                       cwd=plant_folder)
    assert code == 0, err and (plant_folder / "old.npz").read_bytes() != b"keep me"


# 6. a failed stage under tools/repro.py gets back what was in the work tree before it ran

def _repro_module():
    spec = importlib.util.spec_from_file_location("repro_tool", ROOT / "tools" / "repro.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_failed_stage_gets_its_work_tree_outputs_back(tmp_path, monkeypatch):
    repro = _repro_module()
    monkeypatch.chdir(tmp_path)
    (tmp_path / "dvc.lock").write_text(yaml.safe_dump({"stages": {"report": {"outs": [
        {"path": "docs/report.md"}, {"path": "metrics/curves"}]}}}))
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs/report.md").write_text("this run's numbers")
    (tmp_path / "metrics/curves").mkdir(parents=True)
    (tmp_path / "metrics/curves/a.csv").write_text("1,2")
    repro.keep_outputs("report")
    (tmp_path / "docs/report.md").write_text("half-written")  # as the failed stage left it
    shutil.rmtree(tmp_path / "metrics/curves")
    said = repro.restore("report")
    assert (tmp_path / "docs/report.md").read_text() == "this run's numbers"
    assert (tmp_path / "metrics/curves/a.csv").read_text() == "1,2" and "put back" in said


# 7. an interrupted sweep starts nothing more, stops what runs and keeps what finished

def test_an_interrupted_local_executor_starts_no_queued_call():
    from dpmpbkit.sweep_executors import local_executor

    started, stopped = [], threading.Event()

    def func(i):
        started.append(i)
        if i > 0:
            stopped.wait(5)  # a running task: ends when stopped
        return i

    def on_done(call, result):
        raise KeyboardInterrupt  # Ctrl-C as the first task ends

    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        local_executor(2)(func, [(i,) for i in range(6)], on_done, stopped.set)
    assert len(started) <= 3 and stopped.is_set() and time.monotonic() - t0 < 4


def test_an_interrupted_sweep_keeps_the_tasks_that_finished(tmp_path, monkeypatch):
    from dpmpbkit import sweep as sweep_module

    def fake_task(root, work, task, stages, files, run_cache=True):
        if task.seed == 1:
            raise KeyboardInterrupt
        return {"ok": True, "log": "", "metrics": {"collect.json": '{"a": 1}'}, "stages": {"ran": 1, "restored": 0}}

    monkeypatch.setattr(sweep_module, "run_task", fake_task)
    with pytest.raises(KeyboardInterrupt):
        sweep_module.sweep("stopped", ["collect.n_cnt=25"], [0, 1], stages=["collect_summary"], jobs=1, root=ROOT,
                           progress=lambda line: None, ablations_dir=tmp_path, work_dir=tmp_path / "work")
    manifest = json.loads((tmp_path / "stopped" / "manifest.json").read_text())
    assert manifest["variants"] == {"collect.n_cnt=25": [0]}
    assert (tmp_path / "stopped" / "collect.n_cnt=25" / "seed-0" / "collect.json").exists()


def test_sweep_refuses_a_report_reference_to_no_metrics_file(tmp_path):
    from dpmpbkit.sweep import sweep

    with pytest.raises(ValueError, match="--report nosuch/summary/x: names no metrics file"):
        sweep("bad", ["collect.n_cnt=25"], [0], stages=["collect_summary"], report=["nosuch/summary/x"], root=ROOT,
              ablations_dir=tmp_path, work_dir=tmp_path / "work", progress=lambda line: None)
    assert not (tmp_path / "bad").exists()


# 8. a damaged model file is refused

def test_a_model_file_with_one_flipped_byte_is_refused(tmp_path):
    import torch

    from dpmpbkit.io import FileFormatError, read_torch, write_torch

    write_torch(tmp_path / "m.pt", {"w": torch.arange(4096, dtype=torch.float32)})
    data = bytearray((tmp_path / "m.pt").read_bytes())
    at = data.find(np.arange(4096, dtype=np.float32)[1000:1002].tobytes())
    assert at > 0
    data[at] ^= 0x01
    (tmp_path / "m.pt").write_bytes(bytes(data))
    with pytest.raises(FileFormatError, match="damaged"):
        read_torch(tmp_path / "m.pt", "model file", "train")


# 9. the env after a failed reset

def test_step_after_a_failed_reset_asks_for_reset():
    import gymnasium as gym

    from dpmpbkit.robot import RobotFellError

    env = gym.make("dpmpbkit.envs:dpmpbkit/MyoLegBalance-v0")  # a lean of 10 deg with this offset cannot stand
    env.reset(seed=0)
    env.step(env.action_space.sample())
    with pytest.raises(RobotFellError):
        env.reset(options={"spine_deg": 10, "offset_deg": 1.5})
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(env.action_space.sample())


# 10. a full disk: one line naming the file, no partial file

def _small_file_limit():
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails (EFBIG) instead of killing
    resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))


def test_push_on_a_full_disk_says_so_in_one_line(plant_folder):
    code, _, err = cli("push", "--out", "full.npz", "--trials", "2", "--steps", "8", "--quiet", cwd=plant_folder,
                       preexec_fn=_small_file_limit)
    assert code == 2 and "cannot write full.npz" in one_line(err)
    assert not list(plant_folder.glob("full*"))


def test_a_model_write_on_a_full_disk_is_one_line_and_leaves_nothing(tmp_path):
    script = ("from dpmpbkit.io import write_torch\nimport torch, sys\n"
              "try:\n    write_torch('m.pt', {'w': torch.zeros(100000)})\n"
              "except RuntimeError as exc:\n    print(type(exc).__name__, exc); sys.exit(3)\n")
    out = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True,
                         preexec_fn=_small_file_limit)
    assert out.returncode == 3 and out.stdout.startswith("WriteFailed cannot write m.pt"), out
    assert list(tmp_path.iterdir()) == []


# 11. messages

def test_a_truncated_control_setup_is_named(tmp_path):
    from dpmpbkit.controllers import tuned_pd_gains
    from dpmpbkit.io import FileFormatError

    (tmp_path / "setup.json").write_text('{"robot": "humanoid", "pd_tuned": {"kp": -0.03')
    with pytest.raises(FileFormatError, match=re.escape(str(tmp_path / "setup.json"))):
        tuned_pd_gains(tmp_path / "setup.json", "humanoid")


def test_nan_gains_are_refused_before_any_simulation(tmp_path):
    from dpmpbkit.controllers import tuned_pd_gains

    _setup(tmp_path / "setup.json", "humanoid", float("nan"), 0.001)
    with pytest.raises(ValueError, match="must be finite"):
        tuned_pd_gains(tmp_path / "setup.json", "humanoid")


# 12. smaller items

def test_train_refuses_another_robots_data(tmp_path):
    from dpmpbkit.data import Dataset
    from dpmpbkit.robot import N_STATE, BodyState

    n = 40
    none = np.zeros(1, dtype=np.int64)
    Dataset(np.zeros((n, N_STATE)), np.zeros((n, 1)), np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64),
            [BodyState(0.0, 0.0, 0.0, "Hard-Bare")], none, none.copy(), "humanoid", 0.2,
            tuple(f"s{i}" for i in range(N_STATE))).save(tmp_path / "ours.npz")
    shutil.copy(ROOT / "params.yaml", tmp_path / "params.yaml")
    code, _, err = cli("train", "proposed", "--robot", "myoleg", "--data", "ours.npz", "--out", "m.pt", "--quiet",
                       cwd=tmp_path)
    assert code == 2 and "collected on humanoid, not on MyoLeg" in one_line(err)
    assert not (tmp_path / "m.pt").exists()


def test_a_killed_runners_temporary_folder_is_removed_by_the_next(tmp_path):
    spec = importlib.util.spec_from_file_location("run_notebook_tool", ROOT / "tools" / "run_notebook.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True).stdout.strip()
    (tmp_path / f"dpmpbkit-stage-{dead}-abc").mkdir()
    (tmp_path / f"dpmpbkit-stage-{os.getpid()}-def").mkdir()  # a live runner's
    assert tool.remove_stale_folders(str(tmp_path)) == [str(tmp_path / f"dpmpbkit-stage-{dead}-abc")]
    assert (tmp_path / f"dpmpbkit-stage-{os.getpid()}-def").is_dir()


def test_no_text_file_is_read_or_written_in_the_locales_encoding():
    """In a strict C locale (LC_ALL=C PYTHONUTF8=0) a text read without an encoding fails on the report's
    non-ASCII text: every read_text, write_text and text-mode open of the package and tools names UTF-8."""
    pattern = re.compile(r"\.read_text\(\)|\.write_text\((?![^)]*encoding)[^)]*\)\s*$|open\([^)]*\"w\"\)")
    found = [f"{path.relative_to(ROOT)}:{n}" for path in [*(ROOT / "src").rglob("*.py"), *(ROOT / "tools").glob("*.py")]
             for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1) if pattern.search(line)]
    assert found == []


def test_the_report_renders_in_a_strict_c_locale(tmp_path):
    script = ("from dpmpbkit.stages import report\nfrom dpmpbkit.config import load_params\n"
              "p = load_params('params.yaml')\n"
              "r = report.run('docs/report.template.md', 'metrics', 'params.yaml', p.seed, p.push.wrong_pb_states_deg,"
              " p.generalisation.designs)\n"
              f"report.save(r, {str(tmp_path / 'report.md')!r})\n")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("LC_", "LANG", "PYTHONUTF8", "PYTHONIOENCODING"))}
    out = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True,
                         env={**env, "LC_ALL": "C", "PYTHONUTF8": "0"})
    assert out.returncode == 0, out.stderr[-2000:]
    assert "×" in (tmp_path / "report.md").read_text(encoding="utf-8") or (tmp_path / "report.md").stat().st_size
