"""The same code on another backend gives the same answer. Vulkan runs here through Mesa's
software driver (lavapipe, installed by scripts/setup.sh); without it the test is skipped."""
import subprocess
import sys

import numpy as np
import pytest

from taichi_sph.config import load_config
from taichi_sph.driver import run_case
from taichi_sph.validation.cases import read_csv

pytestmark = pytest.mark.physics


def _vulkan_available() -> bool:
    probe = "import taichi as ti; ti.init(arch=ti.vulkan); import sys; " \
            "sys.exit(0 if ti.lang.impl.current_cfg().arch == ti.vulkan else 1)"
    return subprocess.run([sys.executable, "-c", probe], capture_output=True).returncode == 0


@pytest.mark.skipif(not _vulkan_available(), reason="no Vulkan device (install mesa-vulkan-drivers)")
def test_vulkan_matches_cpu(tmp_path):
    overrides = ["numerics.dx=0.03", "run.end_time=0.1", "run.output_interval=0"]
    series = {}
    for arch in ("cpu", "vulkan"):
        cfg = load_config("configs/dam_break.toml", overrides + [f"run.arch={arch}"])
        result = run_case(cfg, tmp_path / arch, progress=False)
        assert result.summary["backend"]["arch"] == arch.replace("cpu", "x64")
        series[arch] = read_csv(result.run_dir / "series.csv")
    cpu, gpu = series["cpu"], series["vulkan"]
    assert len(cpu["time_s"]) == len(gpu["time_s"])
    np.testing.assert_allclose(gpu["front_x_m"], cpu["front_x_m"], rtol=0, atol=1e-4)
    np.testing.assert_allclose(gpu["total_J"], cpu["total_J"], rtol=1e-5)
