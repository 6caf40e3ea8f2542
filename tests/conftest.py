"""Shared fixtures: Taichi on the CPU, and paths into the repository."""
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
CONFIGS = REPO / "configs"


@pytest.fixture
def taichi_cpu():
    """A fresh Taichi runtime on the CPU (f32), as the solver's runs use it."""
    import taichi as ti
    ti.init(arch=ti.cpu, default_fp=ti.f32, log_level=ti.WARN)
    yield ti
    ti.reset()


@pytest.fixture
def taichi_cpu_f64():
    import taichi as ti
    ti.init(arch=ti.cpu, default_fp=ti.f64, log_level=ti.WARN)
    yield ti
    ti.reset()
