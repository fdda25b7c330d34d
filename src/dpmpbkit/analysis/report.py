"""A report whose every measured number is read from the pipeline's metric files.

The template is Markdown with references in double braces:

* ``{{ control/none/E_z | .3f }}``: the value at keys ``none`` → ``E_z`` of
  ``metrics/control.json`` (the path's first parts name the file under the metrics folder,
  ``seeds/seed-1/control`` too; list items by index), formatted with a Python format spec;
  ``{{ params/collect/theta_max_rad }}``: a constant of params.yaml;
* ``{{ control/proposed/E_z / control/none/E_z | .2f }}``: two references joined by one of
  `` / `` `` * `` `` - `` `` + `` (spaces around the operator);
* ``{{ table: NAME }}``: a table made by the function ``NAME`` the renderer is given;
* ``{{ include: PATH }}``: the text of a generated file (e.g. ``metrics/claims.md``).

A reference to a missing file or key, or one whose value is NaN or infinite, is a
:class:`ReportError` naming it; nothing is written then. :func:`typed_numbers` finds decimal numbers typed into the prose outside
references (the paper's own constants, :data:`PAPER_NUMBERS`, each with its source, are
allowed), so that a number in the text always comes from the pipeline.
"""

from __future__ import annotations

import json
import math
import operator
import re
from pathlib import Path
from typing import Callable

REFERENCE = re.compile(r"\{\{\s*(.+?)\s*\}\}", re.S)
OPERATORS = {" / ": operator.truediv, " * ": operator.mul, " - ": operator.sub, " + ": operator.add}

# Decimal numbers the template may state as typed text: the paper's own constants and
# results, each with where it stands (SPEC = ../shared/SPEC.md, our reading of the paper).
PAPER_NUMBERS = {
    "0.2": "control period 0.2 s and push duration 0.2 s (paper §IV-B; SPEC §2)",
    "0.1": "γ_max = 0.1 (paper §II-E; SPEC §6) and PD1's gains (0.1, 0.1) (paper §IV-B)",
    "0.03": "PD2's K_P = 0.03 (paper §IV-B; SPEC §7)",
    "0.002": "C_diff = 0.002 rad (paper §II-B; SPEC §3)",
    "1.0": "θ bounds ±1.0 rad and the Random step (paper §II-B; SPEC §3)",
    "0.5": "the E4/E6 offsets ±0.5 (paper §IV-B; SPEC §7)",
    "0.674": "E_f falls to 0.674 with C_f = 1 (paper §IV-B; SPEC §8, C9)",
    "0.296": "E_z 0.296 Proposed, Hard-Bare, real robot (paper §IV-C; SPEC §8, C10)",
    "0.349": "E_z 0.349 None, Hard-Bare, real robot (paper §IV-C; SPEC §8, C10)",
    "0.246": "E_z 0.246 Proposed, Soft-Pink, real robot (paper §IV-C; SPEC §8, C10)",
    "0.322": "E_z 0.322 None, Soft-Pink, real robot (paper §IV-C; SPEC §8, C10)",
}


class ReportError(ValueError):
    """A reference the metric files cannot answer, or a template that cannot be rendered."""


class Metrics:
    """The JSON metric files under ``root`` (read once each), looked up by reference path."""

    def __init__(self, root: str | Path, params: dict | None = None):
        self.root = Path(root)
        self.params = params
        self._files: dict[Path, object] = {}

    def _file(self, path: Path):
        if path not in self._files:
            try:
                self._files[path] = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, json.JSONDecodeError) as exc:
                raise ReportError(f"{path}: cannot be read as JSON ({exc})") from None
        return self._files[path]

    def value(self, reference: str):
        """The value at ``reference`` (``file/key/key...``), or ReportError naming what is missing."""
        parts = [p for p in reference.split("/") if p]
        if not parts:
            raise ReportError(f"empty reference {reference!r}")
        if parts[0] == "params" and self.params is not None:
            path, node, i = Path("params.yaml"), self.params, 1
        else:
            for i in range(1, len(parts) + 1):
                path = self.root / ("/".join(parts[:i]) + ".json")
                if path.is_file():
                    break
            else:
                raise ReportError(f"unknown reference {reference!r}: no metrics file {self.root}/{parts[0]}.json")
            node = self._file(path)
        walked = []
        for key in parts[i:]:
            if isinstance(node, list) and key.isdigit() and int(key) < len(node):
                node = node[int(key)]
            elif isinstance(node, dict) and key in node:
                node = node[key]
            else:
                raise ReportError(f"unknown reference {reference!r}: {path} has no key "
                                  f"{'/'.join(walked + [key])!r}")
            walked.append(key)
        return node


def _formatted(value, spec: str, expression: str) -> str:
    if isinstance(value, (dict, list)):
        raise ReportError(f"reference {expression!r} is a {type(value).__name__}, not a value")
    if isinstance(value, float) and not math.isfinite(value):  # a result that went wrong: never printed as a value
        raise ReportError(f"reference {expression!r} is {value} (not a finite number): the stage that writes it failed")
    try:
        return format(value, spec)
    except (ValueError, TypeError) as exc:
        raise ReportError(f"reference {expression!r}: format {spec!r} does not fit {value!r} ({exc})") from None


def evaluate(expression: str, metrics: Metrics):
    """The value of ``ref`` or ``ref OP ref`` (OP one of / * - + with spaces around)."""
    for text, op in OPERATORS.items():
        if text in expression:
            left, right = expression.split(text, 1)
            a, b = evaluate(left.strip(), metrics), evaluate(right.strip(), metrics)
            if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in (a, b)):
                raise ReportError(f"{expression!r}: both sides must be numbers")
            try:
                return op(a, b)
            except ZeroDivisionError:
                raise ReportError(f"{expression!r}: division by zero") from None
    return metrics.value(expression)


def render(template: str, metrics: Metrics, tables: dict[str, Callable[[], str]], root: str | Path = ".") -> str:
    """``template`` with every reference replaced (see the module docstring)."""

    def replace(match: re.Match) -> str:
        body = match.group(1)
        if body.startswith("table:"):
            name = body.split(":", 1)[1].strip()
            if name not in tables:
                raise ReportError(f"unknown table {name!r} (known: {', '.join(sorted(tables))})")
            return tables[name]().rstrip("\n")
        if body.startswith("include:"):
            path = Path(root) / body.split(":", 1)[1].strip()
            if not path.is_file():
                raise ReportError(f"include of {path}: no such file")
            return path.read_text(encoding="utf-8").rstrip("\n")
        expression, _, spec = body.partition(" | ")
        return _formatted(evaluate(expression.strip(), metrics), spec.strip(), expression.strip())

    return REFERENCE.sub(replace, template)


def references(template: str) -> list[str]:
    """The reference expressions of ``template`` (no tables or includes)."""
    found = []
    for body in REFERENCE.findall(template):
        if not body.startswith(("table:", "include:")):
            expression = body.partition(" | ")[0]
            for text in OPERATORS:
                expression = expression.replace(text, "\0")
            found += [part.strip() for part in expression.split("\0")]
    return found


def typed_numbers(template: str) -> list[str]:
    """Decimal numbers typed into the template's prose: outside references, code and link
    targets, not version numbers, not in :data:`PAPER_NUMBERS`."""
    text = re.sub(r"```.*?```", " ", template, flags=re.S)
    text = REFERENCE.sub(" ", text)
    text = re.sub(r"`[^`]*`", " ", text)
    text = re.sub(r"\]\([^)]*\)", "]", text)
    found = re.findall(r"(?<![\w.])\d+\.\d+(?![\w.]*\d)", text)
    return [number for number in found if number not in PAPER_NUMBERS]
