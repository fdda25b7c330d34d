"""The report (docs/report.md): the template docs/report.template.md rendered from the
metric files, every measured number a reference (:mod:`dpmpbkit.analysis.report`), with
the tables made here: this seed's claims, E9's designs, the benchmarks and the pipeline's
stage times (each with the CPU it ran on), and the committed ablations."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from ..analysis.claims import evaluate_claims, read_metric_files, render_markdown
from ..analysis.metrics import exceeds_two_se, mean_and_se
from ..analysis.report import Metrics, render
from ..analysis.tables import markdown_table
from ..io import write_text

ABLATIONS_DIR = "ablations"  # under the metrics folder: <name>/<variant>/seed-<n>/*.json and manifest.json


@dataclass
class ReportResult:
    text: str  # the rendered Markdown


def _g(value, digits: int = 3) -> str:
    return f"{value:.{digits}g}" if isinstance(value, float) else str(value)


def claims_table(metrics_dir: Path, seed: int, wrong_pb_states_deg) -> str:
    """The claims as this seed's metric files give them."""
    return render_markdown(evaluate_claims([read_metric_files(metrics_dir)], wrong_pb_states_deg), [seed])


def designs_table(metrics_dir: Path, designs: dict) -> str:
    """E9: every design and baseline over the grid (mean and worst E_z / E_z(None), states
    clearly better / worse than None, falls)."""
    summary = json.loads((metrics_dir / "generalisation.json").read_text(encoding="utf-8"))["summary"]
    rows = []
    for name, label in [("none", "None"), ("pd_tuned", "tuned PD (E5's gains)")] + [
            (f"{d}_{p}", f"{d} design, {'online' if p == 'online' else 'nearest trained'} p")
            for d in designs for p in ("online", "nearest")]:
        s = summary[name]
        rows.append([label, _g(s.get("mean_ratio", 1.0)), _g(s.get("worst_ratio", 1.0)),
                     s.get("states_better_than_none", "–"), s.get("states_worse_than_none", "–"), s["falls"]])
    return markdown_table(["controller", "mean E_z / E_z(None)", "worst", "states clearly better", "clearly worse",
                           "falls"], rows)


def body_changes_table(metrics_dir: Path) -> str:
    """E11: E_z with None after E5's push on MyoLeg for every body change, and its change from
    the nominal body in standard errors (metrics/myoleg_body_changes.json)."""
    changes = json.loads((metrics_dir / "myoleg_body_changes.json").read_text(encoding="utf-8"))["changes"]
    rows = []
    for name, m in sorted(changes.items(), key=lambda kv: kv[0] != "nominal"):  # nominal first
        if not m["stands"]:
            rows.append([name, "cannot stand still", "–", "–", "–"])
            continue
        change = "–" if name == "nominal" else f"{m['E_z_change']:+.3f} ({m['E_z_change'] / m['E_z_change_se']:+.1f} SE)"
        rows.append([name, f"{m['E_z']:.3f}", change, m["falls"], f"{m['standing_cop_forward_m'] * 100:.1f}"])
    return markdown_table(["body change", "E_z, None [m]", "change from nominal", "falls",
                           "standing CoP ahead of the ankle [cm]"], rows)


def body_changes_largest(metrics_dir: Path, n: int = 3) -> str:
    """E11: the ``n`` body changes that raise E_z (None) the most, in words."""
    changes = json.loads((metrics_dir / "myoleg_body_changes.json").read_text(encoding="utf-8"))["changes"]
    measured = sorted(((m["E_z"], name) for name, m in changes.items() if m["stands"] and name != "nominal"),
                      reverse=True)[:n]
    return ", ".join(f"{ez:.2f} m with {name}" for ez, name in measured)


def train_step_table(metrics_dir: Path) -> str:
    """``python -m dpmpbkit bench train``: one training step in parts, autograd against the compiled
    trainer (metrics/bench.json's train_step)."""
    step = json.loads((metrics_dir / "bench.json").read_text(encoding="utf-8")).get("train_step")
    if step is None or "speedup" not in next(iter(step["runs"].values())):
        return "(not measured yet: `python -m dpmpbkit bench train`)"
    rows = []
    for name, by in step["runs"].items():
        for trainer in ("autograd", "compiled"):
            m = by[trainer]
            forward = f"{m['forward_ms']:.2f}" if trainer == "autograd" else "(in the backward)"
            rows.append([name.replace("_", " "), trainer, forward, f"{m['backward_ms']:.2f}", f"{m['adamw_ms']:.2f}",
                         f"{m['step_ms']:.2f}", f"{m['gflops']:.1f}",
                         f"{by['speedup']:.2f} x" if trainer == "compiled" else ""])
    return (markdown_table(["training run", "trainer", "forward [ms]", "backward [ms]", "AdamW [ms]", "one step [ms]",
                            "GFLOP/s", "speed-up"], rows)
            + f"\n\nBatch {step['batch']} windows of {step['sequence_length']} steps, "
            f"{step['forward_macs_per_sample_step'] / 1e3:.0f} k multiply-adds per sample and step forward; "
            f"one thread of {cpu_of(step)}; the two trainers in alternate blocks of the same batches.")


def cpu_of(record: dict) -> str:
    return record.get("cpu") or "not recorded"


def bench_table(metrics_dir: Path) -> str:
    """``python -m dpmpbkit bench control`` and ``bench control --rate``: one control step."""
    path = metrics_dir / "bench.json"
    if not path.exists():
        return "No benchmark recorded (`python -m dpmpbkit bench control` writes metrics/bench.json)."
    b = json.loads(path.read_text(encoding="utf-8"))
    rows = [["5 Hz, N_step 6 (E5)", _g(b["control_ms_median"]), _g(b["control_ms_p90"]),
             _g(b["reference_ms_median"]), _g(b["speedup"]), _g(b["online_update_ms_median"]), "200", "–"]]
    for rate, r in sorted(b.get("rates", {}).items(), key=lambda kv: -kv[1]["period_ms"]):
        own_first = sorted(r["settings"].items(), key=lambda kv: (kv[1]["model_steps"] > 1,  # then the slowest model
                                                                  kv[1]["n_step"] if kv[1]["model_steps"] == 1
                                                                  else -kv[1]["model_steps"]))
        for setting, h in own_first:
            what = (f"N_step {h['n_step']}" if h["model_steps"] == 1 else
                    f"`{setting}` re-planned (N_step {h['n_step']}, a model step of {h['model_steps']} periods)")
            update = _g(h["online_update_ms_median"]) if "online_update_ms_median" in h else "(none)"
            rows.append([f"{1e3 / r['period_ms']:.3g} Hz, {what}", _g(h["control_ms_median"]), _g(h["control_ms_p90"]),
                         _g(h["reference_ms_median"]), _g(h["speedup"]), update,
                         _g(r["period_ms"]), "yes" if h["fits"] else "**no**"])
    return (markdown_table(["setting", "control step median [ms]", "p90 [ms]", "paper-style reference [ms]", "speed-up",
                            "online update [ms]", "period [ms]", "step p90 (+ update) within half the period"], rows)
            + f"\n\nCPU: {cpu_of(b)}; one thread.")


NOT_RECORDED = "No run recorded (`python tools/repro.py --record` writes metrics/pipeline_times.json)."


def _pipeline_times(metrics_dir: Path) -> dict | None:
    """metrics/pipeline_times.json (the last recorded full run), or None before the first."""
    path = metrics_dir / "pipeline_times.json"
    return json.loads(path.read_text(encoding="utf-8")) if path.exists() else None


def stage_times_table(metrics_dir: Path) -> str:
    """The pipeline's stage wall times of the last recorded full run (``tools/repro.py --record``)."""
    t = _pipeline_times(metrics_dir)
    if t is None:
        return NOT_RECORDED
    stages = sorted(t["stages_s"].items(), key=lambda kv: -kv[1])
    rows = [[f"`{name}`", f"{seconds:.0f}"] for name, seconds in stages]
    return (markdown_table(["stage", "wall time [s]"], rows)
            + f"\n\nAll {len(stages)} stages, {t['jobs']} at a time: {t['wall_s'] / 60:.1f} min of wall time, "
              f"{sum(t['stages_s'].values()) / 60:.1f} min of stage time; CPU: {cpu_of(t)}.")


TRAINING_STAGES = ("train@", "myoleg_train@", "rate_model@")  # dvc.yaml's stages that train a DPMPB


def stage_budget_table(metrics_dir: Path) -> str:
    """The recorded run's core time, trainings against the rest (a stage with a worker pool counted
    at its cores), and the wall time the rest alone would take on the run's cores with every
    training free: what a faster trainer can and cannot take off ``make repro``."""
    t = _pipeline_times(metrics_dir)
    if t is None:
        return NOT_RECORDED
    cores = t.get("stage_cores", {})
    core_s = {n: s * cores.get(n, 1) for n, s in t["stages_s"].items()}
    training = {n for n in core_s if n.startswith(TRAINING_STAGES)}
    groups = [("trainings (`" + "…`, `".join(TRAINING_STAGES) + "…`)", training),
              ("every other stage", set(core_s) - training), ("all", set(core_s))]
    rows = [[what, len(names), f"{sum(core_s[n] for n in names) / 60:.1f}",
             f"{sum(core_s[n] for n in names) / 60 / t['jobs']:.1f}"] for what, names in groups]
    pooled = ", ".join(f"`{n}` {c}" for n, c in sorted(cores.items())) or "none recorded"
    return (markdown_table(["stages", "n", "core time [min]", f"at least, on {t['jobs']} cores [min of wall]"], rows)
            + f"\n\nWorker pools counted at their cores: {pooled}. The recorded run took "
              f"{t['wall_s'] / 60:.1f} min of wall time.")


def run_times_text(metrics_dir: Path) -> str:
    """The README's run times of its two commands, from metrics/pipeline_times.json."""
    t = _pipeline_times(metrics_dir)
    if t is None:
        return "Run times: none recorded yet (`python tools/repro.py --record`)."
    test = (f"`make test`: {t['test_s'] / 60:.1f} min of pytest ({t['tests']} tests, both cores)"
            if "test_s" in t else "`make test`: no test run recorded")
    return (f"Measured on {cpu_of(t)}: `make repro`: {t['wall_s'] / 60:.1f} min for all {len(t['stages_s'])} "
            f"stages, {t['jobs']} at a time; {test}; the set-up of a fresh `.venv` adds a few minutes to the "
            f"first of them.")


def ablations_table(metrics_dir: Path) -> str:
    """Every committed ablation (``metrics/ablations/<name>/``): its command and, per variant, the
    mean ± standard error over seeds of the values its manifest names (n: the seeds)."""
    root = metrics_dir / ABLATIONS_DIR
    manifests = {path: json.loads(path.read_text(encoding="utf-8"))
                 for path in (sorted(root.glob("*/manifest.json")) if root.is_dir() else [])}
    manifests = {path: m for path, m in manifests.items() if m["variants"]}  # every task failed: nothing to show
    if not manifests:
        return ("No ablation has committed metric files yet: an ablation's numbers enter this report only from "
                "`metrics/ablations/<name>/`, with the command that made them.")
    parts = []
    for manifest_path, manifest in manifests.items():
        metrics = Metrics(manifest_path.parent)
        rows, stats = [], {}
        for variant, seeds in manifest["variants"].items():
            cells = [variant, len(seeds)]
            for ref in manifest["report"]:
                values = [float(metrics.value(f"{variant}/seed-{s}/{ref}")) for s in seeds]
                mean, se = mean_and_se(values)
                if len(values) > 1:
                    cells.append(f"{_g(mean)} ± {_g(se, 2)}")
                    stats[variant, ref] = (mean, se)
                else:
                    cells.append(_g(mean))
            rows.append(cells)
        parts.append(f"**{manifest_path.parent.name}** (`{manifest['command']}`)\n\n"
                     + markdown_table(["variant", "n", *manifest["report"]], rows) + "\n\n" + _gaps(manifest, stats))
    return "\n\n".join(parts)


def _gaps(manifest: dict, stats: dict) -> str:
    """The gaps to the first variant beyond two standard errors of the difference of the means (over seeds)."""
    first, *others = manifest["variants"]
    found = []
    for variant in others:
        for ref in manifest["report"]:
            if (variant, ref) in stats and (first, ref) in stats:
                (m, se), (m0, se0) = stats[variant, ref], stats[first, ref]
                if exceeds_two_se(abs(m - m0), (se ** 2 + se0 ** 2) ** 0.5):
                    found.append(f"`{variant}` {'higher' if m > m0 else 'lower'} on `{ref}`")
    return (f"Against `{first}`, beyond two standard errors over seeds: "
            + ("; ".join(found) if found else "no gap") + ".")


def run(template_path: str | Path, metrics_dir: str | Path, params_path: str | Path, seed: int, wrong_pb_states_deg,
        designs, root: str | Path = ".") -> ReportResult:
    """The report rendered from ``template_path``, the metric files in ``metrics_dir`` and
    the constants of ``params_path``."""
    from ..config import read_params_dict

    metrics_dir = Path(metrics_dir)
    tables = {"claims": lambda: claims_table(metrics_dir, seed, wrong_pb_states_deg),
              "designs": lambda: designs_table(metrics_dir, designs),
              "bench": lambda: bench_table(metrics_dir),
              "stage_times": lambda: stage_times_table(metrics_dir),
              "stage_budget": lambda: stage_budget_table(metrics_dir),
              "ablations": lambda: ablations_table(metrics_dir),
              "body_changes": lambda: body_changes_table(metrics_dir),
              "body_changes_largest": lambda: body_changes_largest(metrics_dir),
              "train_step": lambda: train_step_table(metrics_dir)}
    text = render(Path(template_path).read_text(encoding="utf-8"), Metrics(metrics_dir, read_params_dict(params_path)), tables, root)
    return ReportResult(text)


def save(result: ReportResult, report_path: str | Path) -> None:
    write_text(report_path, result.text)
