"""What a sweep gains from running its runs side by side: the 8 runs of δ × α_Π (0.05, 0.1,
0.2, 0.3 × 0.02, 0.1) on the dam break at H/Δx = 20 one after the other (one run at a time
with every core's thread), on the local pool (a run per core, one thread each) and on a Dask
LocalCluster of as many workers, alternating the order over the rounds; each sweep from
empty folders. The three tables are checked to agree but for the timings.

    python benchmarks/sweep.py              # 2 rounds (about 10 min here)
    python benchmarks/sweep.py --rounds 1

Writes benchmarks/RESULTS_sweep.md; the runs go to benchmarks/out/sweep/ (ignored).
"""
from __future__ import annotations

import argparse
import csv
import platform
import shutil
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from taichi_sph.bench.harness import commit  # noqa: E402
from taichi_sph.sweep import parse_vary, run_sweep  # noqa: E402
from taichi_sph.sweep.pool import cores  # noqa: E402

OUT = ROOT / "benchmarks" / "out" / "sweep"
CONFIG = ROOT / "configs" / "dam_break.toml"
FIXED = ["numerics.dx=0.03"]                        # H/Δx = 20
VARY = ["numerics.delta=0.05,0.1,0.2,0.3", "materials.water.artificial_alpha=0.02,0.1"]
TIMING = {"wall_s", "compile_s", "run_s", "particle_steps_per_s"}


def modes(n: int) -> dict[str, dict]:
    return {"one after the other": {"workers": 1, "threads": n},
            "local pool": {"workers": n, "threads": 1},
            "Dask LocalCluster": {"workers": n, "threads": 1, "scheduler": "local-cluster"}}


def table(out: Path) -> list[dict]:
    with open(out / "sweep.csv") as fh:
        return [{k: v for k, v in r.items() if k not in TIMING} for r in csv.DictReader(fh)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args()
    n = cores()
    walls: dict[str, list[float]] = {m: [] for m in modes(n)}
    tables = {}
    for k in range(args.rounds):
        order = list(modes(n).items())
        for name, how in (order if k % 2 == 0 else order[::-1]):
            out = OUT / name.replace(" ", "_")
            shutil.rmtree(out, ignore_errors=True)
            start = time.perf_counter()
            run_sweep(CONFIG, [parse_vary(v) for v in VARY], out, fixed=FIXED,
                      log=lambda *a: None, **how)
            walls[name].append(time.perf_counter() - start)
            tables[name] = table(out)
            print(f"{name}: {walls[name][-1]:.1f} s", flush=True)
    first = next(iter(tables.values()))
    agree = all(t == first for t in tables.values())
    base = statistics.median(walls["one after the other"])
    head = commit()
    lines = ["# Benchmark results: sweeps", "",
             f"Written by `python benchmarks/sweep.py --rounds {args.rounds}` on "
             f"{time.strftime('%Y-%m-%d')}, at {head}, {platform.machine()}, {n} cores: "
             f"`taichi-sph sweep configs/dam_break.toml --set {FIXED[0]} "
             + " ".join(f"--vary {v}" for v in VARY)
             + "`, 8 runs of the dam break at H/Δx = 20 to t = 1.75 s, each a validate in a "
             "process of its own, from empty folders; the modes alternate their order over "
             "the rounds. Wall time of the whole sweep, s:", "",
             "| mode | runs at once × threads | each round | median | speed-up |",
             "|---|---|---|---|---|"]
    for name, how in modes(n).items():
        med = statistics.median(walls[name])
        lines.append(f"| {name} | {how['workers']} × {how['threads']} | "
                     + ", ".join(f"{w:.1f}" for w in walls[name])
                     + f" | {med:.1f} | {base / med:.2f}× |")
    lines += ["", "The three tables (every column but the timings: labels, values, status, "
              "steps, particles, metrics) are "
              + ("identical." if agree else "NOT identical: see benchmarks/out/sweep/."), ""]
    (ROOT / "benchmarks" / "RESULTS_sweep.md").write_text("\n".join(lines), encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
