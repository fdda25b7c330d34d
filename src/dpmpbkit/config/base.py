"""What every section of params.yaml shares: the error type, the check helper and the names
of the collection methods."""

from __future__ import annotations

COLLECTION_METHODS = ("random", "gradual", "proposed")


class ConfigError(ValueError):
    """A problem in params.yaml; the message names the offending key."""


def _check(condition: bool, key: str, message: str) -> None:
    if not condition:
        raise ConfigError(f"{key}: {message}")
