"""``python -m dpmpbkit bench sweep``: one small sweep with the local executor and with a local
Ray on the same cores; Ray's overhead on this machine, into ``metrics/bench.json`` (``sweep``).
``bench sweep -S KEY=V1,V2 --seeds ... --stages ...``: that sweep instead, once on each executor with
every stage run (a sweep that computes for as long as it takes), into ``sweep`` ``long``."""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import numpy as np

from .io import read_json, write_json
from .machine import cpu_model

TARGET_RATIO = 1.1  # issue 35: a sweep on Ray within this factor of the local executor's wall time


def _one_sweep(executor: str, tmp: Path, setting: list[str], stages: list[str] | None, jobs: int,
               run_cache: bool = True, seeds: tuple[int, ...] = (0, 1)) -> dict:
    import ray

    from .sweep import sweep

    out, t0 = {}, time.perf_counter()
    if executor == "ray":
        ray.init(num_cpus=jobs, include_dashboard=False, log_to_driver=False)
        out["start_s"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    sweep("bench", setting, list(seeds), stages=stages, executor=executor, jobs=jobs, ablations_dir=tmp / "out",
          work_dir=tmp / "work", progress=lambda _: None, run_cache=run_cache)
    out["tasks_s"] = time.perf_counter() - t1
    if executor == "ray":
        t2 = time.perf_counter()
        ray.shutdown()
        out["stop_s"] = time.perf_counter() - t2
    out["wall_s"] = time.perf_counter() - t0
    out["files"] = sorted((str(p.relative_to(tmp / "out")), p.read_bytes()) for p in (tmp / "out").rglob("*.json")
                          if p.name != "manifest.json")
    return out


def bench_sweep(params, jobs: int = 2, rounds: int = 3) -> dict:
    """One sweep (E1's collections and summary, the workspace's params, seeds 0 and 1) on a local
    Ray of the same CPUs and with the local executor, ``rounds`` times in alternating order (each
    in fresh working copies): the mean wall times, and Ray's start and stop apart from its tasks.
    Then once each with every stage run (``uncached``: the collections computed, not restored)."""
    setting = [f"collect.steps_per_state={params.collect.steps_per_state}"]
    stages = ["collect_summary"]
    runs: dict[str, list[dict]] = {"ray": [], "local": []}
    for r in range(rounds):
        for executor in (("ray", "local") if r % 2 == 0 else ("local", "ray")):
            with tempfile.TemporaryDirectory(prefix="dpmpbkit-bench-sweep-") as tmp:
                runs[executor].append(_one_sweep(executor, Path(tmp), setting, stages, jobs))

    def mean(executor, key):
        return float(np.mean([x[key] for x in runs[executor]]))

    out = {"tasks": 2, "jobs": jobs, "stages": stages, "rounds": rounds, "local_s": mean("local", "wall_s"),
           "ray_s": mean("ray", "wall_s"), "ray_start_s": mean("ray", "start_s"), "ray_tasks_s": mean("ray", "tasks_s"),
           "ray_stop_s": mean("ray", "stop_s"),
           "ratios": [a["wall_s"] / b["wall_s"] for a, b in zip(runs["ray"], runs["local"])]}
    out["ray_over_local"] = out["ray_s"] / out["local_s"]
    out["ray_tasks_over_local"] = out["ray_tasks_s"] / out["local_s"]
    # the local executor's wall time from which the whole Ray run (start, tasks at this ratio, stop) is within target
    fixed, ratio = out["ray_start_s"] + out["ray_stop_s"], out["ray_tasks_over_local"]
    out["target_ratio"] = TARGET_RATIO
    out["local_s_for_target"] = fixed / (TARGET_RATIO - ratio) if ratio < TARGET_RATIO else None
    out["same_files"] = all(x["files"] == runs["local"][0]["files"] for x in runs["ray"] + runs["local"])
    # the same sweep with every stage run (none restored from DVC's run-cache): a sweep that computes
    uncached = {}
    for executor in ("local", "ray"):
        with tempfile.TemporaryDirectory(prefix="dpmpbkit-bench-sweep-") as tmp:
            uncached[executor] = _one_sweep(executor, Path(tmp), setting, stages, jobs, run_cache=False)
    out["uncached"] = {"local_s": uncached["local"]["wall_s"], "ray_s": uncached["ray"]["wall_s"],
                       "ray_start_s": uncached["ray"]["start_s"],
                       "ray_over_local": uncached["ray"]["wall_s"] / uncached["local"]["wall_s"],
                       "same_files": uncached["ray"]["files"] == uncached["local"]["files"] == runs["local"][0]["files"]}
    return out


def print_sweep(params) -> dict:
    """Run :func:`bench_sweep`, print it and keep it in metrics/bench.json."""
    r = bench_sweep(params)
    print(f"a sweep of {r['tasks']} tasks ({', '.join(r['stages'])} and what it needs), {r['jobs']} at a time; "
          f"the mean of {r['rounds']} rounds")
    print(f"  local executor          {r['local_s']:8.1f} s wall")
    print(f"  Ray, local, same CPUs   {r['ray_s']:8.1f} s wall ({r['ray_over_local']:.2f} x the local "
          f"executor's): start {r['ray_start_s']:.1f} s, tasks {r['ray_tasks_s']:.1f} s "
          f"({r['ray_tasks_over_local']:.2f} x), stop {r['ray_stop_s']:.1f} s; each round's ratio "
          + ", ".join(f"{x:.2f}" for x in r["ratios"]))
    if r["local_s_for_target"] is not None:
        print(f"  Ray within {TARGET_RATIO} x for a sweep of {r['local_s_for_target']:.0f} s or more (local), "
              "at this task ratio")
    else:
        print(f"  Ray's tasks alone take more than {TARGET_RATIO} x the local executor's")
    print(f"  same metric files       {'yes' if r['same_files'] else 'NO'}")
    u = r["uncached"]
    print(f"every stage run (no run-cache), one round: local {u['local_s']:.1f} s, Ray {u['ray_s']:.1f} s "
          f"({u['ray_over_local']:.2f} x; start {u['ray_start_s']:.1f} s); same metric files "
          f"{'yes' if u['same_files'] else 'NO'}")
    old = read_json("metrics/bench.json") if os.path.exists("metrics/bench.json") else {}
    kept = {k: v for k, v in old.get("sweep", {}).items() if k == "long"}  # bench sweep -S ...'s measurement
    write_json("metrics/bench.json", {**old, "sweep": {**r, "cpu": cpu_model(), **kept}})
    return r


def bench_long_sweep(settings: list[str], seeds: list[int], stages: list[str] | None, jobs: int = 2) -> dict:
    """The sweep of ``settings`` x ``seeds`` (``stages`` and what they need), every stage run, on a local
    Ray of ``jobs`` CPUs and then with the local executor (so that any warm cache favours the local one)."""
    import yaml

    from .sweep import parse_settings, set_param, tasks_of

    tasks, base = tasks_of(parse_settings(settings), seeds), yaml.safe_load(Path("params.yaml").read_text(encoding="utf-8"))
    for key, value in tasks[0].values:  # a key params.yaml lacks: an error now, not after Ray's start
        set_param(base, key, value)
    runs = {}
    for executor in ("ray", "local"):
        with tempfile.TemporaryDirectory(prefix="dpmpbkit-bench-sweep-") as tmp:
            runs[executor] = _one_sweep(executor, Path(tmp), settings, stages, jobs, run_cache=False, seeds=tuple(seeds))
    ray_s, local_s = runs["ray"]["wall_s"], runs["local"]["wall_s"]
    command = " ".join(["python -m dpmpbkit bench sweep", *(f"-S '{s}'" for s in settings),
                        "--seeds", *map(str, seeds), *(["--stages", *stages] if stages else [])])
    return {"command": command, "tasks": len(tasks), "jobs": jobs,
            "local_s": local_s, "ray_s": ray_s, "ray_start_s": runs["ray"]["start_s"],
            "ray_stop_s": runs["ray"]["stop_s"], "ray_over_local": ray_s / local_s, "target_ratio": TARGET_RATIO,
            "same_files": runs["ray"]["files"] == runs["local"]["files"]}


def print_long_sweep(settings: list[str], seeds: list[int], stages: list[str] | None) -> int:
    """Run :func:`bench_long_sweep`, print it and keep it in metrics/bench.json (``sweep`` ``long``)."""
    r = bench_long_sweep(settings, seeds, stages)
    print(f"{r['command']}: {r['tasks']} tasks, {r['jobs']} at a time, every stage run")
    print(f"  local executor          {r['local_s']:8.1f} s wall")
    print(f"  Ray, local, same CPUs   {r['ray_s']:8.1f} s wall ({r['ray_over_local']:.3f} x the local executor's; "
          f"start {r['ray_start_s']:.1f} s, stop {r['ray_stop_s']:.1f} s; target {TARGET_RATIO} x)")
    print(f"  same metric files       {'yes' if r['same_files'] else 'NO'}")
    old = read_json("metrics/bench.json") if os.path.exists("metrics/bench.json") else {}
    write_json("metrics/bench.json", {**old, "sweep": {**old.get("sweep", {}), "long": {**r, "cpu": cpu_model()}}})
    return 0
