"""``python -m dpmpbkit bench sweep``: one small sweep with the local executor and with a local
Ray on the same cores; Ray's overhead on this machine, into ``metrics/bench.json`` (``sweep``)."""

from __future__ import annotations

import os

from .io import read_json, write_json
from .machine import cpu_model


def bench_sweep(params, jobs: int = 2) -> dict:
    """One sweep (E1's collections and summary, the workspace's params, seeds 0 and 1) run on a
    local Ray of the same CPUs, then with the local executor: each one's wall time, and Ray's
    start and stop (``ray.init`` and ``ray.shutdown``) apart from its tasks."""
    import tempfile
    import time
    from pathlib import Path

    import ray

    from .sweep import sweep

    setting = [f"collect.steps_per_state={params.collect.steps_per_state}"]
    out = {"tasks": 2, "jobs": jobs, "stages": ["collect_summary"]}
    with tempfile.TemporaryDirectory(prefix="dpmpbkit-bench-sweep-") as tmp:
        files = {}
        for executor in ("ray", "local"):  # Ray first: any cold start (disk caches) is charged to it
            t0 = time.perf_counter()
            if executor == "ray":
                ray.init(num_cpus=jobs, include_dashboard=False, log_to_driver=False)
                out["ray_start_s"] = time.perf_counter() - t0
            t1 = time.perf_counter()
            sweep("bench", setting, [0, 1], stages=out["stages"], executor=executor, jobs=jobs,
                  ablations_dir=Path(tmp) / executor, work_dir=Path(tmp) / f"work-{executor}", progress=lambda _: None)
            out[f"{executor}_tasks_s"] = time.perf_counter() - t1
            if executor == "ray":
                t2 = time.perf_counter()
                ray.shutdown()
                out["ray_stop_s"] = time.perf_counter() - t2
            out[f"{executor}_s"] = time.perf_counter() - t0
            files[executor] = sorted((p.relative_to(Path(tmp) / executor), p.read_bytes())
                                     for p in (Path(tmp) / executor).rglob("*.json") if p.name != "manifest.json")
    out["ray_over_local"] = out["ray_s"] / out["local_s"]
    out["ray_tasks_over_local"] = out["ray_tasks_s"] / out["local_s"]
    # the local executor's wall time from which the whole Ray run (start, tasks at this ratio, stop) is <= 1.1 x
    fixed, ratio = out["ray_start_s"] + out["ray_stop_s"], out["ray_tasks_over_local"]
    out["local_s_for_1_1"] = fixed / (1.1 - ratio) if ratio < 1.1 else None
    out["same_files"] = files["local"] == files["ray"]
    return out


def print_sweep(params) -> dict:
    """Run :func:`bench_sweep`, print it and keep it in metrics/bench.json."""
    r = bench_sweep(params)
    print(f"a sweep of {r['tasks']} tasks ({', '.join(r['stages'])} and what it needs), {r['jobs']} at a time")
    print(f"  local executor          {r['local_s']:8.1f} s wall")
    print(f"  Ray, local, same CPUs   {r['ray_s']:8.1f} s wall ({r['ray_over_local']:.2f} x the local "
          f"executor's): start {r['ray_start_s']:.1f} s, tasks {r['ray_tasks_s']:.1f} s "
          f"({r['ray_tasks_over_local']:.2f} x), stop {r['ray_stop_s']:.1f} s")
    if r["local_s_for_1_1"] is not None:
        print(f"  Ray within 1.1 x for a sweep of {r['local_s_for_1_1']:.0f} s or more (local), at this task ratio")
    else:
        print("  Ray's tasks alone take more than 1.1 x the local executor's")
    print(f"  same metric files       {'yes' if r['same_files'] else 'NO'}")
    old = read_json("metrics/bench.json") if os.path.exists("metrics/bench.json") else {}
    write_json("metrics/bench.json", {**old, "sweep": {**r, "cpu": cpu_model()}})
    return r
