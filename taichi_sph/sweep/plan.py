"""What a sweep runs: ``--vary KEY=V1,V2,...`` lists made into runs (their product, or paired
with ``zip``), each a label and the overrides it sets, every one checked like a config before
any run starts."""
from __future__ import annotations

import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path

from ..config import ConfigError, load_config
from ..config.parse import parse_value, split_key


@dataclass(frozen=True)
class Varied:
    """One ``--vary``: a dotted key and its values (TOML values, as ``--set`` reads them)."""
    key: str
    values: tuple
    texts: tuple[str, ...]             # each value as written, for labels and the table


@dataclass(frozen=True)
class SweepRun:
    """One run of a sweep: its folder's name, the values it sets, and the overrides that set
    them (after the sweep's fixed ``--set`` ones)."""
    label: str
    values: dict                       # key -> value
    overrides: tuple[str, ...] = field(default=())


def split_values(text: str) -> list[str]:
    """``1,2,[3, 4],"a,b"`` -> ``["1", "2", "[3, 4]", '"a,b"']``: commas at the top level
    only, outside brackets and quotes."""
    parts, depth, quote, start = [], 0, None, 0
    for k, c in enumerate(text):
        if quote:
            quote = None if c == quote else quote
        elif c in "\"'":
            quote = c
        elif c in "[{":
            depth += 1
        elif c in "]}":
            depth -= 1
        elif c == "," and depth == 0:
            parts.append(text[start:k].strip())
            start = k + 1
    parts.append(text[start:].strip())
    return parts


def parse_vary(text: str) -> Varied:
    """``KEY=V1,V2,...`` as a Varied, or a ConfigError naming what is wrong."""
    if "=" not in text:
        raise ConfigError(text, None, "--vary KEY=V1,V2,... (a dotted key, then its values "
                          "separated by commas)")
    key, raw = (s.strip() for s in text.split("=", 1))
    split_key(key)
    texts = [t for t in split_values(raw) if t]
    if not texts:
        raise ConfigError(key, raw, "one value or more, separated by commas")
    return Varied(key, tuple(parse_value(t) for t in texts), tuple(texts))


def _label(values: dict[str, str]) -> str:
    """A run folder's name from its values: ``dx=0.01+delta=0.1`` (the keys' last parts),
    any character but letters, digits and ``._=+-`` as _."""
    text = "+".join(f"{k.rsplit('.', 1)[-1]}={v}" for k, v in values.items())
    return "".join(c if (c.isascii() and c.isalnum()) or c in "._=+-" else "_" for c in text)


def plan_runs(config: str | Path, varied: list[Varied], fixed: list[str] = (),
              paired: bool = False) -> list[SweepRun]:
    """The sweep's runs: the product of the values (or, ``paired``, the k-th value of each
    key together; the lists must be as long), each config checked with its overrides here,
    before any run starts, so a bad value stops the sweep with the key that holds it."""
    if not varied:
        raise ConfigError("--vary", None, "at least one --vary KEY=V1,V2,...")
    keys = [v.key for v in varied]
    if len(set(keys)) != len(keys):
        raise ConfigError("--vary", keys, "each key varied once")
    if paired:
        lengths = {len(v.values) for v in varied}
        if len(lengths) != 1:
            raise ConfigError("--zip", [len(v.values) for v in varied],
                              "lists of one length: --zip pairs the k-th values")
        combos = list(zip(*[list(zip(v.values, v.texts)) for v in varied]))
    else:
        combos = list(itertools.product(*[list(zip(v.values, v.texts)) for v in varied]))
    runs = []
    for combo in combos:
        texts = {k: t for k, (_, t) in zip(keys, combo)}
        overrides = tuple(fixed) + tuple(f"{k}={t}" for k, t in texts.items())
        load_config(config, list(overrides))         # the error names the key and value
        runs.append(SweepRun(_label(texts), {k: v for k, (v, _) in zip(keys, combo)},
                             overrides))
    labels = [r.label for r in runs]
    if len(set(labels)) != len(labels):
        raise ConfigError("--vary", labels, "values that give each run its own name")
    return runs


def describe(config: str | Path, runs: list[SweepRun], paired: bool) -> dict:
    """What sweep.json in the sweep's folder says: the config, the runs and how they were
    made (a sweep started again with other values is refused, not mixed)."""
    return {"config": str(config), "paired": paired,
            "runs": [{"label": r.label, "overrides": list(r.overrides)} for r in runs]}


def same_sweep(path: Path, plan: dict) -> bool:
    """Whether the sweep.json at ``path`` describes the same sweep as ``plan``."""
    try:
        return json.loads(path.read_text()) == plan
    except (OSError, ValueError):
        return False
