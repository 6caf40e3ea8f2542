"""Shared fixtures: Taichi on the CPU, the command line, and paths into the repository."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
CONFIGS = REPO / "configs"

# The suite's workers run side by side on the same cores: none of their runs (nor the runs
# they start) binds Taichi's workers to cores (run.pin_threads); test_affinity.py unsets it.
os.environ["TAICHI_SPH_PIN_THREADS"] = "0"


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


def signalled_run(out: Path, signum: int, *overrides: str) -> tuple[int, str, float]:
    """A long dam break (100 s simulated) into ``out``, sent ``signum`` once its series has a
    few rows: (exit code, stderr, seconds from the signal to the exit). The child starts with
    SIGINT at its default: a suite run in the background (`.ci/run &`) hands its children
    SIGINT ignored, and Python then never raises KeyboardInterrupt, so the run would go on to
    its end (it did, twice). A child that outlives the call is killed."""
    args = [a for o in ("run.end_time=100.0", *overrides) for a in ("--set", o)]
    proc = subprocess.Popen([sys.executable, "-m", "taichi_sph", "run", "configs/dam_break.toml",
                             *args, "--out", str(out), "--quiet"], cwd=REPO,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        series = out / "series.csv"
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not (series.is_file()
                                                   and series.read_text().count("\n") > 5):
            time.sleep(0.2)
        proc.send_signal(signum)
        sent = time.monotonic()
        _, err = proc.communicate(timeout=120)
        return proc.returncode, err, time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
