"""Run time and scour of the paper's jets: the benchmark behind benchmarks/RESULTS_jets.md.

The vertical jet (paper 4.1, configs/jet_vertical.toml, Δx = 5 mm) and the oblique one (4.2,
configs/jet_oblique.toml, Δx = 2.5 mm), each also a resolution coarser (Δx = 1 cm and 5 mm):
wall time, particle-steps per second (water and soil, at the end of the run), dt, the
particles injected and removed, and the pit at the end: its depth and half-width to each side
of the jet's axis, the soil displaced, and when the stress wave reached the bed's bottom. No
measured pits exist for these cases, so the change from the coarser run is the measure.

    python benchmarks/jets.py               # about 15 min
    python benchmarks/jets.py --table-only  # rewrite RESULTS_jets.md from the last results
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from runs import run_row  # noqa: E402

CASES = [("jet_vertical dx=10mm", "configs/jet_vertical.toml", ["numerics.dx=0.01"]),
         ("jet_vertical dx=5mm (the paper's)", "configs/jet_vertical.toml", []),
         ("jet_oblique dx=5mm", "configs/jet_oblique.toml", ["numerics.dx=0.005"]),
         ("jet_oblique dx=2.5mm (the paper's)", "configs/jet_oblique.toml", [])]


def write_table(rows, path: Path, command: str):
    lines = ["# Benchmark results: the jets", "",
             f"Written by `{command}` on {time.strftime('%Y-%m-%d')}, {platform.machine()}, "
             f"{len(os.sched_getaffinity(0))} cores, taichi 1.7.4 `ti.cpu`, f32, 0.5 s of "
             "jet at 10 m/s (c_f0 = 100 m/s from E9). Wall time of the stepping loop, compile "
             "apart; particle-steps/s over each step's live water (buffers included) and soil. "
             "Removed: left the domain (domain.outflow), the soil as spray thrown above its "
             "top (0.35 m) or over the box's walls.", "",
             "| case | most water / soil at the start | steps | run s | M p-steps/s | injected / removed "
             "(water, soil) | pit depth left / right, mm | half-width left / right, mm | "
             "displaced, cm² | stress wave at the bottom, s |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["status"] != "completed" or "scour" not in r["metrics"]:
            lines.append(f"| {r['case']} | | {r['steps']} | {r['run_s']:.1f} | | "
                         f"{r['message']} | | | | |")
            continue
        m, e = r["metrics"]["scour"], r["metrics"]["energy"]
        f = m["final"]
        lines.append(
            f"| {r['case']} | {e['n_water_max']} / {r['counts']['soil']} | {r['steps']} | "
            f"{r['run_s']:.1f} | {r['particle_steps_per_s'] / 1e6:.2f} | "
            f"{r['injected']} / {r['removed_water']}, {r['removed_soil']} | "
            f"{f['left_depth_m'] * 1e3:.1f} / {f['right_depth_m'] * 1e3:.1f} | "
            f"{f['left_width_m'] * 1e3:.0f} / {f['right_width_m'] * 1e3:.0f} | "
            f"{f['pit_area_m2'] * 1e4:.1f} | {m['stress_wave_at_bottom_s']:.4f} |")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def run_one(label, config, overrides):
    from taichi_sph.validation.cases import read_csv
    row = run_row(label, config, overrides)[1]
    series = read_csv(ROOT / row["run_dir"] / "series.csv")
    for name in ("injected", "removed_water", "removed_soil"):
        row[name] = int(series[name][-1])
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--table-only", action="store_true",
                    help="rewrite RESULTS_jets.md from results_jets.json without running")
    args = ap.parse_args()
    results = ROOT / "benchmarks" / "results_jets.json"
    table = ROOT / "benchmarks" / "RESULTS_jets.md"
    rows = (json.loads(results.read_text()) if args.table_only
            else [run_one(*c) for c in CASES])
    if not args.table_only:
        results.write_text(json.dumps(rows, indent=2, default=float))
    write_table(rows, table, "python benchmarks/jets.py")
    print(table.read_text())


if __name__ == "__main__":
    main()
