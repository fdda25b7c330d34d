"""Reproduction check: the work tree's metrics and figures (a fresh ``make repro``) against
the committed ones (``git show <rev>:...``).

On any x86-64 machine with AVX2 and FMA every metric is equal and every figure byte-identical
(the numerics are pinned: :mod:`dpmpbkit.numerics`): ``reproduced: byte-identical``. Elsewhere
(another architecture) numbers move; ``verify`` then lists what moved and says ``reproduced: N
values moved, no verdict changed``. It fails (``FAILED: ...``, status 1) on a changed claim
verdict, a missing or broken file, a value NaN on one side only, and, with ``--rtol``, a value
moved beyond it: a flipped fall on one trial is no failure, a flipped verdict is.
"""

from __future__ import annotations

import hashlib
import json
import math
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

from .analysis.claims import evaluate_claims
from .names import METRIC_FILES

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
        if math.isnan(a) or math.isnan(b):  # NaN on one side only (both: no change is recorded)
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
    figures_broken: list[str] = field(default_factory=list)  # empty or unreadable images in the work tree
    figures_compared: int = 0
    missing: list[str] = field(default_factory=list)  # committed files absent from the work tree
    verdicts_changed: list[tuple[str, str, str]] = field(default_factory=list)  # claim, committed, now

    def beyond(self, rtol: float | None) -> list[Change]:
        """The changes beyond ``rtol`` (relative; spreads: SPREAD_RTOL when larger); none when rtol is None."""
        return [] if rtol is None else [c for c in self.changes if c.relative > tolerance(c.where, rtol)]

    @property
    def nan_flips(self) -> list[Change]:
        """Values that are NaN on one side only: a result that went wrong, or one that stopped going wrong."""
        return [c for c in self.changes if any(isinstance(x, float) and math.isnan(x) for x in (c.committed, c.now))]

    def ok(self, rtol: float | None = None) -> bool:
        """Reproduced: nothing missing or broken, no NaN on one side only, no claim verdict changed (and,
        with ``rtol``, no value moved beyond it)."""
        return not (self.beyond(rtol) or self.verdicts_changed or self.missing or self.figures_broken
                    or self.nan_flips)

    def verdict(self, rtol: float | None = None) -> str:
        """The one line a user concludes from: reproduced byte for byte, reproduced with values moved
        (another architecture) and no verdict changed, or FAILED and why."""
        if self.missing:
            return f"FAILED: {', '.join(self.missing)} missing"
        if self.figures_broken:
            return f"FAILED: {', '.join(self.figures_broken)} empty or not an image"
        if self.verdicts_changed:
            return "FAILED: verdict of " + ", ".join(claim for claim, _, _ in self.verdicts_changed) + " changed"
        if self.nan_flips:
            return f"FAILED: {len(self.nan_flips)} value(s) NaN on one side only, e.g. {self.nan_flips[0].where}"
        if self.beyond(rtol):
            return f"FAILED: {len(self.beyond(rtol))} value(s) moved beyond --rtol {rtol:g}"
        if not self.changes and not self.figures_moved:
            return "reproduced: byte-identical"
        worst = sorted(self.changes, key=lambda c: -c.relative)[:3]
        largest = "; largest: " + ", ".join(f"{c.where} ({c.relative:.2g})" for c in worst) if worst else ""
        return (f"reproduced: {len(self.changes)} values moved, {len(self.figures_moved)} figures changed, "
                f"no verdict changed{largest}")


def readable_image(path: Path) -> bool:
    """True when ``path`` holds an image that decodes (a zero-byte or truncated PNG does not)."""
    from PIL import Image

    try:
        with Image.open(path) as image:
            image.load()
        return True
    except Exception:  # PIL raises many kinds (OSError, SyntaxError, ValueError...) for a broken file
        return False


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
        if path.endswith((".png", ".gif")) and not readable_image(here):
            report.figures_broken.append(path)
            continue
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


def render(report: Report, rtol: float | None, rev: str, show: int = 12) -> str:
    """What ``python -m dpmpbkit verify`` prints; its last line is :meth:`Report.verdict`."""
    lines = [f"compared with {rev}: {report.files_compared} metric files ({report.numbers_compared} values), "
             f"{report.figures_compared} figures"]
    if report.missing:
        lines.append(f"MISSING in the work tree: {', '.join(report.missing)}")
    if not report.changes:
        lines.append("metrics: every value equal")
    else:
        worst = sorted(report.changes, key=lambda c: -c.relative)
        beyond = "" if rtol is None else (f"; {len(report.beyond(rtol))} beyond --rtol {rtol:g} (spreads "
                                          f"{max(rtol, SPREAD_RTOL):g})")
        lines.append(f"metrics: {len(report.changes)} values differ, largest relative change "
                     f"{worst[0].relative:.2g}{beyond}")
        for c in worst[:show]:
            mark = "  NaN ON ONE SIDE" if c in report.nan_flips else (
                "  BEYOND" if rtol is not None and c.relative > tolerance(c.where, rtol) else "")
            lines.append(f"  {c.where}: {c.committed!r} -> {c.now!r} ({c.relative:.2g}){mark}")
    if report.figures_broken:
        lines.append(f"BROKEN figures (empty or not an image): {', '.join(report.figures_broken)}")
    lines.append("figures: every one byte-identical" if not report.figures_moved else
                 f"figures whose bytes changed: {', '.join(report.figures_moved)}")
    if report.verdicts_changed:
        for claim, old, new in report.verdicts_changed:
            lines.append(f"CLAIM VERDICT CHANGED: {claim}: {old} -> {new}")
    else:
        lines.append("claims: every verdict unchanged")
    lines.append(report.verdict(rtol))
    return "\n".join(lines)
