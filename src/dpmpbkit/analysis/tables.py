"""Small result tables for notebooks and the command line: nested metric dicts as rows and
columns with units, shown as Markdown in a notebook and as aligned text elsewhere."""

from __future__ import annotations

import math

# units of the metric names the study writes (a name ending in _deg, _m, _n or _s has its unit in it)
UNITS = {"E_z": "m", "E_z_std": "m", "E_f": "N", "E_f_std": "N", "mse_1step": "norm.", "mse_6step": "norm.",
         "buffer_loss_first": "norm.", "buffer_loss_last": "norm.", "mean_ratio": "/ None", "worst_ratio": "/ None",
         "kp": "rad/m", "kd": "rad s/m", "procrustes_disparity": "", "online_spread_max": "PB units",
         "online_spread_mean": "PB units", "dist_to_nearest_trained_pb": "PB units",
         "dist_to_matching_trained_pb": "PB units"}
_SUFFIX_UNITS = {"_deg": "deg", "_m": "m", "_n": "N", "_s": "s", "_rad": "rad", "_ms": "ms"}


def unit_of(name: str) -> str:
    """The unit of a metric column ('' when it has none: counts, ratios)."""
    leaf = name.rsplit(".", 1)[-1]
    if leaf in UNITS:
        return UNITS[leaf]
    for suffix, unit in _SUFFIX_UNITS.items():
        if leaf.endswith(suffix):
            return unit
    return ""


def markdown_table(header: list, rows: list[list]) -> str:
    """A Markdown table of ``header`` and ``rows`` (cells as ``str`` gives them): the study's one writer of
    Markdown tables (notebooks, the report, the claims)."""
    lines = ["| " + " | ".join(str(c) for c in header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _format(value, digits: int) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        return f"{value:.{digits}g}"
    if isinstance(value, (list, tuple)):
        return "(" + ", ".join(_format(v, digits) for v in value) + ")"
    return "" if value is None else str(value)


class Table:
    """Rows of named cells; ``_repr_markdown_`` for notebooks, ``str`` for terminals."""

    def __init__(self, rows: list[tuple[str, dict]], index: str = "", digits: int = 4, title: str = ""):
        self.rows = rows
        self.index = index
        self.digits = digits
        self.title = title
        self.columns: list[str] = []
        for _, cells in rows:
            self.columns += [c for c in cells if c not in self.columns]

    def header(self) -> list[str]:
        return [self.index] + [f"{c} [{unit_of(c)}]" if unit_of(c) else c for c in self.columns]

    def body(self) -> list[list[str]]:
        return [[label] + [_format(cells.get(c), self.digits) for c in self.columns] for label, cells in self.rows]

    def _repr_markdown_(self) -> str:
        return (f"**{self.title}**\n\n" if self.title else "") + markdown_table(self.header(), self.body())

    def __str__(self) -> str:
        grid = [self.header()] + self.body()
        widths = [max(len(r[i]) for r in grid) for i in range(len(grid[0]))]
        lines = [self.title] if self.title else []
        for k, row in enumerate(grid):
            lines.append("  ".join(cell.ljust(w) if i == 0 else cell.rjust(w) for i, (cell, w) in
                                   enumerate(zip(row, widths))).rstrip())
            if k == 0:
                lines.append("  ".join("-" * w for w in widths))
        return "\n".join(lines)

    __repr__ = __str__


def _flatten(cells: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in cells.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, f"{name}."))
        else:
            out[name] = value
    return out


def table(metrics: dict, index: str = "", depth: int = 1, digits: int = 4, title: str = "",
          columns: list[str] | None = None, labels: dict[str, str] | None = None) -> Table:
    """A nested metrics dict as a table: the first ``depth`` levels of keys label the rows
    (joined by " / "), deeper levels become dotted column names; ``columns`` picks and orders them.
    ``labels`` names rows in words (row key, as joined, -> label); with it, only the rows it
    names are shown, in its order."""
    rows: list[tuple[str, dict]] = []

    def walk(node: dict, labels: list[str]):
        for key, value in node.items():
            if len(labels) + 1 < depth and isinstance(value, dict):
                walk(value, labels + [str(key)])
            else:
                cells = _flatten(value) if isinstance(value, dict) else {"value": value}
                if columns is not None:
                    cells = {c: cells[c] for c in columns if c in cells}
                rows.append((" / ".join(labels + [str(key)]), cells))

    walk(metrics, [])
    if labels is not None:
        found = dict(rows)
        rows = [(label, found[key]) for key, label in labels.items() if key in found]
    return Table(rows, index, digits, title)
