"""python -m dpmpbkit sweep: variants × seeds, each in its own working copy, on the local
executor and on a local Ray; the same files from both; a failing variant or a lost worker named (or
retried), the others kept."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from conftest import ROOT
from test_pipeline import small_params

pytestmark = pytest.mark.slow

# E1's three collections and their summary (metrics/collect.json): the cheapest stages that write a metric file
SWEEP = ["-S", "collect.steps_per_state=10,24", "--seeds", "0", "1", "--stages", "collect_summary",
         "--report", "collect/random/falls", "--jobs", "2"]


@pytest.fixture(scope="module")
def project(params_dict, tmp_path_factory):
    """A copy of the project with small params, as a git repository with nothing committed."""
    work = tmp_path_factory.mktemp("sweep")
    for name in ("dvc.yaml", "notebooks", "src", "tools", ".gitignore", ".dvc/config", ".dvc/.gitignore"):
        src, dst = ROOT / name, work / name
        dst.parent.mkdir(parents=True, exist_ok=True)
        if src.is_dir():  # with __pycache__: numba's disk cache of the kernels
            shutil.copytree(src, dst, ignore=shutil.ignore_patterns("*.egg-info"))
        else:
            shutil.copy(src, dst)
    (work / "params.yaml").write_text(yaml.safe_dump(small_params(params_dict)))
    # this copy's own code, which the editable install's (the original's src) lacks: it marks E1's summary
    with open(work / "src/dpmpbkit/io.py", "a") as io_module:
        io_module.write("\n\n_unmarked_write_json = write_json\n\n\ndef write_json(path, obj):\n"
                        "    if str(path).endswith('collect.json'):\n"
                        "        obj = {**obj, 'written_by': 'the sweep project\\'s code'}\n"
                        "    _unmarked_write_json(path, obj)\n")
    subprocess.run(["git", "init", "-q"], cwd=work, check=True)
    return work


def sweep(project: Path, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}",
               PYTHONPATH=str(project / "src"))
    return subprocess.run([sys.executable, "-m", "dpmpbkit", "sweep", *args], cwd=project, env=env,
                          capture_output=True, text=True, timeout=1200)


def files_of(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.name != "manifest.json"}


@pytest.fixture(scope="module")
def local_and_ray(project):
    local = sweep(project, "on_local", *SWEEP, "--executor", "local")
    assert local.returncode == 0, local.stdout[-3000:] + local.stderr[-3000:]
    # every stage run again on Ray: not restored from the run-cache the local sweep filled
    ray = sweep(project, "on_ray", *SWEEP, "--executor", "ray", "--no-run-cache")
    assert ray.returncode == 0, ray.stdout[-3000:] + ray.stderr[-3000:]
    for out in (local, ray):
        assert out.stdout.count("(4 stage(s) run, 0 restored from DVC's run-cache)") == 4, out.stdout
    return project / "metrics/ablations/on_local", project / "metrics/ablations/on_ray"


def test_ray_gives_the_local_executors_files_byte_for_byte(local_and_ray):
    local, ray = local_and_ray
    assert files_of(local) == files_of(ray)
    assert sorted(files_of(local)) == [f"collect.steps_per_state={n}/seed-{s}/collect.json"
                                       for n in (10, 24) for s in (0, 1)]
    a, b = (json.loads((local / f"collect.steps_per_state={n}/seed-0/collect.json").read_text()) for n in (10, 24))
    assert a != b  # each variant ran with its own params
    manifest = json.loads((local / "manifest.json").read_text())
    assert manifest["variants"] == {"collect.steps_per_state=10": [0, 1], "collect.steps_per_state=24": [0, 1]}
    assert manifest["report"] == ["collect/random/falls"] and manifest["command"].startswith(
        "python -m dpmpbkit sweep on_local -S collect.steps_per_state=10,24 --seeds 0 1")


def test_a_sweep_whose_code_and_params_did_not_change_runs_nothing(project, local_and_ray):
    again = sweep(project, "on_local", *SWEEP)
    assert again.returncode == 0, again.stderr
    assert again.stdout.count("up to date ") == 4 and "done " not in again.stdout


def test_a_new_copy_restores_stages_run_before_from_the_run_cache(project, local_and_ray):
    out = sweep(project, "from_the_run_cache", "-S", "collect.steps_per_state=10", "--seeds", "0",
                "--stages", "collect_summary")
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert "(0 stage(s) run, 4 restored from DVC's run-cache)" in out.stdout, out.stdout
    local, _ = local_and_ray
    restored = project / "metrics/ablations/from_the_run_cache/collect.steps_per_state=10/seed-0/collect.json"
    assert restored.read_bytes() == (local / "collect.steps_per_state=10/seed-0/collect.json").read_bytes()


def test_each_working_copy_runs_its_own_code(local_and_ray):
    for folder in local_and_ray:  # the mark of the project's code, not the original's (the venv's editable install)
        for summary in folder.glob("*/seed-*/collect.json"):
            assert json.loads(summary.read_text())["written_by"] == "the sweep project's code", summary


def test_a_failing_variant_is_named_and_the_others_are_kept(project):
    out = sweep(project, "with_a_bad_one", "-S", "collect.steps_per_state=24,-3", "--seeds", "0",
                "--stages", "collect_summary")
    assert out.returncode == 1, out.stderr
    assert "FAILED collect.steps_per_state=-3/seed-0" in out.stdout and "steps_per_state" in out.stdout
    assert "collect.steps_per_state=-3/seed-0" in out.stderr.splitlines()[-1]
    folder = project / "metrics/ablations/with_a_bad_one"
    assert sorted(files_of(folder)) == ["collect.steps_per_state=24/seed-0/collect.json"]
    assert json.loads((folder / "manifest.json").read_text())["variants"] == {"collect.steps_per_state=24": [0]}


@pytest.mark.parametrize("args, message", [
    (["-S", "collect.no_such_key=1"], "params.yaml has no collect.no_such_key"),
    (["-S", "collect.steps_per_state"], "expected key=value"),
    (["-S", "seed=1,2"], "seeds are --seeds"),
    (["-S", "collect.steps_per_state=3", "--stages", "no_such_stage"], "no such stage"),
])
def test_bad_sweep_options_are_one_line_errors_and_write_nothing(project, args, message):
    out = sweep(project, "bad", *args, "--seeds", "0")
    assert out.returncode == 2 and out.stderr.count("\n") == 1 and message in out.stderr, out.stderr
    assert not (project / "metrics/ablations/bad").exists()


def _task_workers() -> list[int]:
    """The Ray workers running a sweep task now (Ray names a busy worker's process ray::run_task)."""
    found = []
    for entry in Path("/proc").glob("[0-9]*"):
        try:
            if (entry / "cmdline").read_bytes().startswith(b"ray::run_task"):
                found.append(int(entry.name))
        except OSError:
            pass
    return found


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_a_worker_lost_mid_sweep_is_retried_or_named_and_the_others_are_kept(project):
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}",
               PYTHONPATH=str(project / "src"))
    run = subprocess.Popen([sys.executable, "-m", "dpmpbkit", "sweep", "lost_worker", "-S",
                            "collect.steps_per_state=10,24", "--seeds", "0", "--stages", "collect_summary",
                            "--executor", "ray", "--jobs", "2", "--no-run-cache"],  # mid-run when killed
                           cwd=project, env=env, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and len(_task_workers()) < 2:
            time.sleep(0.2)
        workers = _task_workers()
        assert workers, "no Ray worker ran a task"
        time.sleep(3)  # in the middle of its DVC run
        os.kill(workers[0], signal.SIGKILL)
        out, err = run.communicate(timeout=900)
    finally:
        run.kill()
    folder = project / "metrics/ablations/lost_worker"
    manifest = json.loads((folder / "manifest.json").read_text())
    kept = {f"{v}/seed-{s}" for v, seeds in manifest["variants"].items() for s in seeds}
    if run.returncode == 0:  # the lost task was tried again, and both are in place
        assert kept == {"collect.steps_per_state=10/seed-0", "collect.steps_per_state=24/seed-0"}
    else:  # or it is named as failed, with the other one's files in place
        assert run.returncode == 1 and "FAILED " in out and len(kept) == 1, out[-3000:] + err[-3000:]
    for name in kept:
        assert json.loads((folder / name / "collect.json").read_text())
    assert not list(folder.rglob("*.tmp"))


def test_claims_over_seeds_run_as_a_sweep_on_ray(project, local_and_ray):
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}",
               PYTHONPATH=str(project / "src"))
    out = subprocess.run([sys.executable, "-m", "dpmpbkit", "claims", "--seeds", "1", "--stages", "collect_summary",
                          "--executor", "ray", "--jobs", "2"], cwd=project, env=env, capture_output=True, text=True,
                         timeout=900)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    kept = json.loads((project / "metrics/seeds/seed-1/collect.json").read_text())
    local, _ = local_and_ray  # params.yaml's own value (24): the same run as that variant's
    assert kept == json.loads((local / "collect.steps_per_state=24/seed-1/collect.json").read_text())
    assert (project / "metrics/claims.md").exists()
