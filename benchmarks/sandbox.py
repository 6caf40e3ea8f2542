"""How fast the live sandbox keeps up: frames per second, steps per second and simulated seconds
per wall second of `taichi-sph run CONFIG --gui` on the 3200-particle dam break, driven frame by
frame on a virtual display (Xvfb) with the real clock, with the per-frame step budget
(render/sandbox.py, FRAME_BUDGET_S) and without it (every frame steps the whole time-scale's
worth, as before the budget), alternating runs, each in a process of its own.

    python benchmarks/sandbox.py                 # 2 runs of each, 150 frames (~3 min here)
    python benchmarks/sandbox.py --frames 60 --runs 1

Writes benchmarks/RESULTS_sandbox.md.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from taichi_sph.bench.harness import commit  # noqa: E402

DRIVE = """
import json, sys, time
import taichi_sph.render.sandbox as sb
from taichi_sph.config import load_config
if {unbudgeted}:
    sb.FRAME_BUDGET_S, sb.FIRST_STEPS = 1e9, 10**9      # every frame steps to its clock
cfg = load_config("configs/dam_break.toml", ["numerics.dx=0.015"])
box = sb.Sandbox(cfg, log=lambda *a: None)
for _ in range(5):                                      # warm up: compiles, first draws
    box.frame(); box.show()
times, steps, t0 = [], box.sim.steps, box.sim.time
start = time.perf_counter()
for _ in range({frames}):
    a = time.perf_counter(); box.frame(); box.show(); times.append(time.perf_counter() - a)
wall = time.perf_counter() - start
print(json.dumps({{"fps": len(times) / wall, "frame_ms_median": 1e3 * sorted(times)[len(times) // 2],
                  "frame_ms_max": 1e3 * max(times), "steps_per_s": (box.sim.steps - steps) / wall,
                  "sim_s_per_s": (box.sim.time - t0) / wall, "behind": box.behind,
                  "particles": box.sim.water.particles.n}}))
"""


def _one(frames: int, unbudgeted: bool) -> dict:
    script = DRIVE.format(frames=frames, unbudgeted=unbudgeted)
    cmd = [sys.executable, "-c", script]
    if not os.environ.get("DISPLAY"):
        xvfb = shutil.which("xvfb-run")
        if not xvfb:
            sys.exit("benchmarks/sandbox.py needs a display or xvfb-run (scripts/setup.sh)")
        cmd = [xvfb, "-a", "-s", "-screen 0 1400x900x24"] + cmd
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=1800)
    if proc.returncode != 0:
        raise RuntimeError(proc.stderr[-3000:])
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--runs", type=int, default=2, help="alternating runs of each")
    args = ap.parse_args()
    rows = {"with the step budget": [], "without (each frame steps to its clock)": []}
    for _ in range(args.runs):
        for label in rows:
            rows[label].append(_one(args.frames, unbudgeted=label.startswith("without")))
            print(label, rows[label][-1], flush=True)
    head = commit()
    lines = ["# Benchmark results: the live sandbox", "",
             f"Written by `python benchmarks/sandbox.py --frames {args.frames} --runs "
             f"{args.runs}` on {datetime.date.today()}, at {head}, {platform.machine()}, "
             f"{os.cpu_count()} cores, `ti.cpu`, Xvfb: the dam break at Δx = 0.015 m "
             f"({rows['with the step budget'][0]['particles']} water particles) at the sandbox's "
             "default time scale (0.25), driven by the real clock, the medians of the runs.", "",
             "| sandbox | frames/s | frame ms, median | frame ms, max | steps/s | simulated s per s | behind the clock |",
             "|---|---|---|---|---|---|---|"]
    for label, runs in rows.items():
        med = {k: statistics.median(r[k] for r in runs)
               for k in ("fps", "frame_ms_median", "frame_ms_max", "steps_per_s", "sim_s_per_s")}
        lines.append(f"| {label} | {med['fps']:.1f} | {med['frame_ms_median']:.0f} | "
                     f"{med['frame_ms_max']:.0f} | {med['steps_per_s']:.0f} | "
                     f"{med['sim_s_per_s']:.4f} | {'yes' if runs[-1]['behind'] else 'no'} |")
    (ROOT / "benchmarks" / "RESULTS_sandbox.md").write_text("\n".join(lines) + "\n",
                                                            encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
