"""The whole DVC pipeline (every stage, papermill-executed notebooks) on small params."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import PARAMS, ROOT
from dpmpbkit.names import push_run_groups, rate_name, shoe_state_key, state_key

pytestmark = pytest.mark.slow

SMALL = {
    "robot": {"settle_s": 0.5},
    # 24 steps: enough for E1's command-step windows; two trials: a spread (every NaN stops the report)
    "collect": {"steps_per_state": 24, "spine_pitch_deg": [0.0], "ankle_offset_deg": [0.0, 5.0]},
    "train": {"epochs": 2, "sequence_length": 4, "window_stride": 2, "holdout_block": 4},
    "online": {"n_thre": 3, "n_max": 3, "n_batch": 3, "online_steps": 2},
    "control": {"n_step": 3, "n_epoch": 1, "n_batch": 2},
    "push": {"trials": 2, "steps": 3, "standing_steps": 1, "pd_tuning_kp": [0.0], "pd_tuning_kd": [0.0],
             "pd_tuning_trials": 1},
    "drawn_states": {"n_states": 3},  # more body states than PB dimensions: the prior on online p (ours)
    "train_runs": {run: {"data": "drawn", "method": "proposed", "learn_pb": True, "open_loop_steps": 2}
                   for run in ("ours", "ours_member1", "ours_member2")},  # an ensemble member is the same training
    "generalisation": {"spine_pitch_deg": [0.0], "ankle_offset_deg": [0.0, 2.5], "trials": 2, "standing_steps": 4,
                       "online_repeats": 2, "workers": 2,
                       # two epochs leave the p_k close together (a large Sigma^-1): a weaker prior, still on
                       "online_pb_prior": {"ours": 1e-4}, "control_epochs": {"ours": 2}},
    "render": {"width_px": 96, "height_px": 72, "fps": 5.0},
    "control_rate": {"train_epochs": [1, 1, None, None], "trials": 2, "long_horizon_steps": [3, 4, None, None],
                     "online_repeats": 1, "online_buffer_steps": [3, 9, None, None]},
    "myoleg": {"settle": {"hold_s": 0.2, "damped_s": 0.5, "free_s": 0.2, "ankle_damping_nms_per_rad": 300.0}},
    "myoleg_study": {"collect": {"steps_per_state": 24, "spine_pitch_deg": [0.0], "ankle_offset_deg": [0.0, 1.0]},
                     "push": {"trials": 2, "steps": 3, "standing_steps": 1, "pd_tuning_kp": [0.0],
                              "pd_tuning_kd": [0.0], "pd_tuning_trials": 1},
                     "train_epochs": 2, "drawn_states": {"n_states": 3},
                     "generalisation": {"spine_pitch_deg": [0.0], "ankle_offset_deg": [0.0, 0.5], "trials": 2,
                                        "standing_steps": 4, "online_repeats": 2, "workers": 2,
                                        # MyoLeg's two-epoch p_k lie closer still: a weaker prior yet
                                        "online_pb_prior": {"ours": 1e-6}, "control_epochs": {"ours": 2}},
                     "body_changes": {"loads": [[5.0, 0.15]], "plantarflexor_scales": [0.5], "trials": 2,
                                      "step_s": 0.4, "sample_s": 0.05}},
}


def small_params(params_dict: dict, small: dict = SMALL) -> dict:
    """params_dict with the values of ``small`` (a nested mapping replaces only the keys it names)."""
    data = dict(params_dict)
    for key, value in small.items():
        data[key] = small_params(data[key], value) if isinstance(value, dict) and isinstance(data.get(key), dict) \
            else value
    return data


@pytest.fixture(scope="module")
def pipeline(params_dict, tmp_path_factory):
    """A copy of the project with small params, reproduced as `make repro` does (tools/repro.py: each
    stage its own dvc process, two at a time, then `dvc repro`)."""
    work = tmp_path_factory.mktemp("pipeline")
    # and what the report stage reads that no stage writes (the claims over seeds, timings, the trainer's change)
    for name in ("dvc.yaml", "notebooks", "src", "tools", "docs/report.template.md", "metrics/claims.md",
                 "metrics/seeds", "metrics/bench.json", "metrics/pipeline_times.json",
                 "metrics/trainer_change.json", "metrics/ablations", "metrics/retired"):
        src = ROOT / name
        dst = work / name
        dst.parent.mkdir(parents=True, exist_ok=True)
        if src.is_dir():  # with __pycache__: numba's disk cache of the kernels (keyed by the sources' mtimes)
            shutil.copytree(src, dst, ignore=shutil.ignore_patterns("*.egg-info"))
        else:
            shutil.copy(src, dst)
    (work / "params.yaml").write_text(yaml.safe_dump(small_params(params_dict)))
    dvc = [sys.executable, "-m", "dvc"]
    subprocess.run(["git", "init", "-q"], cwd=work, check=True)
    subprocess.run(dvc + ["init", "-f", "-q"], cwd=work, check=True)
    shutil.copy(ROOT / ".dvc/config", work / ".dvc/config")  # analytics off, as committed
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    run = subprocess.run([sys.executable, "tools/repro.py", "--jobs", "2"], cwd=work, capture_output=True, text=True,
                         env=env)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    stages = subprocess.run(dvc + ["stage", "list", "--name-only"], cwd=work, capture_output=True, text=True,
                            check=True).stdout.split()
    assert f"dvc repro of {len(stages)} of {len(stages)} stages on 2 cores" in run.stdout
    assert all(f"done   {stage} (" in run.stdout for stage in stages)
    return work


def test_every_stage_writes_its_outputs(pipeline):
    for fig in ("sim_collect", "sim_pb_map", "sim_pb", "sim_control1", "sim_control2", "sim_control3",
                "act_pb", "act_control", "sim_generalisation", "sim_generalisation_nearest", "sim_generalisation_bias",
                "sim_control_rate", "sim_control_rate_pd"):
        assert (pipeline / f"figures/{fig}.png").stat().st_size > 5_000, fig
    for run in PARAMS.train_runs:
        assert (pipeline / f"data/models/{run}.pt").exists()
        assert (pipeline / f"metrics/curves/train_{run}.csv").read_text().startswith("epoch,train_mse")
    assert len(list((pipeline / "data/push").glob("*.npz"))) == 12
    for clip in ("push_none", "push_dpmpb"):
        assert (pipeline / f"figures/{clip}.gif").read_bytes()[:6] == b"GIF89a"
    assert len(list((pipeline / "data/push_shoes").glob("*.npz"))) == 4
    for method in PARAMS.myoleg_study.collect.methods:  # E11: the study on MyoLeg
        assert (pipeline / f"data/myoleg/models/{method}.pt").exists()
    for fig in ("myoleg_control1", "myoleg_control2", "myoleg_control3"):
        assert (pipeline / f"figures/{fig}.png").stat().st_size > 5_000, fig
    myoleg = json.loads((pipeline / "metrics/myoleg_control.json").read_text())
    assert {"none", "pd1", "pd2", "pd_tuned", "proposed"} <= set(myoleg)
    e9 = json.loads((pipeline / "metrics/myoleg_generalisation.json").read_text())["summary"]
    assert {"none", "pd_tuned", "ours_online", "ours_nearest"} <= set(e9) and e9["none"]["states"] == 2
    assert (pipeline / "figures/myoleg_generalisation.png").stat().st_size > 5_000
    for fig in ("myoleg_collect", "myoleg_pb_map", "myoleg_pb", "myoleg_body_changes"):  # E1-E4 and the body changes
        assert (pipeline / f"figures/{fig}.png").stat().st_size > 5_000, fig
    for clip in ("myoleg_push_none", "myoleg_push_dpmpb"):
        assert (pipeline / f"figures/{clip}.gif").read_bytes()[:6] == b"GIF89a"
    assert set(json.loads((pipeline / "metrics/myoleg_online.json").read_text())) == {"random", "gradual", "proposed"}
    assert set(json.loads((pipeline / "metrics/myoleg_pb.json").read_text())) == {"random", "gradual", "proposed"}
    changes = json.loads((pipeline / "metrics/myoleg_body_changes.json").read_text())
    assert set(changes["changes"]) == {"nominal", "offset +1 deg", "load 5 kg, 15 cm ahead", "plantarflexors x0.5"}
    assert {"final_shift_m", "wrong_way_m", "peak_m"} <= set(changes["step_response"])


def test_metric_files_have_the_named_keys(pipeline):
    def read(name):
        return json.loads((pipeline / f"metrics/{name}.json").read_text())

    train = read("train")
    assert set(train) == {"random", "gradual", "proposed", "proposed_nopb"}  # E8's model is not an E2 run
    assert {"mse_1step", "mse_6step"} <= set(train["proposed"])
    assert set(read("pb")["proposed"]) >= {"procrustes_disparity"}
    online = read("online")
    assert set(online) == {"random", "gradual", "proposed"}
    tests = [state_key(*s) for s in PARAMS.online.test_states_deg]
    assert set(online["proposed"]) == set(tests)
    assert {"state_error_deg", "dist_to_nearest_trained_pb"} <= set(online["proposed"][tests[0]])
    control = read("control")
    assert set(control) == {n for names in push_run_groups(PARAMS.collect.methods, PARAMS.push).values() for n in names}
    assert len(control) == 12
    for m in control.values():
        assert set(m) == {"E_z", "E_z_std", "E_f", "E_f_std", "falls", "diverged", "trials"}
        assert m["diverged"] == 0
    shoes = read("shoes")
    assert {"silhouette_by_shoe", "online", "pushes"} <= set(shoes)
    e = PARAMS.shoe_experiment
    assert set(shoes["online"]) == {shoe_state_key(n) for n in e.online_tests}
    assert set(shoes["online"][shoe_state_key("Hard-White/Z")]["dist_to_shoe"]) == set(e.train_shoes)
    assert set(shoes["pushes"]) == {shoe_state_key(p[0]) for p in e.pushes}
    summary = read("generalisation")["summary"]
    designs = PARAMS.generalisation.designs
    assert set(summary) == {"none", "pd_tuned"} | {f"{d}_{k}" for d in designs for k in ("online", "nearest")}
    assert summary["none"]["mean_ratio"] == 1.0 and summary["ours_online"]["states"] == 2
    assert 0 <= summary["ours_online"]["states_model_acted"] <= 2 and "states_model_acted" not in summary["drawn_online"]
    states = read("generalisation_states")["states"]
    assert len(states) == 2 and set(states[0]["online_pb"]) == set(designs)
    assert all(len(s["online_pb"]["ours"]) == 2 for s in states)
    rates = read("control_rate")
    names = [rate_name(p) for p in PARAMS.control_rate.periods_s]
    assert set(rates["rates"]) == set(names) == set(rates["summary"]["E_z_integral_ms"])
    assert set(rates["rates"]["5hz"]["runs"]) == {"none", "pd_tuned", "dpmpb"}  # N_step 3 = the long horizon there
    assert set(rates["rates"]["15hz"]["runs"]) == {"none", "pd_tuned", "dpmpb", "dpmpb_long", "dpmpb_5hz_model"}
    # no model of its own at 100 Hz (train_epochs null): the slower rates' models re-planned; the PD's raw twin: 7 periods
    assert set(rates["rates"]["100hz"]["runs"]) == {"none", "pd_tuned", "pd_tuned_raw", "dpmpb_5hz_model", "dpmpb_15hz_model"}
    steps = {run: m["model_steps"] for run, m in rates["rates"]["100hz"]["replanned"].items()}
    assert steps == {"dpmpb_5hz_model": 20, "dpmpb_15hz_model": 7}  # 15 Hz: 66 ms
    assert "replanned" not in rates["rates"]["5hz"]
    for row in rates["rates"].values():
        assert row["runs"]["none"]["E_z_integral_ms"] > 0 and row["runs"]["none"]["diverged"] == 0
        # online adaptation at every rate with a model: the buffer of control_rate.online_buffer_steps, p moved somewhere finite
        i = names.index(rate_name(row["period_s"]))
        assert row["own_model"] == ("online" in row) == (SMALL["control_rate"]["train_epochs"][i] is not None)
        if row["own_model"]:
            assert row["online"]["buffer_samples"] == SMALL["control_rate"]["online_buffer_steps"][i]
            assert np.isfinite(row["online"]["pb_distance_mean"]) and row["online"]["trained_pb_scale"] >= 0


def test_a_second_repro_has_nothing_to_do(pipeline):
    run = subprocess.run([sys.executable, "-m", "dvc", "status"], cwd=pipeline, capture_output=True, text=True)
    assert run.returncode == 0
    assert "up to date" in run.stdout, run.stdout


def test_every_executed_notebook_shows_its_figures(pipeline):
    """Figures are shown from the stage's result as PNG outputs, whatever matplotlib's backend."""
    executed = sorted((pipeline / "outputs/notebooks").glob("*.ipynb"))
    lock = yaml.safe_load((pipeline / "dvc.lock").read_text())["stages"]
    listed = {o["path"] for stage in lock.values() for o in stage.get("outs", []) if o["path"].endswith(".ipynb")}
    assert {str(n.relative_to(pipeline)) for n in executed} == listed and len(listed) == 42  # 8 trainings, 2 rate models; E11: 17 on MyoLeg
    # the summary is tables only; the report is Markdown that links the figure files
    for nb in (n for n in executed if n.name not in ("08_summary.ipynb", "12_report.ipynb")):
        doc = json.loads(nb.read_text())
        images = sum("image/png" in o.get("data", {}) for c in doc["cells"] for o in c.get("outputs", []))
        assert images >= 1, nb.name


def test_executed_notebooks_hold_nothing_that_changes_from_run_to_run(pipeline):
    """No timestamps, durations, random cell ids, progress bars or wall-clock numbers."""
    for nb in sorted((pipeline / "outputs/notebooks").glob("*.ipynb")):
        doc = json.loads(nb.read_text())
        assert not {"start_time", "end_time", "duration"} & set(doc["metadata"].get("papermill", {})), nb.name
        assert [c["id"] for c in doc["cells"]] == [str(i) for i in range(len(doc["cells"]))], nb.name
        for cell in doc["cells"]:
            assert not {"papermill", "execution"} & set(cell["metadata"]), nb.name
            text = json.dumps(cell.get("outputs", []))
            for volatile in ("it/s]", "s/it]", "TqdmWarning", "train_seconds", "[00:"):
                assert volatile not in text, (nb.name, volatile)
        tables = [o for c in doc["cells"] for o in c.get("outputs", []) if "text/markdown" in o.get("data", {})]
        assert tables, f"{nb.name} shows no table"


def test_a_forced_rerun_leaves_every_byte_as_it_was(pipeline):
    """dvc repro -f of a stage rewrites its notebook, figure and metrics with the same bytes."""
    import hashlib

    def digest():
        return {str(f.relative_to(pipeline)): hashlib.md5(f.read_bytes()).hexdigest()
                for folder in ("outputs", "metrics", "figures") for f in (pipeline / folder).rglob("*") if f.is_file()
                } | {"dvc.lock": hashlib.md5((pipeline / "dvc.lock").read_bytes()).hexdigest()}

    before = digest()
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    for stage in ("collect_summary", "summary"):
        run = subprocess.run([sys.executable, "-m", "dvc", "repro", "-f", "-s", stage], cwd=pipeline,
                             capture_output=True, text=True, env=env)
        assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    after = digest()
    assert after == before, sorted(k for k in after if after[k] != before.get(k))


def test_the_summary_holds_the_headline_numbers(pipeline):
    summary = json.loads((pipeline / "metrics/summary.json").read_text())
    assert set(summary) == {"E1", "E2", "E5", "E9", "E10", "E11", "claims"}
    assert set(summary["E11"]) == {"E5_E_z_m", "E9_E_z_over_none"}
    assert set(summary["E1"]["collection_falls"]) == set(PARAMS.collect.methods)
    assert set(summary["E10"]["E_z_integral_m_s"]) == {rate_name(p) for p in PARAMS.control_rate.periods_s}
    assert summary["claims"]["measured"] >= 10 and 0 <= summary["claims"]["held"] <= summary["claims"]["measured"]


def test_a_design_object_gives_e9s_numbers_at_an_e9_state(pipeline):
    """controllers.load("ours" ...) at E9's first grid state, with E9's online and trial seeds,
    gives the numbers E9 wrote there (one code path: E9 runs its designs through these objects)."""
    from dpmpbkit import controllers
    from dpmpbkit.analysis.metrics import push_metrics
    from dpmpbkit.config import load_params
    from dpmpbkit.loops import push_test
    from dpmpbkit.robot import TENSION, BodyState, humanoid_kind
    from dpmpbkit.seeding import stream_seed

    p = load_params(pipeline / "params.yaml")
    state = json.loads((pipeline / "metrics/generalisation_states.json").read_text())["states"][0]
    body = BodyState(state["spine_deg"], state["offset_deg"], 0.0, p.collect.shoe)
    trials = stream_seed(p.seed, "generalisation_push", 0)
    for name in ("ours", "ours_pd_fallback", "pd_tuned", "none"):
        design = controllers.load(name, p, pipeline / "data/models", pipeline / "metrics/control_setup.json")
        factory = design.at(body, p.seed)
        m = push_metrics(push_test(humanoid_kind(p.robot, p.shoes), p.push, body, factory, p.push.force_n, p.generalisation.trials,
                                   p.push.steps, trials), TENSION)
        run = name if name in controllers.BASELINES else f"{name}_online"
        assert m["E_z"] == state["runs"][run]["E_z"] and m["falls"] == state["runs"][run]["falls"], name
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    cli = [sys.executable, "-m", "dpmpbkit"]
    out = subprocess.run(cli + ["push", "--design", "ours_pd_fallback", "--trials", "1", "--steps", "2", "--quiet"],
                         cwd=pipeline, capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    info = json.loads(out.stdout)
    assert info["design"] == "ours_pd_fallback" and info["gate"] and info["fallback"] == "pd_tuned"
    out = subprocess.run(cli + ["push", "--design", "ours", "--controller", "pd"], cwd=pipeline, capture_output=True,
                         text=True, env=env)
    assert out.returncode == 2 and "leave out --controller" in out.stderr
    out = subprocess.run(cli + ["render", "--design", "pd_tuned", "--steps", "2", "--out", "pd.mp4"], cwd=pipeline,
                         capture_output=True, text=True, env=env)
    assert out.returncode == 0 and (pipeline / "pd.mp4").read_bytes()[4:8] == b"ftyp", out.stderr
    (pipeline / "pd.mp4").unlink()


def test_the_readmes_dvc_views_print_the_metrics_they_promise(pipeline):
    """Every `dvc metrics show` / `dvc exp show` line of the README's DVC block, run on the
    reproduced small pipeline: each prints the summary's metrics (columns and numbers)."""
    import re
    import shlex

    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run(git + ["add", "-A"], cwd=pipeline, check=True)
    subprocess.run(git + ["commit", "-qm", "small pipeline"], cwd=pipeline, check=True)
    readme = (ROOT / "README.md").read_text()
    block = readme.split("**Looking at the numbers with DVC**", 1)[1].split("```bash", 1)[1].split("```", 1)[0]
    views = [line.split("  #")[0].strip() for line in block.splitlines()
             if line.startswith(("dvc metrics show", "dvc exp show"))]
    assert len(views) >= 2, block
    for view in views:
        out = subprocess.run([sys.executable, "-m", *shlex.split(view)], cwd=pipeline, capture_output=True, text=True,
                             env=env)
        assert out.returncode == 0, (view, out.stderr)
        assert "E5.E_z_m.none" in out.stdout and re.search(r"\b0\.\d{3}", out.stdout), (view, out.stdout[:2000])


def _outputs_digest(pipeline):
    import hashlib

    return {str(f.relative_to(pipeline)): hashlib.md5(f.read_bytes()).hexdigest()
            for folder in ("data", "outputs", "metrics", "figures") for f in (pipeline / folder).rglob("*")
            if f.is_file()}


def test_a_bad_param_stops_make_repro_before_any_stage_with_every_output_in_place(pipeline):
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    params = pipeline / "params.yaml"
    good = params.read_text()
    before = _outputs_digest(pipeline)
    data = yaml.safe_load(good)
    data["push"]["force_n"] = -3
    params.write_text(yaml.safe_dump(data))
    try:
        run = subprocess.run([sys.executable, "tools/repro.py"], cwd=pipeline, capture_output=True, text=True, env=env)
    finally:
        params.write_text(good)
    assert run.returncode == 2 and "push.force_n: must be >= 0" in run.stderr and "nothing was run" in run.stderr
    assert "start" not in run.stdout and _outputs_digest(pipeline) == before


def test_a_failed_stage_gets_its_previous_outputs_back(pipeline):
    """A stage that fails after DVC removed its outputs (its notebook raises) leaves them as
    they were in the work tree before it ran (not as committed: see tests/faults/test_second_round.py)."""
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run(git + ["add", "-f", "metrics", "figures"], cwd=pipeline, check=True)
    subprocess.run(git + ["commit", "-qm", "results", "--allow-empty"], cwd=pipeline, check=True)
    notebook = pipeline / "notebooks" / "08_summary.ipynb"
    good = notebook.read_text()
    doc = json.loads(good)
    doc["cells"].append({"cell_type": "code", "execution_count": None, "id": "broken", "metadata": {}, "outputs": [],
                         "source": ["raise RuntimeError('broken on purpose')"]})
    before = _outputs_digest(pipeline)
    notebook.write_text(json.dumps(doc))
    try:
        run = subprocess.run([sys.executable, "tools/repro.py", "--jobs", "1"], cwd=pipeline, capture_output=True,
                             text=True, env=env)
    finally:
        notebook.write_text(good)
    assert run.returncode == 1 and "FAILED summary" in run.stdout, run.stdout[-3000:]
    assert "put back the outputs summary had before it ran" in run.stdout, run.stdout[-3000:]
    assert _outputs_digest(pipeline) == before
    status = subprocess.run([sys.executable, "-m", "dvc", "status", "summary"], cwd=pipeline, capture_output=True,
                            text=True, env=env)
    assert "up to date" in status.stdout, status.stdout
