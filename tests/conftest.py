import json
import os
import time
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

ROOT = Path(__file__).resolve().parents[1]


def load_project_params():
    """params.yaml of the project: the one source of every constant (the dataclasses have no defaults)."""
    from dpmpbkit.config import load_params

    return load_params(ROOT / "params.yaml")


PARAMS = load_project_params()
_STARTED = time.monotonic()


def pytest_sessionfinish(session, exitstatus):
    """A whole, passing run of the suite leaves its wall time in .dvc/tmp/test_seconds.json
    (``tools/repro.py --record`` copies it into metrics/pipeline_times.json, the README's figure)."""
    whole = not session.config.args or [Path(a).resolve() for a in session.config.args] == [ROOT / "tests"]
    if hasattr(session.config, "workerinput") or exitstatus != 0 or not whole or not (ROOT / ".dvc").is_dir():
        return
    (ROOT / ".dvc" / "tmp").mkdir(exist_ok=True)
    (ROOT / ".dvc" / "tmp" / "test_seconds.json").write_text(
        json.dumps({"test_s": round(time.monotonic() - _STARTED, 1), "tests": session.testscollected}) + "\n")


@pytest.fixture
def results_repo(tmp_path):
    """A git repository holding a copy of the committed metrics and figures (for ``verify``)."""
    import shutil
    import subprocess

    for folder in ("metrics", "figures"):
        shutil.copytree(ROOT / folder, tmp_path / folder)
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run(git + ["init", "-q"], cwd=tmp_path, check=True)
    subprocess.run(git + ["add", "-A"], cwd=tmp_path, check=True)
    subprocess.run(git + ["commit", "-qm", "results"], cwd=tmp_path, check=True)
    return tmp_path


@pytest.fixture(scope="session")
def params():
    return PARAMS


@pytest.fixture(scope="session")
def params_dict():
    import yaml

    return yaml.safe_load((ROOT / "params.yaml").read_text())


def collect_with(p, method: str, progress: bool = False):
    """E1's collection of the body states of ``p`` with ``method`` (the stage's seed stream)."""
    from dpmpbkit.config import COLLECTION_METHODS
    from dpmpbkit.loops import collect
    from dpmpbkit.robot import humanoid_kind, sim_body_states
    from dpmpbkit.seeding import collection_key

    return collect(method, sim_body_states(p.collect), humanoid_kind(p.robot, p.shoes), p.collect, p.seed,
                   collection_key(COLLECTION_METHODS.index(method), "sim"), progress=progress)


def push_with(p, body, make_controller, force_n, trials, steps, seed):
    """A push test with the robot, shoes and push sections of ``p``."""
    from dpmpbkit.loops import push_test
    from dpmpbkit.robot import humanoid_kind

    return push_test(humanoid_kind(p.robot, p.shoes), p.push, body, make_controller, force_n, trials, steps, seed)


def standing(shoe: str = "Hard-Bare"):
    """The body state (0, 0) on ``shoe``."""
    from dpmpbkit.robot import BodyState

    return BodyState(0.0, 0.0, 0.0, shoe)
