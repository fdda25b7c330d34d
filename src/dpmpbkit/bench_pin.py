"""What pinning the numerics costs (:mod:`dpmpbkit.numerics`): ``python -m dpmpbkit bench pin``.

The compiled trainer's step and the balance controller's step (with one online update), measured
in fresh processes alternately with the pinned target (x86-64-v3, numpy's AVX-512 loops off, torch at
AVX2) and with the host's own (numba's host CPU and features, every library free), twice each, so that
a change of this VM's speed hits both. Written into ``metrics/bench.json`` under ``pin``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np

ROUNDS = 2


def host_env() -> dict[str, str]:
    """The environment that lets every library pick its code by this host (the pin's opposite)."""
    import llvmlite.binding as ll

    features = ll.get_host_cpu_features().flatten()
    return {**os.environ, "NUMBA_CPU_NAME": ll.get_host_cpu_name(), "NUMBA_CPU_FEATURES": features,
            "ATEN_CPU_CAPABILITY": "avx512" if "+avx512f" in features else "avx2",
            "MKL_CBWR": "AUTO", "ONEDNN_MAX_CPU_ISA": "ALL", "NPY_DISABLE_CPU_FEATURES": ""}


def measure_here() -> dict:
    """In this process: the compiled and autograd training step (plain, ms) and the control step and online update."""
    from .bench import bench_control
    from .bench_train import bench_train_step
    from .config import load_params
    from .numerics import check

    params = load_params("params.yaml")
    step = bench_train_step(params, steps=60)["runs"]["plain"]
    control = bench_control(params, steps=300, reference_steps=3)
    import numba

    return {"numba_cpu": numba.config.CPU_NAME, "unpinned": check(),
            "train_compiled_ms": step["compiled"]["step_ms"], "train_autograd_ms": step["autograd"]["step_ms"],
            "control_ms": control["control_ms_median"], "online_update_ms": control["online_update_ms_median"]}


def _run(env: dict | None) -> dict:
    out = subprocess.run([sys.executable, "-c", "import json; from dpmpbkit.bench_pin import measure_here; "
                          "print(json.dumps(measure_here()))"], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def bench_pin() -> dict:
    """Pinned against host, alternately (module docstring): the median of each figure, and host / pinned."""
    runs: dict[str, list[dict]] = {"pinned": [], "host": []}
    for _ in range(ROUNDS):
        runs["pinned"].append(_run(None))
        runs["host"].append(_run(host_env()))
    keys = ("train_compiled_ms", "train_autograd_ms", "control_ms", "online_update_ms")
    out = {side: {k: float(np.median([r[k] for r in rs])) for k in keys} for side, rs in runs.items()}
    out["host"]["numba_cpu"] = runs["host"][0]["numba_cpu"]
    out["pinned"]["numba_cpu"] = runs["pinned"][0]["numba_cpu"]
    out["pinned_over_host"] = {k: out["pinned"][k] / out["host"][k] for k in keys}
    return out


def print_pin() -> dict:
    """Print :func:`bench_pin`'s figures; return them."""
    r = bench_pin()
    print(f"pinned numerics ({r['pinned']['numba_cpu']}) against the host's own ({r['host']['numba_cpu']}), "
          f"fresh processes, {ROUNDS} rounds each, one thread")
    for key, what in (("train_compiled_ms", "compiled training step"), ("train_autograd_ms", "autograd training step"),
                      ("control_ms", "balance control step"), ("online_update_ms", "online PB update")):
        print(f"  {what:<24} pinned {r['pinned'][key]:7.2f} ms, host {r['host'][key]:7.2f} ms: "
              f"{r['pinned_over_host'][key]:.2f} x")
    return r
