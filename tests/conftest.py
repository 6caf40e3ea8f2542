"""Shared fixtures: Taichi on the CPU, the command line, and paths into the repository."""
import subprocess
import sys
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


@pytest.fixture
def cli():
    """Run ``python -m taichi_sph ARGS`` in the repository; returns the CompletedProcess."""
    def run(*args, env=None):
        return subprocess.run([sys.executable, "-m", "taichi_sph", *args], cwd=REPO, env=env,
                              capture_output=True, text=True, timeout=300)
    return run
