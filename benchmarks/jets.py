"""Run time and scour of the paper's jets: the benchmark behind benchmarks/RESULTS_jets.md.

The vertical jet (paper 4.1, configs/jet_vertical.toml, Δx = 5 mm) and the oblique one (4.2,
configs/jet_oblique.toml, Δx = 2.5 mm), each also a resolution coarser (Δx = 1 cm and 5 mm):
wall time, particle-steps per second (water and soil, summed over each step's live
particles), the particles injected and removed and whether the count adds up at every
series row, and the pit at the end: its depth and half-width to each side of the jet's
axis, its asymmetry, the soil displaced, and the stress wave timed by the soil-stress
probes under the axis against the elastic P wave. A second table gives the pit's asymmetry
against time. No measured pits exist for these cases, so the change from the coarser run
is the measure.

    python benchmarks/jets.py               # about 50 min on 2026-12-16's slow machine
                                            # (20 on one as fast as the other tables')
    python benchmarks/jets.py --videos      # and the paper-resolution runs' videos, by phase
                                            # and state and by vertical stress (in their
                                            # run folders under benchmarks/out/)
    python benchmarks/jets.py --table-only  # rewrite RESULTS_jets.md from the last results
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from taichi_sph.bench.harness import calibration_line, run_row  # noqa: E402
from taichi_sph.io.run_folder import frame_files  # noqa: E402

CASES = [("jet_vertical dx=10mm", "configs/jet_vertical.toml", ["numerics.dx=0.01"]),
         ("jet_vertical dx=5mm (the paper's)", "configs/jet_vertical.toml", []),
         ("jet_oblique dx=5mm", "configs/jet_oblique.toml", ["numerics.dx=0.005"]),
         ("jet_oblique dx=2.5mm (the paper's)", "configs/jet_oblique.toml", []),
         ("jet_oblique_low_nozzle dx=5mm", "configs/jet_oblique_low_nozzle.toml",
          ["numerics.dx=0.005"])]
# The machine's speed on the day: the water dam break at H/Δx = 20, whose row in
# benchmarks/RESULTS_water.md (results_water.json) was measured on an earlier day.
CALIBRATION = ("dam_break H/dx=20", "configs/dam_break.toml",
               ["numerics.dx=0.03", "run.output_interval=0.25"])


ASYMMETRY_TIMES = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5)


def _ms(value) -> str:
    return f"{value * 1e3:.1f}" if value is not None else "–"


def write_table(rows, path: Path, command: str, calibration=None):
    lines = ["# Benchmark results: the jets", "",
             f"Written by `{command}` on {time.strftime('%Y-%m-%d')}, {platform.machine()}, "
             f"{len(os.sched_getaffinity(0))} cores, taichi 1.7.4 `ti.cpu`, f32, 0.5 s of "
             "jet at 10 m/s (c_f0 = 100 m/s from E9). Wall time of the stepping loop, compile "
             "apart; particle-steps/s over each step's live water (buffers included) and soil. "
             "Removed: left the domain (domain.outflow), almost all of the soil as spray "
             "thrown over the box's walls. Count: the water's and the soil's counts equal "
             "their start plus injected minus removed at every series row (every 2 ms). "
             "The nozzles are 10 cm above the bed (5 jet widths); the low-nozzle row, 5 cm."]
    lines += calibration_line(calibration)
    lines += ["",
             "| case | most water / soil at the start | steps | run s | M p-steps/s | injected / removed "
             "(water, soil) | count adds up | pit depth left / right, mm | half-width left / "
             "right, mm | displaced, cm² |",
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
            f"{'yes' if r.get('count_adds_up') else 'NO'} | "
            f"{f['left_depth_m'] * 1e3:.1f} / {f['right_depth_m'] * 1e3:.1f} | "
            f"{f['left_width_m'] * 1e3:.0f} / {f['right_width_m'] * 1e3:.0f} | "
            f"{f['pit_area_m2'] * 1e4:.1f} |")
    lines += ["", "## The stress wave", "",
              "Soil-stress probes under the jet's axis (configs/jet_vertical.toml's "
              "`[[probes]]`, σ_yy every 0.1 ms) time the wave: its arrival is when σ_yy "
              "departs from its geostatic start by 10% (validation.scour.stress_fraction). "
              "The elastic P wave, c_p = sqrt((K + 4G/3)/ρ), would arrive at t_contact + r/c_p, "
              "t_contact being when the jet's front comes within 2h of the bed and begins to "
              "push on it. The implied speed is the inverse slope of arrival against depth, "
              "free of when the wave starts. The frame column is the first frame (every "
              "5 ms) in which a particle at the bottom departs.", "",
              "| case | arrival at 50 / 100 / 150 / 195 mm, ms | P wave at them, ms | implied "
              "speed, m/s | c_p, m/s | at the bottom, by the probes / by the frames, ms |",
              "|---|---|---|---|---|---|"]
    for r in rows:
        w = r.get("metrics", {}).get("scour", {}).get("stress_wave")
        if not w:
            continue
        probes = list(w["probes"].values())
        speed = w["implied_speed_m_s"]
        lines.append(
            f"| {r['case']} | {' / '.join(_ms(p['arrival_s']) for p in probes)} | "
            f"{' / '.join(_ms(p['p_wave_arrival_s']) for p in probes)} | "
            f"{f'{speed:.1f}' if speed else '–'} | {w['p_wave_speed_m_s']:.1f} | "
            f"{_ms(w['at_bottom_s'])} / {_ms(r['metrics']['scour']['stress_wave_at_bottom_s'])} |")
    lines += ["", "## The jet's column", "",
              "Half-way from the exit to the bed, over the frames after the jet reached the "
              "bed: the mean speed along the axis and the width across it of the water there "
              "moving down the jet (validation.scour's jet_column), against free fall from "
              "the exit, V = sqrt(U² + 2 g_a d), and the width its flux gives, W U / V.", "",
              "| case | section, mm from the exit | frames | speed / free fall, m/s | width / "
              "W U / V, mm |", "|---|---|---|---|---|"]
    for r in rows:
        c = r.get("metrics", {}).get("scour", {}).get("jet_column")
        if not c or c["speed_m_s"] is None:
            continue
        lines.append(f"| {r['case']} | {c['distance_from_exit_m'] * 1e3:.0f} | {c['frames']} | "
                     f"{c['speed_m_s']:.2f} / {c['expected_speed_m_s']:.2f} "
                     f"({100 * (c['speed_m_s'] / c['expected_speed_m_s'] - 1):+.1f}%) | "
                     f"{c['width_m'] * 1e3:.1f} / {c['expected_width_m'] * 1e3:.1f} |")
    lines += ["", "## The pit's asymmetry against time", "",
              "(right − left)/(right + left) of the pit's depths and of its half-widths about "
              "the jet's axis (0: symmetric; > 0: deeper, wider on the right, where the "
              "oblique jet flows), and the mean slope of the left and right walls (the deepest "
              "point's depth over its distance to the pit's edge), from scour.csv at the frame "
              "nearest each time.", "",
              "| case | " + " | ".join(f"t = {t:g} s: depth / width asym., slope L / R"
                                       for t in ASYMMETRY_TIMES) + " |",
              "|---|" + "---|" * len(ASYMMETRY_TIMES)]
    for r in rows:
        pit = r.get("asymmetry")
        if not pit:
            continue
        cells = [f"{a['depth_asymmetry']:+.2f} / {a['width_asymmetry']:+.2f}, "
                 f"{a['left_slope']:.2f} / {a['right_slope']:.2f}" for a in pit]
        lines.append(f"| {r['case']} | " + " | ".join(cells) + " |")
    videos = [r for r in rows if r.get("videos")]
    if videos:
        lines += ["", "## Videos", "",
                  "`python benchmarks/jets.py --videos` draws the paper-resolution runs' frames "
                  "(every 5 ms) with `taichi-sph render`, by phase and state (water blue, "
                  "immobile sand red, erodible sand green: displaced by more than Δx) and by "
                  "vertical stress; they land in the run folders (not committed).", "",
                  "| case | video | frames | render s |", "|---|---|---|---|"]
        for r in videos:
            for v in r["videos"]:
                lines.append(f"| {r['case']} | `{v['path']}` | {v['frames']} | "
                             f"{v['render_s']:.1f} |")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def run_one(label, config, overrides):
    from taichi_sph.validation.cases import read_csv
    row = run_row(label, config, overrides)[1]
    run_dir = ROOT / row["run_dir"]
    series = read_csv(run_dir / "series.csv")
    for name in ("injected", "removed_water", "removed_soil"):
        row[name] = int(series[name][-1])
    # the bookkeeping: count = start + injected - removed, at every series row
    row["count_adds_up"] = bool(
        np.array_equal(series["n_water"], series["n_water"][0] + series["injected"]
                       - series["removed_water"])
        and np.array_equal(series["n_soil"], series["n_soil"][0] - series["removed_soil"]))
    pit = read_csv(run_dir / "scour.csv")
    row["asymmetry"] = [
        {k: float(pit[k][int(np.argmin(np.abs(pit["time_s"] - t)))])
         for k in ("time_s", "depth_asymmetry", "width_asymmetry", "left_slope", "right_slope")}
        for t in ASYMMETRY_TIMES]
    return row


def render_videos(row) -> list[dict]:
    """The run's videos by phase and state and by vertical stress (taichi-sph render)."""
    run_dir = ROOT / row["run_dir"]
    frames = len(frame_files(run_dir, missing_ok=True))
    out = []
    for colour in ("phase", "vertical_stress"):
        path = run_dir / f"{run_dir.name}_{colour}.mp4"
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "taichi_sph", "render", str(run_dir),
                        "--color-by", colour, "--out", str(path)], check=True, cwd=ROOT)
        out.append({"path": str(path.relative_to(ROOT)), "frames": frames,
                    "render_s": time.perf_counter() - start})
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--table-only", action="store_true",
                    help="rewrite RESULTS_jets.md from results_jets.json without running")
    ap.add_argument("--videos", action="store_true",
                    help="also render the paper-resolution runs' videos (by phase and state, "
                         "by vertical stress)")
    args = ap.parse_args()
    results = ROOT / "benchmarks" / "results_jets.json"
    table = ROOT / "benchmarks" / "RESULTS_jets.md"
    if args.table_only:
        saved = json.loads(results.read_text())
        rows, calibration = saved["rows"], saved.get("calibration")
    else:
        calibration = run_row(*CALIBRATION)[1]
        rows = [run_one(*c) for c in CASES]
    if args.videos and not args.table_only:
        for row in rows:
            if "the paper's" in row["case"] and row["status"] == "completed":
                row["videos"] = render_videos(row)
    if not args.table_only:
        results.write_text(json.dumps({"calibration": calibration, "rows": rows}, indent=2,
                                      default=float))
    videos = any(r.get("videos") for r in rows)
    write_table(rows, table, "python benchmarks/jets.py" + (" --videos" if videos else ""),
                calibration)
    print(table.read_text())


if __name__ == "__main__":
    main()
