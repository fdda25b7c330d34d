"""``python -m dpmpbkit bench control --rate HZ ...``: the balance controller at E10's control
rates (``control_rate``). At a rate with a model of its own (if it has been trained), at the
paper's N_step and the rate's long horizon, the control step (carry included) plus one online
PB update (its buffer of the same seconds as at 5 Hz, :func:`dpmpbkit.config.rate_online`);
and every slower rate's model re-planned every period (:class:`~dpmpbkit.control.MultiRateController`,
E10's ``dpmpb_<rate>_model`` runs), its step alone: each against half the control period;
added to ``metrics/bench.json`` under ``rates``."""

from __future__ import annotations

import dataclasses
import os
import sys

from .bench import bench_control


def _setting(r: dict, budget_ms: float, **what) -> dict:
    total = r["control_ms_p90"] + r["online_update_ms_median"] if "online_update_ms_median" in r else r["control_ms_p90"]
    return {**what, **{k: r[k] for k in ("control_ms_p90", "control_ms_median", "reference_ms_median", "speedup",
                                        "online_update_ms_median") if k in r},
            "step_and_update_ms": total, "fits": bool(total <= budget_ms)}


def bench_rates(params, rates_hz: list[float]) -> dict:
    """Per control rate of E10 (rate name -> figures): each of its DPMPB settings (its own model
    at the paper's N_step and the long horizon, with the online update; each slower rate's model
    re-planned every period) against half the period."""
    from pathlib import Path

    from .config import rate_online
    from .names import rate_name, replanned_run
    from .stages.e10_control_rate import rate_model_file, replanned_model_steps

    periods = params.control_rate.periods_s
    names = [rate_name(p) for p in periods]
    models = {i: Path("data/models") / rate_model_file(i, periods[i])
              for i in range(len(periods)) if params.control_rate.own_model(i)}
    out = {}
    for hz in rates_hz:
        name = rate_name(1.0 / hz)
        if name not in names:
            raise ValueError(f"{hz:g} Hz is not a control rate of control_rate.periods_s ({', '.join(names)})")
        i = names.index(name)
        row = {"period_ms": periods[i] * 1e3, "budget_ms": periods[i] * 1e3 / 2, "settings": {}}
        if i in models:
            path = models[i]
            online = rate_online(i, params.online, params.control_rate)
            row.update({"online_buffer_samples": online.n_max, "online_buffer_s": online.n_max * periods[i],
                        "model": str(path) if path.exists() else "untrained / proposed, paper sizes"})
            for n_step in dict.fromkeys((params.control.n_step, params.control_rate.long_horizon_steps[i])):
                r = bench_control(params, steps=300, reference_steps=max(2, 60 // n_step),
                                  control=dataclasses.replace(params.control, n_step=n_step),
                                  model_path=path if path.exists() else None, online=online)
                row["settings"][f"N_step {n_step}"] = _setting(r, row["budget_ms"], n_step=n_step, model_steps=1)
        for j, path in models.items():
            if periods[j] > periods[i]:  # as E10 runs it
                k = replanned_model_steps(periods[j], periods[i])
                r = bench_control(params, steps=300, reference_steps=max(2, 60 // params.control.n_step),
                                  model_path=path if path.exists() else None, model_steps=k,
                                  with_online=False)  # E10 adapts no p on a re-planned slower model
                row["settings"][replanned_run(periods[j])] = _setting(r, row["budget_ms"], n_step=params.control.n_step,
                                                                       model_steps=k, model=str(path))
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
        own = (f"{row['model']}; online buffer {row['online_buffer_samples']} samples = {row['online_buffer_s']:.1f} s"
               if "model" in row else "no model of its own")
        print(f"  {name:>6s} (period {row['period_ms']:.0f} ms, budget {row['budget_ms']:.1f} ms; {own})")
        for setting, h in row["settings"].items():
            update = (f"+ update {h['online_update_ms_median']:.2f} = {h['step_and_update_ms']:6.2f} ms"
                      if "online_update_ms_median" in h else f"(no online update) {h['step_and_update_ms']:6.2f} ms")
            print(f"    {setting:>16s}: step {h['control_ms_median']:6.2f} ms median, {h['control_ms_p90']:6.2f} p90; "
                  f"{update} {'fits' if h['fits'] else 'DOES NOT FIT'}; paper-style reference "
                  f"{h['reference_ms_median']:8.1f} ms ({h['speedup']:.0f} x)")
    bench = read_json("metrics/bench.json") if os.path.exists("metrics/bench.json") else {}
    bench["rates"] = dict(bench.get("rates", {}), **rates)
    write_json("metrics/bench.json", bench)
    return 0
