"""Minimal TOML writer for run configurations.

Python's ``tomllib`` only reads TOML, and runs should save the exact resolved
configuration next to their output so that they can be reproduced. This writer
covers what configurations contain: nested tables, arrays of tables (with their
own sub-tables), and leaves that are bools, ints, floats, strings or (nested)
lists of those. Output is meant to read back identically with ``tomllib``:
floats are written with ``repr`` so they round-trip bit for bit (``inf``,
``-inf`` and ``nan`` included; the sign of a NaN is not kept).
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Mapping
from numbers import Integral
from typing import Any

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_INT64_MIN = -(2**63)
_INT64_MAX = 2**63 - 1


def _quote_string(text: str) -> str:
    """Return ``text`` as a TOML basic string.

    JSON string escaping (``\\"``, ``\\\\``, ``\\n``, ``\\uXXXX`` for other control
    characters) is valid TOML; the one gap is DEL (U+007F), which JSON leaves raw
    but TOML requires escaped. Non-ASCII characters are written as they are,
    since TOML's ``\\u`` escapes cannot express JSON's surrogate pairs.
    """
    return json.dumps(text, ensure_ascii=False).replace("\x7f", "\\u007f")


def _format_key(key: str) -> str:
    """Write a key bare when TOML allows it, quoted otherwise."""
    return key if _BARE_KEY.fullmatch(key) else _quote_string(key)


def _is_array_of_tables(value: Any) -> bool:
    """True for a non-empty list whose items are all tables (``[[name]]`` blocks)."""
    return (
        isinstance(value, (list, tuple))
        and len(value) > 0
        and all(isinstance(item, Mapping) for item in value)
    )


def _format_value(value: Any, key_path: str) -> str:
    """Format an inline value (scalar or list of scalars), or raise naming ``key_path``."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, Integral):
        integer = int(value)
        if not _INT64_MIN <= integer <= _INT64_MAX:
            raise ValueError(f"{key_path}: integer {integer} does not fit TOML's 64 bits")
        return str(integer)
    if isinstance(value, float):
        # float() drops subclasses such as numpy.float64, whose repr is not plain.
        return repr(float(value))
    if isinstance(value, str):
        return _quote_string(value)
    if isinstance(value, (list, tuple)):
        items = (_format_value(item, f"{key_path}[{index}]") for index, item in enumerate(value))
        return "[" + ", ".join(items) + "]"
    if isinstance(value, Mapping):
        raise TypeError(f"{key_path}: tables inside inline arrays are not supported")
    raise TypeError(f"{key_path}: unsupported type {type(value).__name__} for TOML")


def format_value(value: Any, key_path: str = "value") -> str:
    """An inline TOML value (scalar or list of scalars), as the writer spells it: for building
    ``--set KEY=VALUE`` overrides from Python values."""
    return _format_value(value, key_path)


def _check_key(key: Any, parent_path: str) -> str:
    """Return ``key`` if it is a string; TOML keys cannot be anything else."""
    if not isinstance(key, str):
        where = parent_path or "top level"
        raise TypeError(f"{where}: key {key!r} is not a string")
    return key


def _join_path(parent_path: str, key: str) -> str:
    """Dotted path used in error messages, e.g. ``outputs[1].name``."""
    return f"{parent_path}.{key}" if parent_path else key


def _write_table(
    table: Mapping[Any, Any],
    header_keys: tuple[str, ...],
    error_path: str,
    lines: list[str],
    *,
    is_array_element: bool = False,
) -> None:
    """Append ``table`` to ``lines``: its inline values first, then its sub-tables.

    Values must precede sub-table headers because every ``key = value`` after a
    header belongs to that header's table.
    """
    inline_items: list[tuple[str, Any]] = []
    sub_tables: list[tuple[str, Mapping[Any, Any]]] = []
    table_arrays: list[tuple[str, list[Mapping[Any, Any]]]] = []
    for raw_key, value in table.items():
        key = _check_key(raw_key, error_path)
        if isinstance(value, Mapping):
            sub_tables.append((key, value))
        elif _is_array_of_tables(value):
            table_arrays.append((key, list(value)))
        else:
            inline_items.append((key, value))

    dotted = ".".join(_format_key(part) for part in header_keys)
    if is_array_element:
        header: str | None = f"[[{dotted}]]"
    elif header_keys and (inline_items or not (sub_tables or table_arrays)):
        header = f"[{dotted}]"
    else:
        # The root, or a table holding only sub-tables, which their headers define.
        header = None
    if header is not None:
        if lines:
            lines.append("")
        lines.append(header)

    for key, value in inline_items:
        lines.append(f"{_format_key(key)} = {_format_value(value, _join_path(error_path, key))}")
    for key, sub_table in sub_tables:
        _write_table(sub_table, (*header_keys, key), _join_path(error_path, key), lines)
    for key, elements in table_arrays:
        for index, element in enumerate(elements):
            _write_table(
                element,
                (*header_keys, key),
                f"{_join_path(error_path, key)}[{index}]",
                lines,
                is_array_element=True,
            )


def dumps(data: Mapping[str, Any]) -> str:
    """Serialise a nested mapping to a TOML document, preserving key order.

    Raises ``TypeError`` naming the offending key path (e.g. ``solver.dt``) for
    values TOML cannot hold, ``None`` included.
    """
    lines: list[str] = []
    _write_table(data, (), "", lines)
    return "\n".join(lines) + "\n" if lines else ""


def dump(data: Mapping[str, Any], path: str | os.PathLike[str]) -> None:
    """Write ``dumps(data)`` to ``path`` as UTF-8."""
    text = dumps(data)
    with open(path, "w", encoding="utf-8", newline="\n") as file:
        file.write(text)
