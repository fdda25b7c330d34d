"""Reading params.yaml into :class:`~dpmpbkit.config.params.Params`."""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from pathlib import Path

import yaml

from .params import Params
from .sections import ConfigError

# the project's params.yaml as installed with the package (src/dpmpbkit/params.yaml links to it)
PACKAGED_PARAMS = Path(__file__).resolve().parents[1] / "params.yaml"


class ParamsFileError(ConfigError):
    """A ConfigError of the file ``path``: its text is ``<path>: <key>: <problem>``; ``key_error``
    is ``<key>: <problem>`` alone."""

    def __init__(self, path, key_error: str):
        super().__init__(f"{path}: {key_error}")
        self.path, self.key_error = str(path), key_error


def _convert(value, tp, key: str):
    """Turn a YAML value into type ``tp``, or raise ConfigError naming ``key``."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType) and type(None) in args:  # ``int | None``: null in YAML
        if value is None:
            return None
        (inner,) = [a for a in args if a is not type(None)]
        return _convert(value, inner, key)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ConfigError(f"{key}: expected a mapping, got {type(value).__name__}")
        return _build(tp, value, key)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{key}: expected a number, got {value!r}")
        if not math.isfinite(value):
            raise ConfigError(f"{key}: must be finite, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key}: expected an integer, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key}: expected a string, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key}: expected true or false, got {value!r}")
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{key}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], f"{key}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(f"{key}: expected a list of {len(args)} values, got {len(value)}")
        return tuple(_convert(v, a, f"{key}[{i}]") for i, (v, a) in enumerate(zip(value, args)))
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{key}: expected a mapping, got {value!r}")
        kt, vt = args
        return {_convert(k, kt, key): _convert(v, vt, f"{key}.{k}") for k, v in value.items()}
    raise TypeError(f"unsupported type {tp} at {key}")  # pragma: no cover


def _build(cls, data: dict, prefix: str = ""):
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    for k in data:
        if k not in names:
            where = f"{prefix}.{k}" if prefix else str(k)
            raise ConfigError(f"{where}: unknown key (known here: {', '.join(sorted(names))})"
                              + ("" if isinstance(k, str) else f"; a key must be a name, not a {type(k).__name__}"))
    missing = [f.name for f in dataclasses.fields(cls) if f.name not in data]
    if missing:
        where = f"{prefix}." if prefix else ""
        raise ConfigError(f"{where}{missing[0]}: missing key (params.yaml must state every constant)")
    kwargs = {k: _convert(v, hints[k], f"{prefix}.{k}" if prefix else k) for k, v in data.items()}
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        if prefix and not str(exc).startswith(prefix):
            raise ConfigError(f"{prefix}.{exc}") from None
        raise


def replace_checked(section, prefix: str, **values):
    """``dataclasses.replace(section, **values)`` under the rules of params.yaml: each value
    meets its key's type rule (a number, finite, ...) and the section's own checks, else a
    ConfigError naming ``<prefix>.<key>`` (e.g. ``push.force_n: must be >= 0``)."""
    hints = typing.get_type_hints(type(section))
    names = {f.name for f in dataclasses.fields(section)}
    for key in values:
        if key not in names:
            raise ConfigError(f"{prefix}.{key}: unknown key (known here: {', '.join(sorted(names))})")
    converted = {k: _convert(v, hints[k], f"{prefix}.{k}") for k, v in values.items()}
    try:
        return dataclasses.replace(section, **converted)
    except ConfigError as exc:
        raise ConfigError(f"{prefix}.{exc}") from None


def params_from_dict(data: dict) -> Params:
    """Validate a params mapping (as read from YAML) and return :class:`Params`."""
    if not isinstance(data, dict):
        raise ConfigError("params: the file must hold a mapping at top level")
    return _build(Params, data)


def load_params(path: str | Path = "params.yaml", overrides: dict[str, object] | None = None) -> Params:
    """Read and validate ``params.yaml``. Raises ConfigError naming the bad key.

    ``overrides`` ({"push.force_n": 10.0, ...}) replace single values before validation, so
    they meet the same rules (the command line's flags)."""
    data = read_params_dict(path)
    for key, value in (overrides or {}).items():
        node = data
        *parents, leaf = key.split(".")
        for name in parents:
            node = node.setdefault(name, {}) if isinstance(node, dict) else node
        if isinstance(node, dict):
            node[leaf] = value
    try:
        return params_from_dict(data)
    except ConfigError as exc:
        raise ParamsFileError(path, str(exc)) from None


def read_params_dict(path: str | Path = "params.yaml") -> dict:
    """The mapping in a params file as YAML reads it (not validated); a syntax error is a
    ConfigError ``<file>:<line>:<column>: <what the parser says>``."""
    path = Path(path)
    if not path.exists() and path == Path("params.yaml") and PACKAGED_PARAMS.exists():
        path = PACKAGED_PARAMS  # outside the project (an installed package): the study's own params.yaml
    if not path.exists():
        raise FileNotFoundError(f"params file {path} does not exist")
    try:
        with path.open(encoding="utf-8") as fh:
            data = yaml.safe_load(fh)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark is not None else str(path)
        raise ConfigError(f"{where}: {getattr(exc, 'problem', None) or exc}") from None
    return data if data is not None else {}
