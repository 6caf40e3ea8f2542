"""The stress suite: the model driven where SPH codes break, and what it did there. Writes
benchmarks/STABILITY.md and benchmarks/results_stability.json.

Four groups, each row a ``taichi-sph run`` in a process of its own:

- **cfl**: the time step swept upward, every coefficient of E33's limits (numerics.cfl,
  force_cfl, viscous_cfl) multiplied by a factor k, until a run fails; the largest stable k
  is the margin the solver's own choice (k = 1) keeps. The schema caps each coefficient at
  1, so k stops at 4.
- **long**: the hydrostatic tank and the saturated layer for 20 times their usual time, with
  the drift of the energy, the pressure and the particles' positions against time.
- **violent**: the jet at 2 and 5 times its speed, the dam break from a column twice as
  tall (whose spray passes over the tank's right wall: it stops saying so, and with
  domain.outflow runs on without what spilled), the soil collapse with φ near 0 and at 45°, with a large cohesion, and with E two
  decades up and down.
- **jitter**: every particle of the start moved at random by up to 10, 20 and 30% of Δx
  (numerics.initial_jitter).
- **walls**: columns of the paper's soil (configs/soil_collapse.toml) of aspect H/L = 0.5
  (the paper's 0.2 m × 0.1 m), 1, 2 and 3 (L = 0.1 m) collapsing from the back wall, at
  Δx = 5, 4 and 2.5 mm: the stress-free grains at the top of what stays by the wall are
  what creeps through a wall that only interpolates the soil's stress
  (numerics.soil_wall_repulsion), and whose density, held by nothing else, the continuity
  drives towards zero (numerics.soil_density_diffusion).

A row passes when it either runs to its end with bounded energy (no rise above 5% of its
initial energy; with an inflow, no particle faster than twice the jet's speed plus free
fall over the domain: the solver stops a run that breaks either, run.max_energy_rise), or
stops with the instability message (step, time, particle, which
check) and keeps its last frame at the time it stopped: never a silent NaN, never a hang
(a run is killed after ``TIMEOUT_S``); a walls row only when it runs to its end at rest
(``COLUMN_REST``) with no grain past a wall's face. tests/stress/test_stability.py asserts it
row by
(``pytest -m stress``; the rows marked quick run in the default suite).

    python benchmarks/stability.py             # every row (about 30 min on 2026-12-16's
                                               # slow machine)
    python benchmarks/stability.py --group cfl # one group, the others' rows kept
    python benchmarks/stability.py --table-only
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

from taichi_sph.bench.harness import OUT  # noqa: E402
from taichi_sph.bench.stress import (ENERGY_BOUND, matrix, run_sweep,  # noqa: E402
                                     still_water_bound, sweep_margins)


# ---------------------------------------------------------------------------------------

def _e(x, fmt="{:.2e}"):
    return "–" if x is None else fmt.format(x)


def _outcome(r) -> str:
    if r["status"] == "completed":
        return f"completed, {r['why']}"
    return r.get("message") or r["why"]


def write_table(rows: list[dict], path: Path, command: str) -> None:
    lines = ["# Stability under stress", "",
             f"Written by `{command}` on {time.strftime('%Y-%m-%d')}, {platform.machine()}, "
             f"{len(os.sched_getaffinity(0))} cores, taichi 1.7.4 `ti.cpu`, f32. A row passes "
             "(ok) when it runs to its end with bounded energy (no rise above "
             f"{ENERGY_BOUND:.0%} of E0; with an inflow, no particle faster than twice the "
             "jet plus free fall over the domain) or stops with the instability message "
             "(step, time, particle, which check) and keeps its last frame at that time. "
             "`tests/stress/test_stability.py` asserts each (`pytest -m stress`; the quick "
             "rows are in the default suite).", "", GROUP_DAYS, ""]
    cfl = [r for r in rows if r["group"] == "cfl"]
    if cfl:
        lines += ["## The time step swept to failure", "",
                  "Every coefficient of E33's limits (cfl 0.25, force_cfl 0.25, viscous_cfl 0.125 "
                  "by default) times k, each capped at the schema's 1; a case's sweep stops at "
                  "its first failure. Margin: the largest stable k, the factor by which the "
                  "solver's own time step could grow before the run breaks.", "",
                  "| case | k | cfl | steps | mean dt, s | outcome | ok |",
                  "|---|---|---|---|---|---|---|"]
        for r in cfl:
            lines.append(f"| {r['name'].split(' dt×')[0]} | {r['factor']:g} | "
                         f"{min(0.25 * r['factor'], 1.0):g} | {r.get('steps', '–')} | "
                         f"{_e(r.get('mean_dt_s'), '{:.3g}')} | {_outcome(r)} | "
                         f"{'yes' if r['ok'] else 'NO'} |")
        lines += ["", "| case | largest stable k | first failing k | margin of the default |",
                  "|---|---|---|---|"]
        for case, k_ok, k_bad in sweep_margins(cfl):
            lines.append(f"| {case} | {_e(k_ok, '{:g}')} | "
                         f"{_e(k_bad, '{:g}') if k_bad else 'none up to the cap'} | "
                         f"{_e(k_ok, '{:g}×')}{'' if k_bad else ' or more'} |")
        lines.append("")
    for group, title in (("long", "Long runs: 20 times the usual time"),
                         ("violent", "Violent input"), ("jitter", "Perturbed starts"),
                         ("walls", "Soil against a wall")):
        mine = [r for r in rows if r["group"] == group]
        if not mine:
            continue
        lines += [f"## {title}", "", "| row | simulated, s | steps | run s | fastest, m/s | "
                  "energy rise / E0 | outcome | ok |", "|---|---|---|---|---|---|---|---|"]
        for r in mine:
            lines.append(f"| {r['name']} | {_e(r.get('simulated_s'), '{:.4g}')} | "
                         f"{r.get('steps', '–')} | {_e(r.get('run_s'), '{:.1f}')} | "
                         f"{_e(r.get('max_speed_m_s'), '{:.3g}')} | "
                         f"{_e(r.get('energy_rise_over_initial'))} | {_outcome(r)} | "
                         f"{'yes' if r['ok'] else 'NO'} |")
        lines.append("")
        if group == "long":
            lines += drift_table(mine) + ["![drift](figures/stability_long.png)", ""]
            lines += still_water_lines(mine)
        if group == "walls":
            lines += [WALLS_NOTE, ""]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


# Which defaults each group's committed rows ran with (a group rerun by --group keeps the
# others' rows): update it with the rows.
GROUP_DAYS = ("The cfl, violent, jitter and walls groups ran on 2026-12-23 (commit 6d3eac0) "
              "with the defaults of that day: the dummy-particle walls, the soil's bounded "
              "wall repulsion ((D/Δx)(1 - r/Δx)² within one spacing, in place of Monaghan "
              "1994's 12-4 force, which threw the soil collapse jittered by 20% and 30% of Δx "
              "at steps 39 and 44), and water that passes an open tank's walls' outer faces "
              "stopping the run, or removed with domain.outflow (the 2× taller dam break's "
              "two rows, rerun with that rule at its final form, c49151a: its spray had "
              "fallen outside the tank, where a dummy wall holds nothing, and leaked "
              "through the floor's outer end). Those rows ran beside "
              "other work on the same two cores: their run s are high. The long group ran on "
              "2026-12-23 too, with the same code and defaults, after the others.")
WALLS_NOTE = (
    "Two mechanisms, measured on 2026-12-20 (the column of aspect 3 at Δx = 4 mm). Without "
    "the repulsive wall force a grain passes the back wall's first ghost layer at "
    "t = 0.56 s. With it (Monaghan's 12-4 form then, D = 0.03, 0.1 "
    "c_s0²) no grain crosses, but the run stops at t = 0.80–0.82 s: grains at the top of "
    "what stays by the wall, stress-free under the tension cut, have had their density "
    "driven by the continuity to 0.1–0.3 ρ_0 (at Δx = 2.5 mm below zero), and a neighbour "
    "that takes stress again is thrown by its m_j σ/ρ² terms (D = 0.3 lets this column "
    "through, with 0.13 ρ_0 left at its end). In the paper's collapse the "
    "same continuity spreads the density over 0.52–1.09 ρ_0 at Δx = 5 mm. A "
    "Molteni–Colagrossi density diffusion among the soil (numerics.soil_density_diffusion, "
    "δ = 0.1 with c_s0, the default since then) keeps it within 0.77–1.00 ρ_0 in the paper's "
    "case, and both columns of aspect 3 then reach rest. The bounded form of 2026-12-23 "
    "(at most D/Δx) holds every column of the table as the 12-4 form did.")




def drift_table(rows: list[dict]) -> list[str]:
    lines = ["Drift against time (a row per frame at t = 0, 1/4, 1/2, 3/4 and all of the run): "
             "the largest and the mean displacement of the water's (soil's) particles from "
             "their start, in Δx, and the water's layer pressure error against ρgh "
             "(validation.hydrostatic, below the top three layers).", "",
             "| row | t, s | water max / mean displacement, Δx | soil max / mean, Δx | layer "
             "pressure error, max / mean |", "|---|---|---|---|---|"]
    for r in rows:
        d = r.get("drift") or []
        if not d:
            continue
        picks = sorted({0, len(d) // 4, len(d) // 2, 3 * len(d) // 4, len(d) - 1})
        for i in picks:
            f = d[i]
            water = (f"{f['water_max_displacement_dx']:.3f} / {f['water_mean_displacement_dx']:.3f}"
                     if "water_max_displacement_dx" in f else "–")
            soil = (f"{f['soil_max_displacement_dx']:.3f} / {f['soil_mean_displacement_dx']:.3f}"
                    if "soil_max_displacement_dx" in f else "–")
            pressure = (f"{f['layer_pressure_max_rel_error']:.2%} / "
                        f"{f['layer_pressure_mean_rel_error']:.2%}"
                        if "layer_pressure_max_rel_error" in f else "–")
            lines.append(f"| {r['name']} | {f['time_s']:.4g} | {water} | {soil} | {pressure} |")
    return lines + [""]




def still_water_lines(long_rows: list[dict]) -> list[str]:
    """The long rows against issue 2's still-water bound, the largest speed below 1% of
    sqrt(gH) (``pytest -m stress`` asserts it on them; issue 2 sets it for t·sqrt(g/H) =
    20): the largest speed of each row's whole series against it."""
    lines = ["Against the still-water bound (largest speed below 1% of sqrt(gH), issue 2's, "
             "which it sets for t·sqrt(g/H) = 20 and `pytest -m stress` asserts over the whole "
             "of these rows):", "",
             "| row | 1% of sqrt(gH), m/s | largest speed, m/s | of sqrt(gH) | within |",
             "|---|---|---|---|---|"]
    over_any = False
    for r in long_rows:
        if r.get("max_speed_m_s") is None:
            continue
        bound = still_water_bound(r["config"], r["overrides"])
        over = r["max_speed_m_s"] >= bound
        over_any |= over
        lines.append(f"| {r['name']} | {bound:.4f} | {r['max_speed_m_s']:.3g} | "
                     f"{0.01 * r['max_speed_m_s'] / bound:.2%} | {'NO' if over else 'yes'} |")
    lines.append("")
    if over_any:
        lines += [
            "With the dummy-particle walls (2026-12-23) the H/Δx = 20 tank's largest speed is "
            "1.10% of sqrt(gH) and its energy ends 1.0e-3 E0 above its start; with the mirror "
            "ghosts (2026-12-16), 1.12% and 1.96e-3 E0, as read below.", "",
            "Where the tank passes the bound it is not blowing up. The square lattice it starts "
            "from is a metastable packing for SPH's pressure forces: read from the H/Δx = 20 "
            "row's frames (2026-12-16), the particles hold it to t ≈ 20 s (t·sqrt(g/H) ≈ 90; "
            "mean displacement 0.01–0.03 Δx, speeds at most 0.11% of sqrt(gH)); between 22 and "
            "32 s it gives way, first under the free surface and by the side walls (mean "
            "displacement by depth, bottom to top, 0.05 / 0.10 / 0.12 / 0.16 / 0.23 Δx at "
            "27 s), then throughout (0.23–0.58 Δx at 32 s), and the largest speed peaks at "
            "1.12% of sqrt(gH) at 28.2 s as the particles slide into a staggered packing, "
            "which they then keep (0.49 and 0.54 Δx mean displacement at 45 and 90 s; speeds "
            "at most 0.47% of sqrt(gH) after 36 s). The layer pressure stays within 1.7% of "
            "ρgh throughout. After the transition the column's centroid creeps up 0.7 mm in "
            "60 s at constant volume (the energy ends 1.96e-3 E0 above its start, nearly all "
            "of it potential), the new packing settling. A relaxed start (a packing made by a relaxation run, or "
            "particle shifting in the tank) is what would avoid the transition; until then "
            "the row is reported, its bound not widened (`pytest -m stress` marks it a strict "
            "expected failure).", ""]
    return lines


def long_figure(rows: list[dict], path: Path) -> Path | None:
    """The long runs' drift against time: energy change over E0, the largest displacement
    in Δx, and the layer pressure error."""
    mine = [r for r in rows if r["group"] == "long" and r.get("drift") and r.get("energy")]
    if not mine:
        return None
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    for r in mine:
        t_end = r["energy"]["time_s"][-1] or 1.0
        e = r["energy"]
        axes[0].plot(np.array(e["time_s"]) / t_end, e["change_over_initial"], label=r["name"])
        d = r["drift"]
        t = np.array([f["time_s"] for f in d]) / t_end
        for phase, style in (("water", "-"), ("soil", "--")):
            key = f"{phase}_max_displacement_dx"
            if key in d[0]:
                axes[1].plot(t, [f[key] for f in d], style, label=f"{r['name']}, {phase}")
        if "layer_pressure_max_rel_error" in d[0]:
            axes[2].plot(t, [100 * f["layer_pressure_max_rel_error"] for f in d],
                         label=r["name"])
    for ax, title in zip(axes, ("(E - E0) / E0", "largest displacement from the start, Δx",
                                "largest layer pressure error, %")):
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("t / the run's end")
        ax.grid(True, alpha=0.3)
    axes[1].legend(fontsize=6)
    axes[0].legend(fontsize=6)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--group", action="append",
                    choices=("cfl", "long", "violent", "jitter", "walls"),
                    help="run this group only (repeatable), keeping the others' rows")
    ap.add_argument("--table-only", action="store_true")
    args = ap.parse_args()
    results = ROOT / "benchmarks" / "results_stability.json"
    table = ROOT / "benchmarks" / "STABILITY.md"
    old = json.loads(results.read_text()) if results.exists() else []
    if not args.table_only:
        todo = [s for s in matrix() if not args.group or s.group in args.group]
        fresh = run_sweep(todo, OUT / "stability")
        names = {r["name"] for r in fresh}
        order = [s.name for s in matrix()]
        rows = [r for r in old if r["name"] not in names and r["name"] in order] + fresh
        rows.sort(key=lambda r: order.index(r["name"]))
        results.write_text(json.dumps(rows, indent=1, default=float))
    else:
        rows = old
    write_table(rows, table, "python benchmarks/stability.py")
    long_figure(rows, ROOT / "benchmarks" / "figures" / "stability_long.png")
    print(table.read_text())
    sys.exit(0 if all(r["ok"] for r in rows) else 1)


if __name__ == "__main__":
    main()
