"""Benchmarks that print figures: ``python -m dpmpbkit.bench [sim]``.

``sim``: the simulator's real-time factor on one core (standing, and stepping with
changing commands as in collection) and the wall time of one method's collection of the
9 simulated body states.
"""

from __future__ import annotations

import sys
import time

import numpy as np


def bench_sim(params) -> dict:

    from .collection import collect, sim_body_states
    from .config import COLLECTION_METHODS
    from .sim import BodyState, Humanoid

    robot = Humanoid(params.robot, params.shoes, BodyState(shoe=params.collect.shoe), seed=0)
    robot.reset()
    n_control = 300
    rng = np.random.default_rng(0)
    commands = np.clip(np.cumsum(rng.uniform(-0.005, 0.005, n_control)), -0.02, 0.02)
    t0 = time.perf_counter()
    for u in commands:
        robot.step(float(u))
    wall = time.perf_counter() - t0
    sim_time = n_control * params.robot.control_period_s
    t0 = time.perf_counter()
    dataset = collect("proposed", sim_body_states(params), params, COLLECTION_METHODS.index("proposed"), progress=False)
    collect_wall = time.perf_counter() - t0
    n_states = len(dataset.body_states)
    return {
        "physics_step_us": wall / (n_control * robot.physics_steps_per_control) * 1e6,
        "real_time_factor": sim_time / wall,
        "collect_proposed_s": collect_wall,
        "collect_robot_time_s": n_states * params.collect.steps_per_state * params.robot.control_period_s,
        "collect_falls": int(dataset.falls.sum()),
    }


def main(parts: list[str] | None = None) -> int:
    from .config import load_params

    parts = parts or ["sim"]
    params = load_params("params.yaml")
    for part in parts:
        if part == "sim":
            r = bench_sim(params)
            print("simulator (one core, dt = %.1f ms)" % (params.robot.timestep_s * 1e3))
            print(f"  physics step            {r['physics_step_us']:8.1f} us")
            print(f"  real-time factor        {r['real_time_factor']:8.1f} x")
            print(f"  collection, proposed    {r['collect_proposed_s']:8.1f} s wall for "
                  f"{r['collect_robot_time_s']:.0f} s of robot time (+ settling after resets), "
                  f"{r['collect_falls']} falls")
        else:
            print(f"unknown benchmark part {part!r}; known: sim", file=sys.stderr)
            return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
