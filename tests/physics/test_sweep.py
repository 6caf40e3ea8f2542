"""taichi-sph sweep as a user runs it: the same table from the local pool and from a Dask
LocalCluster of two workers, and a sweep killed half-way that, started again, runs only the
runs it had not finished."""
import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.physics
ROOT = Path(__file__).resolve().parents[2]
# still water in a tank, coarse and short: a run is a few seconds, mostly its compile
CONFIG = "configs/checks/hydrostatic_tank.toml"
TINY = ["--set", "numerics.dx=0.05", "--set", "run.end_time=0.02",
        "--set", "run.output_interval=0.01"]
# what must agree between two executors: all but the timings
SAME = ("label", "numerics.delta", "status", "steps", "particles")


def _sweep(out, *extra, check=True):
    proc = subprocess.run([sys.executable, "-m", "taichi_sph", "sweep", CONFIG,
                           *TINY, "--vary", "numerics.delta=0.1,0.2", "--out", str(out),
                           "--workers", "2", *extra], cwd=ROOT, capture_output=True,
                          text=True, timeout=900)
    if check:
        assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


def _table(out):
    with open(out / "sweep.csv") as fh:
        rows = list(csv.DictReader(fh))
    timing = {"wall_s", "compile_s", "run_s", "particle_steps_per_s"}
    return [{k: v for k, v in r.items() if k not in timing} for r in rows]


def test_the_local_pool_and_a_dask_local_cluster_give_the_same_table(tmp_path):
    pytest.importorskip("distributed")
    _sweep(tmp_path / "pool")
    _sweep(tmp_path / "dask", "--scheduler", "local-cluster")
    pool, dask = _table(tmp_path / "pool"), _table(tmp_path / "dask")
    assert [r["label"] for r in pool] == ["delta=0.1", "delta=0.2"]
    assert all(r["status"] == "completed" and int(r["steps"]) > 0 for r in pool)
    metrics = [k for k in pool[0] if k not in SAME]
    assert metrics, "the table holds the runs' metrics"
    assert pool == dask
    md = (tmp_path / "pool" / "sweep.md").read_text()
    assert "| delta=0.1 | 0.1 | completed |" in md


def test_a_sweep_killed_half_way_runs_only_what_is_missing_when_started_again(tmp_path):
    out = tmp_path / "sweep"
    cmd = [sys.executable, "-m", "taichi_sph", "sweep", CONFIG, *TINY,
           "--vary", "numerics.delta=0.1,0.15,0.2", "--out", str(out), "--workers", "1"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)
    first = out / ".sweep" / "delta=0.1.json"        # the sweep's record of a finished run
    deadline = time.time() + 600
    while not first.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert first.exists(), proc.communicate()[0][-3000:]
    os.kill(proc.pid, signal.SIGTERM)            # the sweep alone, as a batch system does
    proc.wait(timeout=120)
    assert proc.returncode == 143 and not (out / "sweep.csv").exists()
    alive = subprocess.run(["pgrep", "-f", str(out)], capture_output=True, text=True).stdout
    assert not alive.strip(), "the sweep stopped, the run it was in the middle of did too"
    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert again.returncode == 0, again.stderr[-3000:]
    log = again.stdout
    assert "delta=0.1: completed (done before)" in log
    assert "delta=0.15: completed (" in log and "delta=0.15: completed (done before)" not in log
    assert "delta=0.2: completed (done before)" not in log
    assert "1 done before" in log
    assert [r["status"] for r in _table(out)] == ["completed"] * 3


def test_the_benchmarks_rows_run_through_the_sweeps_runner(tmp_path):
    """bench.harness.run_process is sweep.pool.run_child: a run in a child process, its
    summary read back and its output kept as run.log in the run folder."""
    from taichi_sph.bench.harness import run_process
    out = tmp_path / "row"
    summary, wall, log = run_process(CONFIG, [t for t in TINY if t != "--set"], out)
    assert summary["status"] == "completed" and wall > 0
    assert (out / "run.log").read_text() == log and "completed" in log
    assert not any(p.name.endswith(".log") for p in tmp_path.iterdir() if p.is_file())
