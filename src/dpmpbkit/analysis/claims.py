"""The paper's claims (SPEC section 8) checked against our metric files, over one or more seeds.

:func:`evaluate_claims` takes the metric files of each whole-pipeline run (one dict of
file name -> content per seed) and returns one row per claim: what the paper says,
what we measured (mean ± standard deviation over seeds), and in how many seeds it held.
A claim holds only if it holds in every seed. Claims whose metrics are missing (an
experiment not built yet) are reported as not measured, never as holding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..names import METRIC_FILES, cost_variant_run, metric_file, shoe_state_key, wrong_pb_run, wrong_pb_state
from .metrics import clearly_below, exceeds_two_se, sample_std
from .tables import markdown_table


# the metric files the claims read (metrics/<name>.json)
MYOLEG = "E11/"  # the paper's claims measured again on MyoLeg (E11): "E11/C4 ...", ...


def read_metric_files(metrics_dir) -> dict:
    """metrics/<name>.json of every file the claims read that exists, by name."""
    from pathlib import Path

    from ..io import read_json

    files = {}
    for name in METRIC_FILES:
        path = Path(metrics_dir) / f"{name}.json"
        if path.exists():
            files[name] = read_json(path)
    return files


@dataclass
class ClaimRow:
    claim: str
    paper: str
    ours: str
    held: int  # seeds in which it held
    seeds: int  # seeds measured (0: not measured)

    @property
    def verdict(self) -> str:
        if self.seeds == 0:
            return "not measured"
        if self.held == self.seeds:
            return "holds" if self.seeds == 1 else f"holds ({self.held}/{self.seeds} seeds)"
        if self.held == 0:
            return "does not hold" if self.seeds == 1 else f"does not hold (0/{self.seeds} seeds)"
        return f"does not hold ({self.held}/{self.seeds} seeds)"


def _ms(values) -> str:
    values = np.asarray(values, dtype=float)
    if len(values) == 0:
        return "n/a"
    if len(values) == 1:
        return f"{values[0]:.3g}"
    return f"{values.mean():.3g} ± {sample_std(values):.2g}"


def _get(run: dict, path: str):
    node = run
    for key in path.split("/"):
        if not isinstance(node, dict) or key not in node:
            return None
        node = node[key]
    return node


def _collect(runs: list[dict], paths: list[str]):
    """Per seed, the values at ``paths``; seeds missing any of them are dropped."""
    out = []
    for run in runs:
        vals = [_get(run, p) for p in paths]
        if all(v is not None for v in vals):
            out.append([float(v) for v in vals])
    return np.array(out).reshape(len(out), len(paths))


def _clearly_greater(runs: list[dict], a: str, b: str, metric: str = "E_z") -> np.ndarray:
    """Per seed: is control run ``a``'s metric above ``b``'s by more than twice the standard
    error of the difference (from the spread over trials)? Seeds missing either are dropped."""
    out = []
    for run in runs:
        ra, rb = _get(run, f"control/{a}"), _get(run, f"control/{b}")
        if ra is None or rb is None or metric not in ra or metric not in rb:
            continue
        out.append(clearly_below(rb, ra, metric))
    return np.array(out, dtype=bool)


def _online_error(run: dict, method: str):
    states = _get(run, f"online/{method}")
    if not states:
        return None
    return float(np.mean([v["state_error_deg"] for v in states.values()]))


def evaluate_claims(runs: list[dict], wrong_pb_states_deg) -> list[ClaimRow]:
    """One row per claim C1-C10 from the metric files of each seed's run.

    ``runs``: per seed, {"collect": ..., "pb": ..., "online": ..., "control": ..., "shoes": ...}
    as read from metrics/*.json; ``wrong_pb_states_deg``: the two (spine, offset) states of
    E6 (params.yaml's push.wrong_pb_states_deg).
    """
    return (_learning_claims(runs) + _push_claims(runs, wrong_pb_states_deg) + [_shoe_claim(runs), _rate_claim(runs)]
            + _generalisation_claims(runs) + _myoleg_claims(runs))


def _learning_claims(runs: list[dict]) -> list[ClaimRow]:
    """C1-C3 from each run's ``collect``, ``pb`` and ``online`` files (E1-E4)."""
    rows = []
    v = _collect(runs, ["collect/random/command_step_growth", "collect/gradual/command_step_growth",
                        "collect/proposed/command_step_growth", "collect/proposed/command_step_modulation"])
    v_mod_g = _collect(runs, ["collect/gradual/command_step_modulation"])
    held = int(np.sum((np.abs(v[:, 0] - 1) < 0.25) & (v[:, 1] > 1.5) & (v[:, 2] > 1.5)
                      & (v[:, 3] > v_mod_g[:, 0] + 0.2)))
    rows.append(ClaimRow(
        "C1 Random moves strongly throughout; Gradual grows; Proposed grows with violent and slow phases",
        "by eye (Fig. sim-collect)",
        f"late/early mean command step: Random {_ms(v[:, 0])}, Gradual {_ms(v[:, 1])}, Proposed {_ms(v[:, 2])}; "
        f"phase contrast Proposed {_ms(v[:, 3])} vs Gradual {_ms(v_mod_g[:, 0])}",
        held, len(v)))

    v = _collect(runs, ["pb/random/procrustes_disparity", "pb/gradual/procrustes_disparity",
                        "pb/proposed/procrustes_disparity"])
    held = int(np.sum((v[:, 0] > v[:, 1]) & (v[:, 1] > v[:, 2])))
    rows.append(ClaimRow("C2 PB self-organises; distortion Random > Gradual > Proposed",
                         "by eye (Fig. sim-pb)",
                         f"Procrustes disparity R {_ms(v[:, 0])}, G {_ms(v[:, 1])}, P {_ms(v[:, 2])}", held, len(v)))

    errs = [[_online_error(r, m) for m in ("random", "gradual", "proposed")] for r in runs]
    v = np.array([e for e in errs if None not in e], dtype=float).reshape(-1, 3)
    held = int(np.sum((v[:, 0] > v[:, 1]) & (v[:, 1] > v[:, 2])))
    rows.append(ClaimRow("C3 Online p approaches the matching state; accuracy Random < Gradual < Proposed",
                         "by eye (Fig. sim-pb)",
                         f"state read off online p, error [deg] R {_ms(v[:, 0])}, G {_ms(v[:, 1])}, P {_ms(v[:, 2])}",
                         held, len(v)))
    return rows


def _push_claims(runs: list[dict], wrong_pb_states_deg) -> list[ClaimRow]:
    """C4-C9 from each run's ``control`` file (E5-E7)."""
    rows = []
    # Comparisons of E_z (E_f) count only when the gap exceeds twice its standard error
    # over the trials ("clearly"); a gap inside the trial-to-trial spread is no evidence.
    v = _collect(runs, ["control/proposed/E_z", "control/none/E_z"])
    ok = _clearly_greater(runs, "none", "proposed")
    rows.append(ClaimRow("C4 E_z(Proposed) clearly < E_z(None)", "smaller than None (sim values only in Fig. sim-control1)",
                         f"{_ms(v[:, 0])} vs {_ms(v[:, 1])}", int(ok.sum()), len(ok)))

    v = _collect(runs, ["control/pd1/E_z", "control/pd2/E_z", "control/none/E_z", "control/pd_tuned/E_z"])
    ok = ~_clearly_greater(runs, "none", "pd1") & ~_clearly_greater(runs, "none", "pd2")
    rows.append(ClaimRow("C5 PD1, PD2 not clearly better than None", "PD1, PD2 no better than None",
                         f"PD1 {_ms(v[:, 0])}, PD2 {_ms(v[:, 1])}, None {_ms(v[:, 2])}; "
                         f"our tuned PD {_ms(v[:, 3])}", int(ok.sum()), len(ok)))

    v = _collect(runs, ["control/random/E_z", "control/gradual/E_z", "control/proposed/E_z"])
    ok = _clearly_greater(runs, "random", "proposed") & _clearly_greater(runs, "gradual", "proposed")
    rows.append(ClaimRow("C6 Random and Gradual models: clearly higher E_z than Proposed", "oscillate, higher E_z",
                         f"R {_ms(v[:, 0])}, G {_ms(v[:, 1])}, P {_ms(v[:, 2])}", int(ok.sum()), len(ok)))

    (s1, o1), (s2, o2) = wrong_pb_states_deg
    wrong1, wrong2 = wrong_pb_run(s1, o1), wrong_pb_run(s2, o2)
    v = _collect(runs, [f"control/{wrong1}/E_z", f"control/{wrong2}/E_z", "control/proposed/E_z"])
    ok = _clearly_greater(runs, wrong1, "proposed") & _clearly_greater(runs, wrong2, "proposed")
    rows.append(ClaimRow("C7 Both wrong PBs: clearly higher E_z than the correct PB", "higher E_z",
                         f"p of ({s1:g}, {o1:g}) {_ms(v[:, 0])}, p of ({s2:g}, {o2:g}) {_ms(v[:, 1])}, "
                         f"correct {_ms(v[:, 2])}", int(ok.sum()), len(ok)))

    # C8 and C9 compare the paper's weightings: (C_f, C_u) = (0, 3), (0, 10) and (1, 3).
    base, cu10, cf1 = cost_variant_run(0, 3), cost_variant_run(0, 10), cost_variant_run(1, 3)
    v = _collect(runs, [f"control/{cu10}/E_z", f"control/{base}/E_z", "control/none/E_z"])
    ok = _clearly_greater(runs, cu10, base) & ~_clearly_greater(runs, cu10, "none")
    rows.append(ClaimRow("C8 C_u 3 -> 10 moves z_x toward None (E_z clearly up, not past None)",
                         "E_z between C_u = 3 and None",
                         f"C_u=10 {_ms(v[:, 0])}, C_u=3 {_ms(v[:, 1])}, None {_ms(v[:, 2])}", int(ok.sum()), len(ok)))

    v = _collect(runs, [f"control/{cf1}/E_f", f"control/{base}/E_f"])
    ratio = v[:, 0] / v[:, 1]
    ok = _clearly_greater(runs, base, cf1, metric="E_f")
    rows.append(ClaimRow("C9 C_f 0 -> 1 clearly lowers E_f", "E_f falls to 0.674 (smaller than with C_f = 0)",
                         f"E_f {_ms(v[:, 0])} N vs {_ms(v[:, 1])} N (ratio {_ms(ratio)})", int(ok.sum()), len(ok)))

    return rows


def _myoleg_claims(runs: list[dict]) -> list[ClaimRow]:
    """C1-C9, C12 and C13 (ours) on MyoLeg (E11), from its files myoleg_<name>.json; the rows
    measured on our robot too start with :data:`MYOLEG`."""
    def of(name: str) -> str:
        return metric_file(name, "myoleg")

    learning = [{name: r[of(name)] for name in ("collect", "pb", "online")} for r in runs
                if all(of(name) in r for name in ("collect", "pb", "online"))]
    myoleg = [{"control": r[of("control")], **({"generalisation": r[of("generalisation")]}
                                                if of("generalisation") in r else {})}
              for r in runs if of("control") in r]
    wrong = sorted({k for r in myoleg for k in r["control"] if k.startswith("proposed_pb_")})
    rows = _learning_claims(learning) if learning else []
    rows += _push_claims(myoleg, [wrong_pb_state(k) for k in wrong]) if len(wrong) == 2 else []
    rows += _generalisation_claims(myoleg) if any("generalisation" in r for r in myoleg) else []
    for row in rows:
        row.claim = MYOLEG + row.claim
    measured = [r["generalisation"]["summary"] for r in myoleg if "generalisation" in r]
    per_seed = [(s["ours_online"], s["pd_tuned"]) for s in measured if "ours_online" in s]
    held = sum(int(m["mean_ratio_minus_pd_se"] is not None
                   and exceeds_two_se(-m["mean_ratio_minus_pd"], m["mean_ratio_minus_pd_se"])
                   and m["states_worse_than_none"] == 0 and m["falls"] == 0) for m, _ in per_seed)
    ours = ("not measured" if not per_seed else
            f"mean E_z/E_z(None): DPMPB {_ms([m['mean_ratio'] for m, _ in per_seed])}, tuned PD "
            f"{_ms([pd['mean_ratio'] for _, pd in per_seed])} (difference {_ms([m['mean_ratio_minus_pd'] for m, _ in per_seed])}"
            f", SE over states {_ms([m['mean_ratio_minus_pd_se'] or 0.0 for m, _ in per_seed])}); states clearly worse "
            f"than None {_ms([m['states_worse_than_none'] for m, _ in per_seed])} of {per_seed[0][0]['states']}; falls "
            f"DPMPB {_ms([m['falls'] for m, _ in per_seed])}, tuned PD {_ms([pd['falls'] for _, pd in per_seed])}")
    rows.append(ClaimRow("C13 (ours, E11) on MyoLeg, DPMPB with online p (ours design) clearly beats the tuned PD on "
                         "average over the E9 grid, with no state clearly worse than None and no falls",
                         "the paper's promise on a musculoskeletal model we did not write", ours, held, len(per_seed)))
    return rows


def _rate_claim(runs: list[dict]) -> ClaimRow:
    """C11 (the paper's limitation section, E10): faster control responds faster to a push:
    DPMPB (the best of its runs: the horizons of that rate's own model where it has one, and each
    slower rate's model re-planned every period) at the fastest rate has a clearly lower
    time-integral E_z than DPMPB at the base rate."""
    measured = [r["control_rate"] for r in runs if "control_rate" in r]
    text = "C11 (E10) faster control responds faster to a push: DPMPB at the fastest rate clearly below DPMPB at 5 Hz"
    paper = "limitation: ~15 Hz no better than 5 Hz; ~100 Hz would respond faster (not run)"
    if not measured:
        return ClaimRow(text, paper, "not measured", 0, 0)
    parts = []
    for rate in sorted(measured[0]["rates"], key=lambda r: measured[0]["rates"][r]["rate_hz"]):  # JSON sorts keys
        ez = [m["summary"]["E_z_integral_ms"][rate] for m in measured]
        best = [e[m["summary"]["best_dpmpb"][rate]] for e, m in zip(ez, measured)]
        parts.append(f"{rate}: DPMPB {_ms(best)}, PD {_ms([e['pd_tuned'] for e in ez])}, None {_ms([e['none'] for e in ez])}")
    held = sum(int(m["summary"]["fastest_dpmpb_clearly_below_base"]) for m in measured)
    return ClaimRow(text, paper, "integral E_z [m s]: " + "; ".join(parts), held, len(measured))


def _generalisation_claims(runs: list[dict]) -> list[ClaimRow]:
    """C12 (ours, E9), per design: DPMPB with online p is not clearly worse than None at any
    grid state, never falls, and is better on average (mean E_z / E_z(None) < 1)."""
    measured = [r["generalisation"]["summary"] for r in runs if "generalisation" in r]
    designs = sorted({k[: -len("_online")] for s in measured for k in s if k.endswith("_online")},
                     key=lambda d: (d != "paper", d != "ours", d))
    rows = []
    for design in designs or ["paper", "ours"]:
        per_seed = [s[f"{design}_online"] for s in measured if f"{design}_online" in s]
        held = sum(int(m["states_worse_than_none"] == 0 and m["falls"] == 0 and m["mean_ratio"] < 1)
                   for m in per_seed)
        ours = ("not measured" if not per_seed else
                f"mean E_z/E_z(None) {_ms([m['mean_ratio'] for m in per_seed])}, worst "
                f"{_ms([m['worst_ratio'] for m in per_seed])}; states clearly worse / better than None "
                f"{_ms([m['states_worse_than_none'] for m in per_seed])} / "
                f"{_ms([m['states_better_than_none'] for m in per_seed])} of {per_seed[0]['states']}; falls "
                f"{_ms([m['falls'] for m in per_seed])}")
        rows.append(ClaimRow(f"C12 (ours, E9, {design} design) DPMPB with online p no worse than None at every grid "
                             "state (trained or not), no falls, and better on average",
                             "the paper's promise: balance control that keeps working when the body changes",
                             ours, held, len(per_seed)))
    return rows


def _shoe_claim(runs: list[dict]) -> ClaimRow:
    """C10: PBs cluster by shoe; Hard-White's online p lands nearest Hard-Bare; online p
    approaches the matching trained state; E_z(Proposed) clearly < E_z(None) on both pushes."""
    held, parts = 0, []
    measured = [r["shoes"] for r in runs if "shoes" in r]
    for s in measured:
        sil = s.get("silhouette_by_shoe", float("nan"))
        hw = s.get("online", {}).get(shoe_state_key("Hard-White/Z"), {}).get("nearest_shoe")
        approach = [o["dist_to_matching_trained_pb"] < o["start_dist_to_matching_trained_pb"]
                    for o in s.get("online", {}).values() if "dist_to_matching_trained_pb" in o]
        better = []
        for state, row in s.get("pushes", {}).items():
            a, b = row["none"], row["proposed"]
            better.append(clearly_below(b, a))
        held += int(sil > 0.25 and hw == "Hard-Bare" and all(approach) and len(better) > 0 and all(better))
        parts.append((sil, hw, sum(approach), len(approach), s.get("pushes", {}), s.get("silhouette_by_sole", np.nan)))
    if not measured:
        return ClaimRow("C10 (E8) PBs cluster by shoe; Hard-White near Hard-Bare; online p approaches; "
                        "E_z(Proposed) < E_z(None) on both", "0.296 vs 0.349 Hard-Bare, 0.246 vs 0.322 Soft-Pink "
                        "(real robot)", "not measured", 0, 0)
    sil = [p[0] for p in parts]
    hw = ", ".join(sorted({str(p[1]) for p in parts}))
    pushes = parts[0][4]
    ez = "; ".join(
        f"{state.replace('_', '/')}: Proposed {_ms([p[4][state]['proposed']['E_z'] for p in parts])} vs None "
        f"{_ms([p[4][state]['none']['E_z'] for p in parts])}" for state in pushes)
    return ClaimRow("C10 (E8) PBs cluster by shoe (silhouette > 0.25); Hard-White's online p nearest Hard-Bare; "
                    "online p approaches the matching state; E_z(Proposed) clearly < E_z(None) on both pushes",
                    "0.296 vs 0.349 Hard-Bare, 0.246 vs 0.322 Soft-Pink (real robot)",
                    f"silhouette by shoe {_ms(sil)} (by hard/soft sole {_ms([p[5] for p in parts])}); "
                    f"Hard-White nearest {hw}; online p closer to its state in "
                    f"{sum(p[2] for p in parts)}/{sum(p[3] for p in parts)} runs; {ez}", held, len(measured))


def render_markdown(rows: list[ClaimRow], seeds: list[int]) -> str:
    """The claims table as Markdown."""
    if len(seeds) == 1:
        head = f"Measured with seed {seeds[0]} (one whole-pipeline run; spread over seeds: `claims --seeds`).\n\n"
    else:
        head = f"Measured over seeds {', '.join(map(str, seeds))} (mean ± standard deviation over seeds).\n\n"
    return head + markdown_table(["claim", "paper", "ours", "verdict"],
                                 [[r.claim, r.paper, r.ours, r.verdict] for r in rows]) + "\n"


def render_verdicts(rows: list[ClaimRow], seeds: list[int]) -> str:
    """The claims and their verdicts alone, one line each (the README's short table)."""
    return markdown_table([f"claim (seeds {', '.join(map(str, seeds))})", "verdict"],
                          [[r.claim, "**" + r.verdict + "**" if r.held == r.seeds and r.seeds else r.verdict]
                           for r in rows]) + "\n"


def per_seed_rows(runs: list[dict], wrong_pb_states_deg) -> list[tuple[str, list]]:
    """The headline numbers of each seed's run, (label, one value per seed), for the table
    under the claims (missing values are None)."""
    rows = [(f"E_z [m], {label}", [_get(r, f"control/{name}/E_z") for r in runs])
            for label, name in (("None", "none"), ("Proposed", "proposed"), ("Gradual", "gradual"),
                                ("Random", "random"), ("tuned PD", "pd_tuned"),
                                *((f"wrong p from ({s:g}, {o:g})", wrong_pb_run(s, o)) for s, o in wrong_pb_states_deg))]
    rows += [(f"Procrustes disparity, {m}", [_get(r, f"pb/{m}/procrustes_disparity") for r in runs])
             for m in ("random", "gradual", "proposed")]
    designs = sorted({k[: -len("_online")] for r in runs for k in (_get(r, "generalisation/summary") or {})
                      if k.endswith("_online")}, key=lambda d: (d != "paper", d != "ours", d))
    for d in designs:
        for key, label in (("mean_ratio", "mean E_z/E_z(None)"), ("falls", "falls"),
                           ("states_worse_than_none", "states clearly worse than None")):
            rows.append((f"E9 {d} design, online p: {label}",
                         [_get(r, f"generalisation/summary/{d}_online/{key}") for r in runs]))
    return rows


def render_per_seed(runs: list[dict], seeds: list[int], wrong_pb_states_deg) -> str:
    """The per-seed numbers as Markdown (generated from the metric files, never typed)."""
    rows = [[label, *("n/a" if v is None else (f"{v:.3g}" if isinstance(v, float) else str(v)) for v in values)]
            for label, values in per_seed_rows(runs, wrong_pb_states_deg)]
    return markdown_table(["per seed", *(f"seed {s}" for s in seeds)], rows) + "\n"
