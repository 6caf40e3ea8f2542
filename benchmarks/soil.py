"""Run time against error for the soil: the benchmark behind benchmarks/RESULTS_soil.md.

Runs, each as ``taichi-sph run`` would (a run folder per case under benchmarks/out/, ignored
by git), and tables wall time, particle-steps per second and the error against the reference:

- the soil collapse (paper case 3.2, configs/soil_collapse.toml) at Δx = 5, 2.5 and 1.25 mm
  against Bui et al. 2008: final surface RMSE (E34), run-out toe, failure line (RMSE and
  mean distance; its plastic-strain threshold read at 0.03, 0.1 and 0.3 too), and the time
  the kinetic energy falls below 1% of its peak;
- the same at Δx = 2.5 mm without the stress diffusion (E24–E27), and with it applied
  everywhere as E24 is written (the default applies it only where the kernel is whole), at
  2.5 and 1.25 mm: the lowest particle's height shows whether the floor holds;
- the collapse again at the three spacings with the soil's artificial viscosity α_Π = 0.5
  instead of the paper's 0.1: how much of the run-out is the numerical viscosity's;
- the cohesive column (configs/soil_collapse_cohesive.toml, c = 2 kPa) at Δx = 2.5 mm with
  the diffusion where the kernel is whole, everywhere and off: how far its face creeps;
- the geostatic layer (configs/checks/geostatic_layer.toml, H/Δx = 40) with and without it:
  largest speed, σ_yy against -ρ g (depth), the lateral ratio against ν/(1-ν);
- for every row, the stress noise: the RMS of each particle's σ_yy less its neighbours'
  mean within 2h, over ρ g H (validation.soil.stress_roughness), at the last frame and, for
  the collapse, at t = 0.2 s while it runs.

    python benchmarks/soil.py              # everything (about 20 min on 2 cores)
    python benchmarks/soil.py --quick      # Δx = 5 mm only, written under benchmarks/out/
    python benchmarks/soil.py --table-only # rewrite RESULTS_soil.md from the last results
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from taichi_sph.bench.harness import OUT, run_row  # noqa: E402
from taichi_sph.scene import derived  # noqa: E402
from taichi_sph.validation import soil  # noqa: E402
from taichi_sph.validation.cases import frame_near  # noqa: E402
from taichi_sph.validation.reference import load_points  # noqa: E402

COLLAPSE, LAYER = "configs/soil_collapse.toml", "configs/checks/geostatic_layer.toml"
COHESIVE = "configs/soil_collapse_cohesive.toml"
NO_DIFFUSION = ["numerics.stress_diffusion=none"]
EVERYWHERE = ["numerics.stress_diffusion_region=everywhere"]
VISCOUS = ["materials.soil.artificial_alpha=0.5"]
THRESHOLDS = (0.03, 0.1, 0.3)       # the failure line's plastic-strain threshold, read at
RUNNING_FRAME_T = 0.2               # s: the collapse's stress noise is read here as well


def cases(quick: bool):
    ladder = (0.005,) if quick else (0.005, 0.0025, 0.00125)
    out = [(f"soil_collapse dx={dx * 1e3:g}mm", COLLAPSE, [f"numerics.dx={dx}"]) for dx in ladder]
    if not quick:
        out += [("soil_collapse dx=2.5mm, no stress diffusion", COLLAPSE,
                 ["numerics.dx=0.0025", *NO_DIFFUSION]),
                ("soil_collapse dx=2.5mm, stress diffusion everywhere", COLLAPSE,
                 ["numerics.dx=0.0025", *EVERYWHERE]),
                ("soil_collapse dx=1.25mm, stress diffusion everywhere", COLLAPSE,
                 ["numerics.dx=0.00125", *EVERYWHERE]),
                *[(f"soil_collapse dx={dx * 1e3:g}mm, soil α_Π = 0.5", COLLAPSE,
                   [f"numerics.dx={dx}", *VISCOUS]) for dx in ladder],
                ("cohesive column dx=2.5mm", COHESIVE, []),
                ("cohesive column dx=2.5mm, stress diffusion everywhere", COHESIVE, EVERYWHERE),
                ("cohesive column dx=2.5mm, no stress diffusion", COHESIVE, NO_DIFFUSION),
                ("geostatic_layer H/dx=40", LAYER, []),
                ("geostatic_layer H/dx=40, no stress diffusion", LAYER, NO_DIFFUSION)]
    return out


def _noise(cfg, frame, height):
    scale = cfg.materials.soil.density * derived.gravity_magnitude(cfg) * height
    h = cfg.numerics.h_over_dx * cfg.numerics.dx
    return soil.stress_roughness(frame["x"], frame["sigma"][:, 1, 1], 2.0 * h, scale)


def run_one(label, config, overrides):
    cfg, row = run_row(label, config, overrides)
    row.update(soil=row["counts"]["soil"], walls=row["counts"]["walls"])
    out = ROOT / row["run_dir"]
    last = frame_near(out, row["simulated_s"])
    moved = np.linalg.norm(last["displacement"], axis=1)
    row["final"] = {"time_s": float(last["time"]),
                    "lowest_over_dx": float(last["x"][:, 1].min() / cfg.numerics.dx),
                    "max_displacement_m": float(moved.max()),
                    "max_plastic_strain": float(last["plastic_strain"].max()),
                    "front_x_m": float(last["x"][:, 0].max() + 0.5 * cfg.numerics.dx)}
    if cfg.validation.soil_collapse is not None:
        sc = cfg.validation.soil_collapse
        surface, failure = load_points(sc.surface), load_points(sc.failure_line)
        row["failure_line_by_threshold"] = {
            str(th): soil.compare_soil_collapse(last["x"], last["plastic_strain"], cfg.numerics.dx,
                                                surface, failure, plastic_threshold=th)
            for th in THRESHOLDS}
        row["noise_final"] = _noise(cfg, last, 0.1)
        row["noise_running"] = _noise(cfg, frame_near(out, RUNNING_FRAME_T), 0.1)
    elif cfg.validation.geostatic is not None:
        row["noise_final"] = _noise(cfg, last, cfg.validation.geostatic.depth)
    return row


def _f(x, fmt="{:.3f}"):
    return "–" if x is None else fmt.format(x)


def write_table(rows, path: Path, command: str):
    lines = ["# Benchmark results: soil", "",
             f"Written by `{command}` on {time.strftime('%Y-%m-%d')}, {platform.machine()}, "
             f"{len(os.sched_getaffinity(0))} cores, taichi 1.7.4 `ti.cpu`, f32. Wall time of "
             "the stepping loop; compile time (first step included) apart. Particle-steps/s "
             "count soil particles only (walls are extra work). The water's table is "
             "RESULTS_water.md.", "",
             "## Run time against error: soil collapse (paper 3.2) against Bui et al. 2008", "",
             "Final state at t = 1 s. Surface: RMSE (E34) of the height at Bui's 23 points. "
             "Run-out: the x left of which 95% (99%) of the soil lies, against the same "
             "fractions of the area under Bui's surface (0.320 and 0.384 m); front: the "
             "farthest particle (a sheet one particle thick slides on ahead). Failure line: the top of the particles whose accumulated plastic "
             "strain is at most 0.1, RMSE at Bui's points and mean distance of his 9 points to "
             "it; the mean distance at thresholds 0.03 and 0.3 shows how much the choice moves "
             "it. At rest: the time the kinetic energy falls below 1% of its peak. Stress "
             "noise: RMS of σ_yy less its neighbours' mean within 2h, over ρ g H (H = 0.1 m), "
             f"at t = {RUNNING_FRAME_T} s and at the end. Lowest particle: the lowest centre "
             "over Δx at the end (0.5 on the floor; the run stops below -0.5). The stress "
             "diffusion acts where the kernel is whole unless the row says everywhere.", "",
             "| case | soil / walls | steps | compile s | run s | M p-steps/s | surface RMSE mm | "
             "run-out x95 mm (error) | x99 mm (error) | front mm | failure line RMSE mm | "
             "failure line mean distance mm (threshold 0.03 / 0.1 / 0.3) | KE < 1% of peak "
             f"at s | lowest particle / Δx | stress noise t = {RUNNING_FRAME_T} s / end |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if not r["case"].startswith("soil_collapse"):
            continue
        m = r["metrics"].get("soil_collapse")
        if m is None:                    # it went unstable: what it did before, and where
            lines.append(
                f"| {r['case']} | {r['soil']} / {r['walls']} | {r['steps']} | "
                f"{r['compile_s']:.1f} | {r['run_s']:.1f} | "
                f"{r['particle_steps_per_s'] / 1e6:.2f} | {r['message']} | | | "
                f"{r['final']['front_x_m'] * 1e3:.0f} | | | | "
                f"{r['final']['lowest_over_dx']:.2f} | |")
            continue
        by = r["failure_line_by_threshold"]
        dists = " / ".join(_f(by[str(t)]["failure_line_mean_distance_m"] * 1e3, "{:.1f}")
                           for t in THRESHOLDS)
        lines.append(
            f"| {r['case']} | {r['soil']} / {r['walls']} | {r['steps']} | {r['compile_s']:.1f} | "
            f"{r['run_s']:.1f} | {r['particle_steps_per_s'] / 1e6:.2f} | "
            f"{m['surface_rmse_m'] * 1e3:.1f} | {m['runout_x95_m'] * 1e3:.0f} "
            f"({m['runout_x95_error_m'] * 1e3:+.0f}) | {m['runout_x99_m'] * 1e3:.0f} "
            f"({m['runout_x99_error_m'] * 1e3:+.0f}) | {m['front_x_m'] * 1e3:.0f} | "
            f"{m['failure_line_rmse_m'] * 1e3:.1f} | {dists} | "
            f"{_f(m['rest_1pc_time_s'], '{:.2f}')} | {r['final']['lowest_over_dx']:.2f} | "
            f"{r['noise_running']['rms']:.4f} / {r['noise_final']['rms']:.4f} |")
    lines += ["", "## The cohesive column (c = 2 kPa) at Δx = 2.5 mm, 1 s", "",
              "It stands where the cohesionless one runs out: how far anything moved, and how "
              "much yielded, by where the stress diffusion acts.", "",
              "| case | steps | run s | M p-steps/s | largest displacement mm | largest plastic "
              "strain | front mm |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        if not r["case"].startswith("cohesive"):
            continue
        f = r["final"]
        lines.append(f"| {r['case']} | {r['steps']} | {r['run_s']:.1f} | "
                     f"{r['particle_steps_per_s'] / 1e6:.2f} | {f['max_displacement_m'] * 1e3:.2f} "
                     f"| {f['max_plastic_strain']:.4f} | {f['front_x_m'] * 1e3:.1f} |")
    lines += ["", "## Geostatic layer (H = 0.2 m, H/Δx = 40, 1 s)", "",
              "Away from the side walls by 3Δx and below the top 3 layers: the largest layer "
              "error of σ_yy against -ρ g (depth), the lateral ratio σ_xx/σ_yy against the "
              "elastic K0 = ν/(1-ν) = 0.538, the largest speed over the run, the stress noise "
              "(as above, over ρ g H) at the end.", "",
              "| case | soil / walls | steps | run s | M p-steps/s | max speed / sqrt(gH) | "
              "σ_yy layer error max (mean) | σ_xx/σ_yy mean (max error) | σ_zz/σ_yy mean | "
              "stress noise |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        g = r["metrics"].get("geostatic")
        if g is None:
            continue
        lines.append(
            f"| {r['case']} | {r['soil']} / {r['walls']} | {r['steps']} | {r['run_s']:.1f} | "
            f"{r['particle_steps_per_s'] / 1e6:.2f} | {g['max_speed_over_sqrt_gH']:.1e} | "
            f"{g['layer_sigma_yy_max_rel_error'] * 100:.2f}% "
            f"({g['layer_sigma_yy_mean_rel_error'] * 100:.2f}%) | "
            f"{g['lateral_ratio_xx_mean']:.3f} ({g['lateral_ratio_xx_max_rel_error'] * 100:.1f}%) "
            f"| {g['lateral_ratio_zz_mean']:.3f} | {r['noise_final']['rms']:.5f} |")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="Δx = 5 mm only, under benchmarks/out/")
    ap.add_argument("--table-only", action="store_true",
                    help="rewrite RESULTS_soil.md from results_soil.json without running")
    args = ap.parse_args()
    where = OUT if args.quick else ROOT / "benchmarks"
    results = where / ("results_soil_quick.json" if args.quick else "results_soil.json")
    table = where / ("RESULTS_soil_quick.md" if args.quick else "RESULTS_soil.md")
    command = "python benchmarks/soil.py" + (" --quick" if args.quick else "")
    where.mkdir(parents=True, exist_ok=True)
    if args.table_only:
        rows = json.loads(results.read_text())
    else:
        rows = [run_one(*c) for c in cases(args.quick)]
        results.write_text(json.dumps(rows, indent=2, default=float))
    write_table(rows, table, command)
    print(table.read_text())


if __name__ == "__main__":
    main()
