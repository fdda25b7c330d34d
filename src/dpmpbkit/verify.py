"""Reproduction check: the work tree's metrics and figures (a fresh ``make repro``) against
the committed ones (``git show <rev>:...``).

On the machine that made the committed results every metric is equal and every figure
byte-identical. On another CPU training moves the numbers a little (see the README:
measured between two machines); ``verify`` then reports every number that moved, fails
only on a relative change beyond ``--rtol`` or a changed claim verdict, and lists the
figures whose bytes changed.
"""

from __future__ import annotations

import hashlib
import json
import math
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

from .analysis.claims import evaluate_claims
from .analysis.claims import METRIC_FILES

# What a rerun on another CPU moved (measured: the same commit's outputs from two CPUs, README
# "Reproducing the results"): 1508 of 5003 values, half by < 1e-5 relative, 99 % by < 2e-3;
# the largest a push E_z of an unstable closed loop, 2.1 %, and spreads over 5 trials
# (``*_std``), up to 28 %.
CROSS_MACHINE_RTOL = 0.05
TIMINGS = ("metrics/bench.json", "metrics/pipeline_times.json")  # wall times, not results: never compared
SPREAD_RTOL = 0.5  # for spreads over trials and seeds (names ending in _std or holding "spread")


def tolerance(where: str, rtol: float) -> float:
    """The relative change allowed at ``where``: ``rtol``, or SPREAD_RTOL for a spread (when larger)."""
    leaf = where.rsplit(".", 1)[-1]
    return max(rtol, SPREAD_RTOL) if leaf.split("[")[0].endswith("_std") or "spread" in leaf else rtol


@dataclass
class Change:
    where: str  # file:key.path
    committed: object
    now: object

    @property
    def relative(self) -> float:
        a, b = self.committed, self.now
        if isinstance(a, bool) or isinstance(b, bool) or not all(isinstance(x, (int, float)) for x in (a, b)):
            return math.inf
        if a == b:
            return 0.0
        return abs(b - a) / abs(a) if a else math.inf  # of the committed value: a 10 % edit reads 10 %


@dataclass
class Report:
    files_compared: int = 0
    numbers_compared: int = 0
    changes: list[Change] = field(default_factory=list)
    figures_moved: list[str] = field(default_factory=list)
    figures_compared: int = 0
    missing: list[str] = field(default_factory=list)  # committed files absent from the work tree
    verdicts_changed: list[tuple[str, str, str]] = field(default_factory=list)  # claim, committed, now

    def beyond(self, rtol: float) -> list[Change]:
        return [c for c in self.changes if c.relative > tolerance(c.where, rtol)]

    def ok(self, rtol: float) -> bool:
        return not self.beyond(rtol) and not self.verdicts_changed and not self.missing


def _json(data: bytes, where: str):
    """The JSON in ``data``, or a RuntimeError naming the file ``where`` and the place it breaks."""
    try:
        return json.loads(data)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise RuntimeError(f"{where}: not a JSON metrics file ({exc})") from None


def _git_show(rev: str, path: str, root: Path) -> bytes | None:
    out = subprocess.run(["git", "show", f"{rev}:{path}"], cwd=root, capture_output=True)
    return out.stdout if out.returncode == 0 else None


def _git_files(rev: str, folder: str, root: Path) -> list[str]:
    out = subprocess.run(["git", "ls-tree", "-r", "--name-only", rev, folder], cwd=root, capture_output=True,
                         text=True)
    if out.returncode != 0:
        raise RuntimeError(f"git ls-tree {rev} {folder}: {out.stderr.strip()}")
    return out.stdout.split()


def compare_values(old, new, where: str, report: Report) -> None:
    """Record every leaf of ``new`` that differs from ``old`` (nested dicts and lists)."""
    if isinstance(old, dict) and isinstance(new, dict):
        for key in sorted(set(old) | set(new), key=str):
            compare_values(old.get(key), new.get(key), f"{where}.{key}" if where else str(key), report)
    elif isinstance(old, list) and isinstance(new, list) and len(old) == len(new):
        for i, (a, b) in enumerate(zip(old, new)):
            compare_values(a, b, f"{where}[{i}]", report)
    else:
        report.numbers_compared += 1
        if old != new and not (isinstance(old, float) and isinstance(new, float) and math.isnan(old)
                               and math.isnan(new)):
            report.changes.append(Change(where, old, new))


def _claim_id(claim: str) -> str:
    """"C4" of "C4 E_z(Proposed) ...", "C12 (ours, E9, paper design)" of a C12 row (on MyoLeg:
    "E11/C4", "E11/C12 (ours, E9, ours design)")."""
    return claim.split(")")[0] + ")" if claim.split("/")[-1].startswith("C12") else claim.split()[0]


def _claims(metrics: dict, wrong_pb_states_deg) -> dict[str, str]:
    return {_claim_id(row.claim): row.verdict for row in evaluate_claims([metrics], wrong_pb_states_deg)}


def verify(root: str | Path = ".", rev: str = "HEAD", wrong_pb_states_deg=()) -> Report:
    """Compare metrics/*.json, metrics/curves/*.csv and figures/*.png of the work tree under
    ``root`` with those committed at ``rev``."""
    root = Path(root)
    report = Report()
    committed_metrics, now_metrics = {}, {}
    for path in _git_files(rev, "metrics", root):
        if path.startswith("metrics/seeds/") or not path.endswith((".json", ".csv")) or path in TIMINGS:
            continue  # other seeds' kept runs; benchmark timings are not results
        old = _git_show(rev, path, root)
        here = root / path
        if not here.exists():
            report.missing.append(path)
            continue
        report.files_compared += 1
        new = here.read_bytes()
        if path.endswith(".json"):
            old_obj, new_obj = _json(old, f"{path} at {rev}"), _json(new, str(here))
            compare_values(old_obj, new_obj, Path(path).name, report)
            if Path(path).stem in METRIC_FILES:
                committed_metrics[Path(path).stem], now_metrics[Path(path).stem] = old_obj, new_obj
        else:
            old_rows = [r.split(",") for r in old.decode().splitlines()]
            new_rows = [r.split(",") for r in new.decode().splitlines()]
            compare_values([[_number(x) for x in r] for r in old_rows], [[_number(x) for x in r] for r in new_rows],
                           Path(path).name, report)
    for path in _git_files(rev, "figures", root):
        here = root / path
        if not here.exists():
            report.missing.append(path)
            continue
        report.figures_compared += 1
        if hashlib.md5(_git_show(rev, path, root)).digest() != hashlib.md5(here.read_bytes()).digest():
            report.figures_moved.append(path)
    if committed_metrics:
        old_v, new_v = _claims(committed_metrics, wrong_pb_states_deg), _claims(now_metrics, wrong_pb_states_deg)
        report.verdicts_changed = [(k, old_v[k], new_v.get(k, "missing")) for k in old_v if old_v[k] != new_v.get(k)]
    return report


def _number(text: str):
    try:
        return float(text)
    except ValueError:
        return text


def render(report: Report, rtol: float, rev: str, show: int = 12) -> str:
    """What ``python -m dpmpbkit verify`` prints."""
    lines = [f"compared with {rev}: {report.files_compared} metric files ({report.numbers_compared} values), "
             f"{report.figures_compared} figures"]
    if report.missing:
        lines.append(f"MISSING in the work tree: {', '.join(report.missing)}")
    if not report.changes:
        lines.append("metrics: every value equal")
    else:
        worst = sorted(report.changes, key=lambda c: -c.relative)
        lines.append(f"metrics: {len(report.changes)} values differ, largest relative change "
                     f"{worst[0].relative:.2g}; {len(report.beyond(rtol))} beyond the tolerance ({rtol:g}, spreads "
                     f"{max(rtol, SPREAD_RTOL):g})")
        for c in worst[:show]:
            mark = "  BEYOND" if c.relative > tolerance(c.where, rtol) else ""
            lines.append(f"  {c.where}: {c.committed!r} -> {c.now!r} ({c.relative:.2g}){mark}")
    lines.append("figures: every one byte-identical" if not report.figures_moved else
                 f"figures whose bytes changed: {', '.join(report.figures_moved)}")
    if report.verdicts_changed:
        for claim, old, new in report.verdicts_changed:
            lines.append(f"CLAIM VERDICT CHANGED: {claim}: {old} -> {new}")
    else:
        lines.append("claims: every verdict unchanged")
    lines.append("verify: " + ("passed" if report.ok(rtol) else "FAILED"))
    return "\n".join(lines)
