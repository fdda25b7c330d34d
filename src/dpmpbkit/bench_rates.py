"""``python -m dpmpbkit bench control --rate HZ ...``: the balance controller at E10's control
rates (``control_rate``), with that rate's model if it has been trained, at the paper's N_step
and the rate's long horizon: the control step (carry included) plus one online PB update
(its buffer of the same seconds as at 5 Hz, :func:`dpmpbkit.config.rate_online`) against
half the control period; added to ``metrics/bench.json`` under ``rates``."""

from __future__ import annotations

import dataclasses
import os
import sys

from .bench import bench_control


def bench_rates(params, rates_hz: list[float]) -> dict:
    """Per control rate of E10 (rate name -> figures): the control step at the paper's N_step
    and at the rate's long horizon, with the online update, against half the period."""
    from pathlib import Path

    from .config import rate_online
    from .names import rate_model_run, rate_name

    periods = params.control_rate.periods_s
    names = [rate_name(p) for p in periods]
    out = {}
    for hz in rates_hz:
        name = rate_name(1.0 / hz)
        if name not in names:
            raise ValueError(f"{hz:g} Hz is not a control rate of control_rate.periods_s ({', '.join(names)})")
        i = names.index(name)
        path = Path("data/models") / f"{'proposed' if i == 0 else rate_model_run(periods[i])}.pt"
        online = rate_online(i, params.online, params.control_rate)
        row = {"period_ms": periods[i] * 1e3, "budget_ms": periods[i] * 1e3 / 2,
               "online_buffer_samples": online.n_max, "online_buffer_s": online.n_max * periods[i],
               "model": str(path) if path.exists() else "untrained / proposed, paper sizes", "horizons": {}}
        for n_step in dict.fromkeys((params.control.n_step, params.control_rate.long_horizon_steps[i])):
            r = bench_control(params, steps=300, reference_steps=max(2, 60 // n_step),
                              control=dataclasses.replace(params.control, n_step=n_step),
                              model_path=path if path.exists() else None, online=online)
            total = r["control_ms_p90"] + r["online_update_ms_median"]
            row["horizons"][str(n_step)] = {"control_ms_p90": r["control_ms_p90"],
                                           "control_ms_median": r["control_ms_median"],
                                           "online_update_ms_median": r["online_update_ms_median"],
                                           "step_and_update_ms": total, "fits": bool(total <= row["budget_ms"]),
                                           "reference_ms_median": r["reference_ms_median"], "speedup": r["speedup"]}
        out[name] = row
    return out


def print_rates(params, rates_hz: list[float]) -> int:
    from .io import read_json, write_json

    try:
        rates = bench_rates(params, rates_hz)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    c = params.control
    print(f"balance control at E10's rates, one thread (N_batch={c.n_batch}, N_epoch={c.n_epoch}); "
          "step p90 + one online PB update against half the period")
    for name, row in rates.items():
        print(f"  {name:>6s} (period {row['period_ms']:.0f} ms, budget {row['budget_ms']:.1f} ms; {row['model']}; "
              f"online buffer {row['online_buffer_samples']} samples = {row['online_buffer_s']:.1f} s)")
        for n, h in row["horizons"].items():
            print(f"    N_step {n:>3s}: step {h['control_ms_median']:6.2f} ms median, {h['control_ms_p90']:6.2f} p90; "
                  f"+ update {h['online_update_ms_median']:.2f} = {h['step_and_update_ms']:6.2f} ms "
                  f"{'fits' if h['fits'] else 'DOES NOT FIT'}; paper-style reference {h['reference_ms_median']:8.1f} ms "
                  f"({h['speedup']:.0f} x)")
    bench = read_json("metrics/bench.json") if os.path.exists("metrics/bench.json") else {}
    bench["rates"] = dict(bench.get("rates", {}), **rates)
    write_json("metrics/bench.json", bench)
    return 0
