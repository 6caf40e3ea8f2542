"""The key reference (config/reference.py): docs/config.md is what the schema generates, it
documents every key the shipped configs use, and the loader accepts every key it documents."""
from pathlib import Path

import pytest

from taichi_sph.cli import main
from taichi_sph.config import ConfigError, load_config, raw_config, reference

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = sorted((ROOT / "configs").rglob("*.toml"))
DOCUMENTED = {k.name for k in reference.keys()}


def _used_keys(data: dict, prefix: str = "") -> set:
    out = set()
    for name, value in data.items():
        key = f"{prefix}{name}"
        if isinstance(value, dict):
            out |= {key} | _used_keys(value, key + ".")
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            out.add(key + "[]")
            for item in value:
                out |= _used_keys(item, key + "[].")
        else:
            out.add(key)
    return out


def test_docs_config_md_is_what_the_schema_generates():
    written = (ROOT / "docs" / "config.md").read_text(encoding="utf-8")
    assert written == reference.markdown(), \
        "docs/config.md is stale: python scripts/write_config_docs.py"


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.name)
def test_every_key_a_shipped_config_uses_is_documented(path):
    used = _used_keys(raw_config(path)) - {"extends"}
    assert used <= DOCUMENTED, sorted(used - DOCUMENTED)


def test_the_loader_accepts_every_documented_key():
    """Each documented key outside the arrays of tables, set to a value of its type on the
    dam break: whatever the loader then says, it is never that the key does not exist."""
    refused = []
    for k in reference.keys():
        if "[]" in k.name or k.takes in ("a table",):
            continue
        value = {"a number": "1.0", "an integer": "1", "true or false": "true",
                 "a string": '"x"'}.get(k.takes, "[1.0, 1.0]")
        if k.takes.startswith("one of "):
            value = k.takes.split(", ")[0].removeprefix("one of ").replace("'", '"')
        try:
            load_config(ROOT / "configs" / "dam_break.toml", [f"{k.name}={value}"])
        except ConfigError as err:
            if "no such key" in str(err):
                refused.append(k.name)
    assert not refused


def test_keys_prints_a_prefix_and_names_an_unknown_one(capsys):
    assert main(["keys", "numerics.dx"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("numerics.dx  (a number; default required)")
    assert main(["keys", "numerics.no_such"]) == 2
    assert "no config key starts with 'numerics.no_such'" in capsys.readouterr().err
