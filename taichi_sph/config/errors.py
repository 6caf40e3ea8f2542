"""The error every refused config raises: the key, the value found, what was expected, and
the file (or ``--set``) that holds the key."""
from __future__ import annotations

from typing import Any

MISSING = object()          # the value of a key that is absent


class ConfigError(ValueError):
    """A config is invalid: names the key, the value and what was expected."""

    def __init__(self, key: str, value: Any, expected: str, source: str | None = None):
        self.key, self.value, self.expected, self.source = key, value, expected, source
        where = f" in {source}" if source else ""
        shown = "(missing)" if value is MISSING else repr(value)
        super().__init__(f"config error{where}: {key} = {shown}: expected {expected}")


def require(cond: bool, key: str, value, expected: str, source) -> None:
    """Raise ConfigError(key, value, expected, source) unless ``cond``."""
    if not cond:
        raise ConfigError(key, value, expected, source)
