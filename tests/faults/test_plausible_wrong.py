"""Inputs that used to give a plausible wrong result or lose a file: a model driven at another
rate or body state than it learned, outputs that overwrite folders and files, params files
and metrics files that break without naming themselves, seeds past one 32-bit word."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

from conftest import PARAMS


def run(*args, cwd):
    out = subprocess.run([sys.executable, "-m", "dpmpbkit", *args], cwd=cwd, capture_output=True, text=True,
                         timeout=300)
    lines = [line for line in out.stderr.strip().splitlines() if line.strip()]
    return out.returncode, out.stdout, (lines[0] if len(lines) == 1 else out.stderr)


@pytest.fixture(scope="module")
def work(tmp_path_factory, params_dict):
    """A folder with params.yaml and two model files: one of E8's shoe x posture states at
    5 Hz, one trained at 100 Hz."""
    from dpmpbkit.model import DPMPB, TrainedModel
    from dpmpbkit.robot import ROBOT_NAME, STATE_LABELS, BodyState, N_STATE

    folder = tmp_path_factory.mktemp("plausible")
    (folder / "params.yaml").write_text(yaml.safe_dump(params_dict))
    states = [BodyState(0.0, 0.0, 0.0, "Hard-Bare"), BodyState(0.0, 0.0, -60.0, "Soft-Pink")]
    pb = np.array([[0.1, 0.2], [-0.3, 0.4]])
    for name, period in (("shoes.pt", PARAMS.robot.control_period_s), ("rate_100hz.pt", 0.01)):
        TrainedModel(DPMPB(N_STATE, 1, PARAMS.model), name, "proposed", True, pb, states, 0, PARAMS.train, {},
                     ROBOT_NAME, period, STATE_LABELS).save(folder / name)
    return folder


def test_a_model_of_another_control_rate_is_refused_naming_both(work):
    code, _, err = run("push", "--controller", "dpmpb", "--model", "rate_100hz.pt", "--pb-state", "0,0", "--quiet",
                       cwd=work)
    assert code == 2 and err.startswith("error: model file rate_100hz.pt was trained on humanoid at a control period "
                                        "of 0.01 s (100 Hz); this run drives humanoid at 0.2 s (5 Hz)"), err


def test_pb_state_takes_the_runs_shoe_and_elbow_or_refuses(work):
    from dpmpbkit.cli import controller_factory
    from dpmpbkit.robot import BodyState

    body = BodyState(0.0, 0.0, -60.0, "Soft-Pink")
    _, info = controller_factory(PARAMS, "dpmpb", body, model_path=work / "shoes.pt", pb_state_deg=(0.0, 0.0))
    assert info["pb"] == [-0.3, 0.4] and "Soft-Pink" in info["pb_source"] and "elbow -60" in info["pb_source"]
    for flags in (["--shoe", "Hard-White"], ["--elbow", "-60"]):  # an untrained shoe; Hard-Bare with the U posture
        code, _, err = run("push", "--controller", "dpmpb", "--model", "shoes.pt", "--pb-state", "0,0", *flags,
                           "--quiet", cwd=work)
        assert code == 2 and "is not a trained state of model 'shoes.pt'" in err, err


def test_push_out_an_existing_folder_stops_before_the_test(work):
    (work / "results").mkdir()
    code, _, err = run("push", "--out", "results", "--trials", "1", "--quiet", cwd=work)
    assert code == 2 and err == "error: --out results: is a folder (name the file to write)", err
    assert os.listdir(work / "results") == []


def test_export_mjcf_overwrites_only_with_force(work):
    (work / "mine.xml").write_text("keep me")
    code, _, err = run("export-mjcf", "--out", "mine.xml", cwd=work)
    assert code == 2 and "--out mine.xml: exists (pass --force to overwrite it)" in err, err
    assert (work / "mine.xml").read_text() == "keep me"
    code, _, err = run("export-mjcf", "--out", "mine.xml", "--force", cwd=work)
    assert code == 0 and (work / "mine.xml").read_text().startswith("<mujoco"), err


def test_a_params_file_with_a_binary_key_is_named(work):
    text = (work / "params.yaml").read_text() + "? !!binary aGVsbG8=\n: 1\n"
    (work / "binary.yaml").write_text(text)
    code, _, err = run("check-params", "--params", "binary.yaml", cwd=work)
    assert code == 2 and err.startswith("error: binary.yaml: b'hello': unknown key") and "not a bytes" in err, err


def test_seeds_past_one_word_are_refused_so_streams_never_overlap(work):
    from dpmpbkit.seeding import collect_stream, stream

    with pytest.raises(ValueError, match="seed 4294967296: must be in"):
        stream(2 ** 32, "push_trials", 0)
    with pytest.raises(ValueError, match="index -1"):
        collect_stream(0, 1, -1)
    code, _, err = run("push", "--seed", str(2 ** 32), "--quiet", cwd=work)
    assert code == 2 and "--seed 4294967296: must be in [0, 2**32)" in err, err
    code, _, err = run("claims", "--seeds", "0", str(2 ** 32), "--no-run", cwd=work)
    assert code == 2 and "--seeds 4294967296: must be in [0, 2**32)" in err, err


def test_verify_names_a_truncated_metrics_file_and_measures_against_the_committed_value(tmp_path):
    from dpmpbkit.verify import Change, verify

    (tmp_path / "metrics").mkdir()
    (tmp_path / "figures").mkdir()
    (tmp_path / "metrics" / "push.json").write_text(json.dumps({"E_z": 1.0}))
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run(git + ["init", "-q"], cwd=tmp_path, check=True)
    subprocess.run(git + ["add", "-A"], cwd=tmp_path, check=True)
    subprocess.run(git + ["commit", "-qm", "r"], cwd=tmp_path, check=True)
    (tmp_path / "metrics" / "push.json").write_text('{"E_z": 1.')
    with pytest.raises(RuntimeError, match=r"metrics/push.json: not a JSON metrics file"):
        verify(tmp_path)
    assert Change("x", 1.0, 1.1).relative == pytest.approx(0.1)
    assert Change("x", 1.1, 1.0).relative == pytest.approx(0.1 / 1.1)
