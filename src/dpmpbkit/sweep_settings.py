"""A sweep's settings: the grammar of ``-S key=v1,v2`` (YAML values, lists and dicts among them), the
variants × seeds they make (:class:`Task`), and how a value is written into params.yaml."""

from __future__ import annotations

import itertools
import json
import re
from dataclasses import dataclass

import yaml

@dataclass(frozen=True)
class Task:
    """One variant × seed of a sweep."""

    variant: str  # its name: "key=value" of each -S key, joined by ","
    values: tuple[tuple[str, object], ...]  # (dotted params key, value)
    seed: int

    @property
    def name(self) -> str:
        return f"{self.variant}/seed-{self.seed}"


def parse_settings(settings: list[str]) -> list[tuple[str, list]]:
    """``-S key=v1,v2`` options as (dotted key, values), each value read as YAML (``3`` an int,
    ``true`` a bool, ``[1, 2]`` a list)."""
    out = []
    for setting in settings:
        key, sep, values = setting.partition("=")
        if not sep or not key or not values:
            raise ValueError(f"-S {setting}: expected key=value[,value...], e.g. -S control.n_epoch=2,4")
        if key == "seed":
            raise ValueError("-S seed=...: seeds are --seeds")
        out.append((key, [yaml.safe_load(v) for v in _split_values(values)]))
    keys = [k for k, _ in out]
    if len(set(keys)) != len(keys):
        raise ValueError(f"-S: a key given twice ({', '.join(sorted({k for k in keys if keys.count(k) > 1}))})")
    return out


def _split_values(text: str) -> list[str]:
    """``1,2`` -> ["1", "2"]; a comma inside brackets stays (``[1, 2],[3, 4]``: two values)."""
    parts, depth, current = [], 0, ""
    for ch in text:
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        if ch == "," and depth == 0:
            parts.append(current)
            current = ""
        else:
            current += ch
    return [*parts, current]


def _shown(value) -> str:
    """A value as a folder name's part: ``{"ours": 0.02}`` -> ``ours_0.02``, ``[1, 2]`` -> ``1,2`` (no ``:``,
    which would split the copy's src on PYTHONPATH)."""
    text = value if isinstance(value, str) else json.dumps(value, separators=(",", ":"))
    return re.sub(r'["{}\[\] ]', "", text).replace("/", "_").replace(":", "_")


def tasks_of(settings: list[tuple[str, list]], seeds: list[int]) -> list[Task]:
    """Every variant (the product of the settings' values) × seed. A variant is named by the keys
    given more than one value (all keys if none is): a key of one value is the same in every variant."""
    keys = [k for k, _ in settings]
    named = [k for k, values in settings if len(values) > 1] or keys
    out, names = [], set()
    for combo in itertools.product(*[values for _, values in settings]):
        values = tuple(zip(keys, combo))
        variant = ",".join(f"{k}={_shown(v)}" for k, v in values if k in named) or "base"
        if variant in names:
            raise ValueError(f"-S: two variants would share the folder name {variant!r}; give distinct values")
        names.add(variant)
        out.extend(Task(variant, values, seed) for seed in seeds)
    return out


def set_param(params: dict, dotted: str, value) -> None:
    """params[a][b][c] = value for ``a.b.c``; a key params.yaml lacks is an error."""
    *path, last = dotted.split(".")
    node = params
    for i, key in enumerate(path):
        if not isinstance(node, dict) or key not in node:
            raise ValueError(f"-S {dotted}: params.yaml has no {'.'.join(path[:i + 1])}")
        node = node[key]
    if not isinstance(node, dict) or last not in node:
        raise ValueError(f"-S {dotted}: params.yaml has no {dotted}")
    node[last] = value
