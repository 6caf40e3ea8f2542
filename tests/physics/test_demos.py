"""Every demo also runs as a test, at a tiny size."""
import importlib.util
from pathlib import Path

import pytest

pytestmark = pytest.mark.physics
DEMOS = Path(__file__).resolve().parents[2] / "demos"


def _load(name):
    spec = importlib.util.spec_from_file_location(name, DEMOS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_dam_break_demo(tmp_path):
    result = _load("dam_break").main(["--dx", "0.05", "--end", "0.1", "--backend", "headless",
                                      "--out", str(tmp_path / "d")])
    assert result.summary["status"] == "completed"
    assert (tmp_path / "d" / "pressure_P1.png").stat().st_size > 10_000
    # render.frame_interval left to its default: 5 s of video at 30 fps, whatever the run's length
    assert result.summary["video"]["frames"] == 151
    assert (tmp_path / "d" / "dam_break_pressure.mp4").stat().st_size > 1000


def test_build_scene_demo(tmp_path):
    result = _load("build_scene").main(["--dx", "0.05", "--end", "0.1",
                                        "--out", str(tmp_path / "b")])
    s = result.summary
    assert s["status"] == "completed" and s["counts"]["walls"] > 0
    assert (tmp_path / "b" / "water_over_a_step_speed.mp4").stat().st_size > 1000
