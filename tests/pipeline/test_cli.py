"""The command line runs the same functions as the notebooks, end to end on tiny params."""

import json
import subprocess
import sys

import pytest
import yaml

from dpmpbkit.analysis.metrics import push_metrics
from dpmpbkit.cli import main
from dpmpbkit.loops import PushRecord
from dpmpbkit.robot import TENSION


def run(*args, cwd):
    out = subprocess.run([sys.executable, "-m", "dpmpbkit", *args], cwd=cwd, capture_output=True, text=True)
    return out.returncode, out.stdout, out.stderr


@pytest.fixture(scope="module")
def tiny(params_dict, tmp_path_factory):
    work = tmp_path_factory.mktemp("cli")
    data = dict(params_dict)
    data["robot"] = dict(data["robot"], settle_s=0.5)
    data["collect"] = dict(data["collect"], steps_per_state=12, spine_pitch_deg=[0.0], ankle_offset_deg=[0.0, 5.0])
    data["train"] = dict(data["train"], epochs=1, sequence_length=4, window_stride=2, holdout_block=4)
    data["train_runs"] = {k: dict(v, open_loop_steps=2) if v["data"] == "drawn" else v for k, v in data["train_runs"].items()}
    data["control"] = dict(data["control"], n_epoch=1, n_step=3)
    (work / "params.yaml").write_text(yaml.safe_dump(data))
    assert run("collect", "proposed", "--out", "d.npz", "--quiet", cwd=work)[0] == 0
    code, out, err = run("train", "proposed", "--data", "d.npz", "--out", "m.pt", "--quiet", cwd=work)
    assert code == 0, err
    assert {"mse_1step", "mse_6step"} <= set(json.loads(out))
    return work


def test_help_lists_the_subcommands(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    text = capsys.readouterr().out
    for sub in ("check-params", "collect", "train", "push", "bench"):
        assert sub in text


def test_push_with_the_dpmpb_controller_prints_metrics_from_the_saved_trajectories(tiny):
    code, out, err = run("push", "--controller", "dpmpb", "--model", "m.pt", "--pb-state", "0,5", "--offset", "5",
                         "--trials", "2", "--steps", "3", "--force", "10", "--out", "rec.npz", "--quiet", cwd=tiny)
    assert code == 0, err
    result = json.loads(out)
    assert result["controller"] == "dpmpb" and result["pb_source"] == "trained p of spine +0°, offset +5°, Hard-Bare"
    again = push_metrics(PushRecord.load(tiny / "rec.npz"), TENSION)
    assert result["E_z"] == pytest.approx(again["E_z"]) and result["falls"] == again["falls"]


def test_several_model_files_are_an_ensemble_each_with_its_own_p(tiny):
    code, _, err = run("train", "proposed_nopb", "--data", "d.npz", "--out", "m2.pt", "--quiet", cwd=tiny)
    assert code == 0, err
    code, out, err = run("push", "--controller", "dpmpb", "--model", "m.pt", "m2.pt", "--pb-state", "0,5",
                         "--offset", "5", "--trials", "1", "--steps", "3", "--force", "10", "--quiet", cwd=tiny)
    assert code == 0, err
    result = json.loads(out)
    assert result["model"] == ["m.pt", "m2.pt"] and len(result["pb"]) == 2 and result["pb"][1] == [0.0, 0.0]
    (tiny / "other.yaml").write_text((tiny / "params.yaml").read_text().replace("seed: 0", "seed: 1"))
    assert run("collect", "proposed", "--params", "other.yaml", "--out", "d_other.npz", "--quiet", cwd=tiny)[0] == 0
    assert run("train", "proposed", "--data", "d_other.npz", "--out", "m_other.pt", "--quiet", cwd=tiny)[0] == 0
    code, _, err = run("push", "--controller", "dpmpb", "--model", "m.pt", "m_other.pt", "--pb-online", cwd=tiny)
    assert code == 2 and "must be trained on the same data" in err


def test_bad_controller_arguments_are_clear_errors(tiny):
    code, _, err = run("push", "--controller", "pd", "--kp", "0.01", cwd=tiny)
    assert code == 2 and "--kd" in err
    code, _, err = run("push", "--controller", "dpmpb", "--model", "m.pt", "--pb-state", "5,5", cwd=tiny)
    assert code == 2 and "is not a trained state of model" in err
    code, _, err = run("push", "--controller", "dpmpb", "--model", "missing.pt", "--pb-online", cwd=tiny)
    assert code == 2 and "does not exist" in err
    code, _, err = run("push", "--controller", "dpmpb", "--model", "m.pt", "--pb-state", "0,5", "--pb-prior", "0.1",
                       cwd=tiny)
    assert code == 2 and "--pb-prior 0.1: a prior on online p needs --pb-online" in err
    code, _, err = run("push", "--controller", "dpmpb", "--model", "m.pt", "--pb-online", "--pb-prior", "-1", cwd=tiny)
    assert code == 2 and "--pb-prior -1.0: must be >= 0" in err
    code, _, err = run("push", "--controller", "dpmpb", "--model", "m.pt", "--pb-online", "--pb-prior", "0.1", cwd=tiny)
    assert code == 2 and "more trained body states than PB dimensions" in err  # m.pt knows 2 states, p is 2-D
    code, _, err = run("push", "--shoe", "Flip-Flop", cwd=tiny)
    assert code == 2 and "Flip-Flop" in err


def test_the_ensemble_benchmark_names_the_pipeline_files_it_lacks(tiny):
    code, _, err = run("bench", "ensemble", cwd=tiny)
    assert code == 2 and "data/models/ours_member1.pt" in err and "make repro" in err


def test_a_cold_numba_cache_is_announced_in_one_line(tmp_path, monkeypatch):
    import importlib.util
    import types

    from dpmpbkit.cli import compile_notice

    for name in ("kernels", "loss"):
        (tmp_path / f"{name}.py").write_text("")
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda module: types.SimpleNamespace(origin=str(tmp_path / f"{module.rsplit('.', 1)[1]}.py")))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    notice = compile_notice()
    assert notice and "\n" not in notice and "python -m dpmpbkit compile" in notice
    (tmp_path / "__pycache__").mkdir()
    for name in ("kernels", "loss"):
        (tmp_path / "__pycache__" / f"{name}._f-1.py311.nbi").write_text("")
    assert compile_notice() is None


def test_train_push_and_render_on_myoleg_from_the_command_line(params_dict, tmp_path):
    """E11 from the command line: a model trained with `train --robot myoleg` on MyoLeg's data
    drives MyoLeg in `push` and `render` (myoleg_study's push: its torso link, its force); our
    humanoid refuses it by name; what MyoLeg cannot be is one line, status 2, nothing written."""
    data = dict(params_dict)
    s = data["myoleg_study"]
    data["myoleg_study"] = dict(s, train_epochs=1, collect=dict(s["collect"], steps_per_state=14, spine_pitch_deg=[0.0],
                                                                 ankle_offset_deg=[0.0, 1.0]),
                                push=dict(s["push"], steps=2, standing_steps=2))
    data["train"] = dict(data["train"], sequence_length=4, window_stride=2, holdout_block=4)
    data["train_runs"] = {k: dict(v, open_loop_steps=2) if v["data"] == "drawn" else v for k, v in data["train_runs"].items()}
    data["control"] = dict(data["control"], n_epoch=1, n_step=3)
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(data))
    assert run("collect", "proposed", "--robot", "myoleg", "--out", "m.npz", "--quiet", cwd=tmp_path)[0] == 0
    code, _, err = run("train", "proposed", "--robot", "myoleg", "--data", "m.npz", "--out", "m.pt", "--quiet",
                       cwd=tmp_path)
    assert code == 0, err
    code, out, err = run("push", "--robot", "myoleg", "--controller", "dpmpb", "--model", "m.pt", "--pb-state", "0,1",
                         "--offset", "1", "--trials", "1", "--quiet", cwd=tmp_path)
    assert code == 0, err
    printed = json.loads(out)
    assert printed["robot"] == "myoleg" and printed["link"] == "torso" and printed["force_n"] == s["push"]["force_n"]
    assert printed["body_state"] == "spine+0_offset+1_Barefoot" and printed["falls"] == 0
    code, out, err = run("render", "--robot", "myoleg", "--out", "clip.gif", cwd=tmp_path)
    assert code == 0, err
    assert (tmp_path / "clip.gif").read_bytes()[:6] == b"GIF89a" and json.loads(out)["frames"] > 5
    code, _, err = run("push", "--controller", "dpmpb", "--model", "m.pt", "--pb-state", "0,0", "--trials", "1",
                       cwd=tmp_path)
    assert code == 2 and "myoleg" in err and "humanoid" in err
    for flags, says in ((["--spine", "20"], "torso lean 20 deg"), (["--link", "chest"], "--link chest: no such link"),
                        (["--shoe", "Hard-Bare"], "MyoLeg stands on Barefoot")):
        code, _, err = run("render", "--robot", "myoleg", *flags, "--out", "bad.gif", cwd=tmp_path)
        assert code == 2 and err.count("\n") == 1 and says in err, err
        assert not (tmp_path / "bad.gif").exists()


def test_collect_on_myoleg_and_what_myoleg_cannot_be(params_dict, tmp_path):
    """E11 from the command line: `collect --robot myoleg` uses myoleg_study's collection; the
    shoe states of E8 are not MyoLeg's: one line, status 2, nothing written."""
    from dpmpbkit.data import Dataset

    data = dict(params_dict)
    data["myoleg_study"] = dict(data["myoleg_study"], collect=dict(
        data["myoleg_study"]["collect"], steps_per_state=4, spine_pitch_deg=[0.0], ankle_offset_deg=[1.0]))
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(data))
    code, _, err = run("collect", "gradual", "--robot", "myoleg", "--out", "m.npz", "--quiet", cwd=tmp_path)
    assert code == 0, err
    ds = Dataset.load(tmp_path / "m.npz")
    assert ds.robot == "myoleg" and [b.name for b in ds.body_states] == ["spine+0_offset+1_Barefoot"]
    code, _, err = run("collect", "proposed", "--robot", "myoleg", "--experiment", "shoes", "--out", "s.npz",
                       "--quiet", cwd=tmp_path)
    assert code == 2 and err.count("\n") == 1 and "MyoLeg stands on its one floor" in err
    assert not (tmp_path / "s.npz").exists()
