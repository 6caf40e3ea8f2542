"""taichi-sph against PySPH's δ-SPH on the same dam break, side by side on this machine.

Installs PySPH into an environment of its own on first use (benchmarks/out/pysph-venv:
``pip install pysph==1.0b2``, which compiles its Cython with OpenMP), then at each spacing
runs, one after the other, the paper's dam break (configs/dam_break.toml) in taichi-sph and
the same scene in PySPH (benchmarks/pysph_dam_break.py: same column, tank, spacing, h = 1.2 Δx,
cubic spline, simulated time, OpenMP on every core). Tables each code's fluid particle-steps
per second, its wall time to the same simulated time, and its error on Buchner's P1 (read the
same way: the sensor's face, running mean over ΔT = 0.1, validation.metrics), so that the
time to reach an error can be read off as well as the throughput. Writes
benchmarks/results_peers.json, which benchmarks/run.py tables in RESULTS.md: a command's rows
replace those of the same spacing and simulated time, the others stay.

    python benchmarks/peers.py                      # Δx = 0.03, 0.015, 0.009 m
    python benchmarks/peers.py --dx 0.015           # one spacing
    python benchmarks/peers.py --dx 0.009 --end-time 0.5   # throughput only, P1 not judged

Δx = 0.009 m gives 8911 fluid particles, about the count of PySPH's own dam_break_2d example
that ../shared/PEERS.md timed (8978).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from taichi_sph.bench.harness import OUT, run_process  # noqa: E402
from taichi_sph.validation import metrics  # noqa: E402
from taichi_sph.validation.reference import load_series  # noqa: E402

VENV = OUT / "pysph-venv"
PYSPH = "pysph==1.0b2"
BUCHNER_P1 = "dam_break_pressure/trixiparticles_buchner2002_P1.csv"
H, G, RHO0, END_T = 0.6, 9.81, 1000.0, 1.75
FILTER_T, RMSE_T = 0.1, (2.0, 6.5)


def ensure_pysph() -> Path:
    """PySPH's python, its environment made and PySPH installed on first use."""
    python = VENV / "bin" / "python"
    if python.exists() and subprocess.run([python, "-c", "import pysph"],
                                          capture_output=True).returncode == 0:
        return python
    print(f"installing {PYSPH} into {VENV} (it compiles; a few minutes)", flush=True)
    subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True)
    subprocess.run([python, "-m", "pip", "install", "-q", "--upgrade", "pip"], check=True)
    subprocess.run([python, "-m", "pip", "install", "-q", PYSPH], check=True)
    return python


def p1_errors(t: np.ndarray, p: np.ndarray) -> dict:
    """P1 (Pa against time) against Buchner's record, as validation.cases reads a probe."""
    T, P = t * np.sqrt(G / H), p / (RHO0 * G * H)
    keep = np.concatenate([[True], np.diff(T) > 0])
    T, P = T[keep], P[keep]
    ref_T, ref_P = load_series(BUCHNER_P1)
    return metrics.compare_pressure(T, metrics.running_mean(T, P, FILTER_T), ref_T, ref_P,
                                    sim_P_unfiltered=P, rmse_interval=RMSE_T)


def _whole(end: float) -> bool:
    """Whether a run of ``end`` s is the whole dam break, so that its P1 is judged."""
    return end >= END_T - 1e-9


def run_pysph(python: Path, dx: float, threads: int, end: float = END_T) -> dict:
    out = OUT / "peers" / f"pysph_dx={dx:g}_t={end:g}"
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    cmd = [str(python), str(ROOT / "benchmarks" / "pysph_dam_break.py"), "--openmp",
           "--dx", repr(dx), "--tf", repr(end), "-d", str(out), "--disable-output"]
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    (out / "peers.log").parent.mkdir(parents=True, exist_ok=True)
    (out / "peers.log").write_text(proc.stdout + proc.stderr)
    timing_path = out / "timing.json"
    code = f"PySPH 1.0b2, δ-SPH, PEC, OpenMP {threads} threads"
    if proc.returncode != 0 or not timing_path.exists():
        log = proc.stdout + proc.stderr
        diverged = "Particles are probably diverging" in log
        return {"code": code, "dx": dx, "end_time_s": end,
                "status": ("diverged (PySPH: 'particles are probably diverging', then its "
                           "neighbour search gave up)" if diverged else
                           f"failed (exit {proc.returncode})"),
                "message": log[-600:], "process_s": wall}
    timing = json.loads(timing_path.read_text())
    probe = np.loadtxt(out / "probe_P1.csv", delimiter=",", skiprows=1)
    rate = timing["fluid"] * timing["steps_timed"] / timing["loop_s"]
    return {"code": code, "dx": dx, "end_time_s": end,
            "status": "completed" if timing["simulated_s"] >= end - 1e-6 else
            f"stopped at t = {timing['simulated_s']:.3g} s",
            "fluid": timing["fluid"], "walls": timing["walls"], "steps": timing["steps"],
            "loop_s": timing["loop_s"], "process_s": wall, "simulated_s": timing["simulated_s"],
            "particle_steps_per_s": rate,
            "p1": (p1_errors(probe[:, 0], probe[:, 1])
                   if _whole(end) and len(probe) > 10 else None)}


def run_taichi_sph(dx: float, end: float = END_T) -> dict:
    out = OUT / "peers" / f"taichi_sph_dx={dx:g}_t={end:g}"
    s, wall, _ = run_process("configs/dam_break.toml",
                             [f"numerics.dx={dx!r}", "run.output_interval=0.25",
                              f"run.end_time={end!r}"], out)
    return {"code": "taichi-sph, ti.cpu, every core", "dx": dx, "end_time_s": end,
            "status": s["status"],
            "fluid": s["counts"]["water"], "walls": s["counts"]["walls"], "steps": s["steps"],
            "loop_s": s["wall_time_s"]["run"], "process_s": wall,
            "simulated_s": s["simulated_time_s"],
            "particle_steps_per_s": s["particle_steps_per_s"],
            "p1": s["metrics"].get("probes", {}).get("P1") if _whole(end) else None}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dx", type=float, nargs="+", default=[0.03, 0.015, 0.009])
    ap.add_argument("--threads", type=int, default=len(os.sched_getaffinity(0)))
    ap.add_argument("--end-time", type=float, default=END_T,
                    help=f"simulated time, s (default {END_T}: the whole run, P1 judged; "
                         "shorter: throughput only)")
    args = ap.parse_args()
    python = ensure_pysph()
    rows = []
    end = args.end_time
    for dx in args.dx:                      # side by side, one spacing at a time
        for run in (lambda: run_taichi_sph(dx, end),
                    lambda: run_pysph(python, dx, args.threads, end)):
            row = run()
            rows.append(row)
            rate = (row.get("particle_steps_per_s") or 0) / 1e6
            print(f"{row['code']} dx={dx:g}: {row['status']}, {row.get('loop_s') or 0:.1f} s, "
                  f"{rate:.2f} M p-steps/s", flush=True)
    command = " ".join(["python benchmarks/peers.py", *sys.argv[1:]])
    path = ROOT / "benchmarks" / "results_peers.json"
    kept = []                   # rows of earlier commands at other (spacing, end time)
    if path.exists():
        fresh = {(r["dx"], r["end_time_s"]) for r in rows}
        kept = [r for r in json.loads(path.read_text())["rows"]
                if (r["dx"], r["end_time_s"]) not in fresh]
    today = time.strftime("%Y-%m-%d")
    for r in rows:
        r["date"], r["command"] = today, command
    merged = sorted(kept + rows, key=lambda r: (-r["end_time_s"], -r["dx"],
                                                not r["code"].startswith("taichi")))
    result = {"date": today, "commands": sorted({r["command"] for r in merged}),
              "rows": merged}
    path.write_text(json.dumps(result, indent=1, default=float))
    print("written benchmarks/results_peers.json; python benchmarks/run.py --table-only "
          "tables it in RESULTS.md")


if __name__ == "__main__":
    main()
