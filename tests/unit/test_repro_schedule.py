"""tools/repro.py's scheduler: a stage with a pool of workers gets its cores, never shares them."""

import importlib.util

import yaml

from conftest import ROOT

spec = importlib.util.spec_from_file_location("repro", ROOT / "tools" / "repro.py")
repro = importlib.util.module_from_spec(spec)
spec.loader.exec_module(repro)


def test_every_stage_with_a_worker_pool_counts_its_workers():
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    assert repro.cores_of("generalisation", params) == params["generalisation"]["workers"]
    assert repro.cores_of("myoleg_generalisation", params) == params["myoleg_study"]["generalisation"]["workers"]
    assert repro.cores_of("push", params) == 1
    stages = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    assert set(repro.WORKERS_KEY) <= set(stages)


def test_a_wide_stage_waits_for_its_cores_and_is_not_starved():
    cores = {"e9": 2, "a": 1, "b": 1}
    assert repro.next_stage(["e9", "a"], busy=1, jobs=2, cores=cores) is None  # waits; "a" does not jump ahead
    assert repro.next_stage(["e9", "a"], busy=0, jobs=2, cores=cores) == "e9"
    assert repro.next_stage(["a", "e9"], busy=1, jobs=2, cores=cores) == "a"
    assert repro.next_stage(["e9"], busy=0, jobs=1, cores=cores) == "e9"  # wider than the machine: when idle
    assert repro.next_stage(["a"], busy=2, jobs=2, cores=cores) is None
    assert repro.next_stage([], busy=0, jobs=2, cores=cores) is None
