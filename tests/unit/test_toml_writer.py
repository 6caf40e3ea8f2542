"""Round-trip tests for the TOML writer against the standard-library reader."""

import math
import tomllib

import numpy as np
import pytest

from taichi_sph.io.toml_writer import dump, dumps


def _representative_config() -> dict:
    return {
        "name": 'dam "break" \\ test\nline two\ttab \u00e9\u2603 \U0001f30a \x01 \x7f',
        "dimension": 2,
        "verbose": True,
        "debug": False,
        "sizes": [1, 2, 3],
        "nested_lists": [[0.1, 0.2], [1e-6], [], ["a", "b"], [True, [1, [2]]]],
        "mixed": [1, "two", 3.0],
        "empty": [],
        "domain": {
            "origin": [0.0, -0.0],
            "extent": [3.22, 1e300],
            # smallest normal double: Taichi's runtime turns on flush-to-zero for the whole
            # process, after which Python itself parses subnormals such as 5e-324 as 0.0
            "tiny": 2.2250738585072014e-308,
            "bounds": {"min": -1.0, "max": 1.5},
        },
        "only_sub_tables": {"inner": {"value": 1}, "deeper": {"a": {"b": {"c": "d"}}}},
        "empty_table": {},
        "solver": {
            "dt": 1e-6,
            "cfl": 0.1,
            "large_int": 2**63 - 1,
            "negative_int": -(2**63),
            "kernel": {"type": "wendland_c2", "support": 2.0},
        },
        "bodies": [
            {
                "name": "water",
                "density": 1000.0,
                "box": {"min": [0.0, 0.0], "max": [1.0, 2.0]},
                "emitters": [{"rate": 1.0}, {"rate": 2.0, "shape": {"radius": 0.05}}],
            },
            {"name": "wall", "fixed": True},
            {},
        ],
        "key with spaces": {"quoted.key": 1, "": 2, "ünï": 3, "bare-key_9": 4},
        "outputs": {"fields": ["density", "velocity"], "every": 0.01},
    }


def test_round_trip_of_representative_config():
    config = _representative_config()
    assert tomllib.loads(dumps(config)) == config


def test_float_bits_round_trip():
    values = [0.1, 1e-6, 3.22, 1e300, -0.0, 0.0, 1.0, 1e16, 2.5e-308, 2.2250738585072014e-308, math.pi, -1.7976931348623157e308]
    loaded = tomllib.loads(dumps({"values": values}))["values"]
    assert [v.hex() for v in loaded] == [v.hex() for v in values]
    assert math.copysign(1.0, loaded[4]) == -1.0


def test_non_finite_floats():
    loaded = tomllib.loads(dumps({"a": math.inf, "b": -math.inf, "c": math.nan}))
    assert loaded["a"] == math.inf
    assert loaded["b"] == -math.inf
    assert math.isnan(loaded["c"])


def test_numpy_scalars_are_plain_values():
    text = dumps({"dt": np.float64(0.1), "n": np.int64(7)})
    assert tomllib.loads(text) == {"dt": 0.1, "n": 7}
    assert "np." not in text


def test_layout_puts_values_before_sub_tables_in_key_order():
    text = dumps({"a": {"sub": {"x": 1}, "z": 2, "y": 3}, "b": 4})
    assert text.index("b = 4") < text.index("[a]")
    assert text.index("[a]") < text.index("z = 2") < text.index("y = 3") < text.index("[a.sub]")
    assert list(tomllib.loads(text)["a"]) == ["z", "y", "sub"]


def test_none_raises_type_error_with_key_path():
    with pytest.raises(TypeError, match=r"solver\.kernel\.h"):
        dumps({"solver": {"kernel": {"h": None}}})
    with pytest.raises(TypeError, match=r"bodies\[1\]\.box\.max\[1\]"):
        dumps({"bodies": [{}, {"box": {"max": [1.0, None]}}]})


def test_unsupported_values_raise():
    with pytest.raises(TypeError, match="mixed"):
        dumps({"mixed": [{"a": 1}, 2]})
    with pytest.raises(TypeError, match=r"t\.when"):
        dumps({"t": {"when": object()}})
    with pytest.raises(TypeError, match="not a string"):
        dumps({"t": {1: "x"}})
    with pytest.raises(ValueError, match="big"):
        dumps({"big": 2**63})


def test_dump_writes_utf8_file(tmp_path):
    config = _representative_config()
    path = tmp_path / "config.toml"
    dump(config, path)
    with open(path, "rb") as file:
        assert tomllib.load(file) == config


def test_empty_document():
    assert dumps({}) == ""
    assert tomllib.loads(dumps({})) == {}
