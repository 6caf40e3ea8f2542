"""Run time against error for the water solver: the benchmark behind benchmarks/RESULTS_water.md.

Runs, each as ``taichi-sph`` would (a run folder per case under benchmarks/out/, ignored by
git), and tables wall time, particle-steps per second and the error against the reference:

- the dam break (paper case 3.1) at H/Δx = 20, 40, 80 with the default walls (dummy
  particles, numerics.water_wall = "adami2012"): the four wall points against De Courcy et
  al. (2024)'s converged simulation, beside TrixiParticles.jl's own WCSPH and EDAC records
  scored by the same code; P1 and P2 against Buchner (2002), reported with the sensor's
  definition; energy and mass;
- the Martin & Moyce (1952) column at a/Δx = 20, 40: front RMSE;
- the hydrostatic tank at H/Δx = 40 for t·sqrt(g/H) = 20;
- the dam break at H/Δx = 80 with the other laminar-viscosity form, for its cost;
- the spread of the dam break's metrics when only the time step changes (Courant number
  0.24 and 0.26 beside the default 0.25): what a single run's error can be trusted to;
- with ``--mirror``, the same ladder for the earlier default walls, mirror ghosts
  (``water_wall = "mirror_ghosts"``), and its options (ghosts sampled at their own
  position, the capped wall gradient, walls that only push, particle shifting with and
  without its anti-clustering term, the continuity renormalised next to walls, linear
  probes), with their spreads; without it their rows are kept from results_water.json;
- with ``--fine``, the dam break at H/Δx = 160 (the default walls; the mirror ghosts and
  their renormalised continuity too with ``--mirror``): the ladder's fourth rung.

    python benchmarks/water.py            # the default walls' rows (about 15 min on 2 cores
                                          # on the reference day)
    python benchmarks/water.py --mirror   # and the mirror ghosts' (about 50 min more)
    python benchmarks/water.py --quick    # H/Δx = 20, 40, default walls only (about 2 min),
                                          # written under benchmarks/out/
    python benchmarks/water.py --table-only   # rewrite RESULTS_water.md from the last results
    python benchmarks/water.py --only "linear probes"   # rerun the rows whose name holds
                                                       # the text, keep the others
    python benchmarks/water.py --fine     # add H/Δx = 160 (about 10 min on the reference day)

Writes benchmarks/RESULTS_water.md (committed), benchmarks/results_water.json,
docs/dam_break_wall_convergence.png (the wall points' RMSE at each resolution beside the peer's
records), docs/dam_break_convergence.png (P1's errors against Buchner at each resolution, beside
Marrone et al. 2011's own records and the band Buchner's record is known to; both drawn from the
JSON and the stored records alone) and docs/dam_break_wall_points.png (the H/Δx = 80 records,
from the run folders); --quick writes benchmarks/out/RESULTS_water_quick.md and
results_water_quick.json instead, so that a quick check leaves the committed table whole.
"""
from __future__ import annotations

import argparse
import json
import platform
import re
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from taichi_sph.bench.harness import OUT, merge_rows, run_process, run_row  # noqa: E402
from taichi_sph.config import load_config  # noqa: E402
from taichi_sph.validation import metrics  # noqa: E402
from taichi_sph.validation.peers import (MARRONE, MARRONE_RUNS, WALL_POINTS,  # noqa: E402
                                         experiment_bands, judged, peer_rows, record,
                                         reference_spread, trixi_rows)
from taichi_sph.validation.reference import load_series  # noqa: E402


def _dam_break():
    """configs/dam_break.toml, whose [validation] names the wall points' references."""
    return load_config(ROOT / "configs/dam_break.toml")

MM_TABLE = "dam_break_front/MM1952_n2_2_a2.25in_front_table_ocellaris.csv"
MM_PYSPH = "dam_break_front/pysph_martin_moyce_n2_2_a2.25in.csv"


# The walls beside the default (dummy particles, numerics.water_wall = "adami2012"): the
# earlier default, mirror ghosts (bit-identical to it), and its options, each a ladder of
# its own. Their rows ran on 2026-12-15/17 and are kept; --mirror reruns them.
MIRROR = "mirror ghosts"
MIRROR_GHOSTS = ["numerics.water_wall=mirror_ghosts"]
GHOST_POSITION = "mirror ghosts at their own position"
SHIFTING = "mirror ghosts, particle shifting"
SHIFTING_R0 = "mirror ghosts, particle shifting with R = 0"
RENORMALISED = "mirror ghosts, renormalised wall continuity, shifting with R = 0"
SHIFTING_AND_LINEAR = "mirror ghosts, particle shifting, linear probes"
LINEAR_PROBES = ["probes.0.interpolation=linear", "probes.1.interpolation=linear"]
R0 = ["numerics.particle_shifting=sun2017", "numerics.shifting_anti_clustering=0.0"]
OPTIONS = {MIRROR: MIRROR_GHOSTS,
           GHOST_POSITION: [*MIRROR_GHOSTS, "numerics.ghost_sampling=ghost_position"],
           "mirror ghosts, capped wall gradient": [*MIRROR_GHOSTS,
                                                   "numerics.wall_gradient=capped"],
           "mirror ghosts, walls push only": [*MIRROR_GHOSTS, "numerics.wall_tension=push_only"],
           SHIFTING: [*MIRROR_GHOSTS, "numerics.particle_shifting=sun2017"],
           SHIFTING_R0: [*MIRROR_GHOSTS, *R0],
           RENORMALISED: [*MIRROR_GHOSTS, "numerics.wall_continuity=renormalised", *R0],
           "mirror ghosts, linear probes": [*MIRROR_GHOSTS, *LINEAR_PROBES],
           SHIFTING_AND_LINEAR: [*MIRROR_GHOSTS, "numerics.particle_shifting=sun2017",
                                 *LINEAR_PROBES]}
# The time-step spread: the dam break again at these Courant numbers (the default is 0.25).
# Its violent phase is chaotic, so a change of dt alone moves the splash, and with it P1.
SPREAD_CFL = (0.24, 0.26)
SPREAD_OF = {"default walls": [],
             **{of: OPTIONS[of] for of in (MIRROR, GHOST_POSITION, SHIFTING, SHIFTING_R0,
                                           RENORMALISED, SHIFTING_AND_LINEAR)}}


def _dam_break_label(n: int, of: str = "default walls", cfl: float | None = None) -> str:
    """The dam break's row name: resolution, then the wall option and the Courant number
    where they are not the default."""
    label = f"dam_break H/dx={n}" + ("" if of == "default walls" else f", {of}")
    return label if cfl is None else f"{label}, C = {cfl}"


DAM_BREAK_H = 0.6     # configs/dam_break.toml's water height: Δx = H / (H/Δx)


def cases(quick: bool, mirror: bool = True):
    """Every row of the benchmark in its order; without ``mirror`` the default walls' only
    (the mirror ghosts' rows are then kept from the last run)."""
    H = DAM_BREAK_H
    ladder = [20, 40] if quick else [20, 40, 80]
    for n in ladder:
        yield (_dam_break_label(n), "configs/dam_break.toml",
               [f"numerics.dx={H / n!r}", "run.output_interval=0.25"])
    for n in (20, 40):
        yield (f"martin_moyce a/dx={n}", "configs/martin_moyce.toml",
               [f"numerics.dx={0.2 / n!r}", "run.output_interval=0.85"])
    if not quick:
        yield ("hydrostatic_tank H/dx=40", "configs/checks/hydrostatic_tank.toml", [])
        yield ("dam_break H/dx=80, newtonian_stress", "configs/dam_break.toml",
               [f"numerics.dx={H / 80!r}", "run.output_interval=0.25",
                "numerics.laminar_viscosity=newtonian_stress"])
        for label, options in OPTIONS.items() if mirror else ():
            for n in (20, 40, 80):
                yield (_dam_break_label(n, label), "configs/dam_break.toml",
                       [f"numerics.dx={H / n!r}", "run.output_interval=0.25", *options])
    for of, options in SPREAD_OF.items():
        if (quick or not mirror) and of != "default walls":   # the options' rows: full mode
            continue
        for n in ladder:
            for cfl in SPREAD_CFL:
                yield (_dam_break_label(n, of, cfl), "configs/dam_break.toml",
                       [f"numerics.dx={H / n!r}", "run.output_interval=0.25",
                        f"numerics.cfl={cfl}", *options])


# The ladder's fourth rung, H/Δx = 160 (51 200 particles), one run each at C = 0.25 for the
# default walls, the mirror ghosts and their renormalised wall continuity: what the errors
# settle to. About 10–12 min each on the reference day, so not in the full run (``--fine``;
# the mirror ghosts' two ran on 2026-12-17 and are kept unless --mirror is given too).
FINE = 160
FINE_OF = ("default walls", MIRROR, RENORMALISED)


def fine_cases(mirror: bool = True):
    for of in FINE_OF if mirror else FINE_OF[:1]:
        yield (_dam_break_label(FINE, of), "configs/dam_break.toml",
               [f"numerics.dx={DAM_BREAK_H / FINE!r}", "run.output_interval=0.25", *OPTIONS.get(of, [])])


def run_one(label, config, overrides):
    cfg, row = run_row(label, config, overrides)
    row.update(kernel=cfg.numerics.kernel, laminar_viscosity=cfg.numerics.laminar_viscosity,
               water=row["counts"]["water"], walls=row["counts"]["walls"],
               date=time.strftime("%Y-%m-%d"))
    return row


def _written_on(path: Path) -> str | None:
    """The day in an existing table's first line ("Written by ... on YYYY-MM-DD"): the day of
    the full run whose rows the table holds, kept when --only, --fine or --table-only rewrite it."""
    if not path.exists():
        return None
    found = re.search(r" on (\d{4}-\d{2}-\d{2}),", path.read_text(encoding="utf-8"))
    return found.group(1) if found else None


def other_days_line(rows, day: str) -> list[str]:
    """The rows that ran on another day than the table's (a row without a date ran on the
    table's day), with their days: their times are those days' machine's."""
    others = {}
    for r in rows:
        if r.get("date", day) != day:
            others.setdefault(r["date"], []).append(r["case"])
    if not others:
        return []
    days = [", ".join(f"`{case}`" for case in cases) + f" on {d}"
            for d, cases in sorted(others.items())]
    return ["", "Rows run on another day than the table's (their times are that day's "
            "machine's, which has run up to 3.4 times slower): " + "; ".join(days) + "."]


def _f(x, fmt="{:.3f}"):
    return "–" if x is None else fmt.format(x)


def _point(p):
    if p is None:
        return "–"
    return f"{_f(p['impact_time_error'], '{:+.2f}')}, {_f(p['rmse_window'], '{:.3f}')}"


def _front(entry):
    shifted = entry.get("with_gate_shift")
    return f"{entry['rmse']:.3f}" + (f" ({shifted['rmse']:.3f})" if shifted else "")


def _energy(e):
    return (f"{_f(e['largest_rise_over_initial'], '{:.1e}')}, "
            f"{_f(e['largest_step_rise_over_initial'], '{:.1e}')}")


NOTES = "<!-- notes: written by hand, kept when the tables are rewritten -->"


def spread_table(rows) -> list[str]:
    """Lowest and highest value of each P1/P2 metric over the Courant numbers 0.24, 0.25
    and 0.26 (the 0.25 run is the ladder's own row), per resolution and wall."""
    by_case = {r["case"]: r for r in rows}
    found = []
    for of in SPREAD_OF:
        for n in (20, 40, 80):
            runs = [by_case.get(_dam_break_label(n, of, c)) for c in (None, *SPREAD_CFL)]
            if any(r is None for r in runs):
                continue
            failed = [c for r, c in zip(runs, (0.25, *SPREAD_CFL)) if r["status"] != "completed"]
            probes = [r["metrics"]["probes"] for r in runs if r["status"] == "completed"]
            found.append((f"H/dx={n}, {of}", probes, failed))
    if not found:
        return []

    def span(probes, probe, key, fmt):
        values = [p[probe][key] for p in probes]
        return f"{fmt.format(min(values))} … {fmt.format(max(values))}"

    lines = ["", "The spread of one run's error: the same dam break with the Courant number at "
             "0.24, 0.25 (the rows above) and 0.26, lowest … highest. The violent phase is "
             "chaotic, so a change of dt alone moves the splash and what P1 and P2 read; a run "
             "that went unstable is named and left out of the range.", "",
             "| resolution, walls | P1 impact ΔT | peak error | plateau error | P1 RMSE | P2 RMSE |",
             "|---|---|---|---|---|---|"]
    for label, probes, failed in found:
        if failed:
            label += " (" + ", ".join(f"C = {c}: unstable" for c in failed) + ")"
        lines.append(f"| {label} | {span(probes, 'P1', 'impact_time_error', '{:+.3f}')} | "
                     f"{span(probes, 'P1', 'first_peak_error', '{:+.0%}')} | "
                     f"{span(probes, 'P1', 'plateau_error', '{:+.0%}')} | "
                     f"{span(probes, 'P1', 'rmse_window', '{:.3f}')} | "
                     f"{span(probes, 'P2', 'rmse_window', '{:.3f}')} |")
    return lines


def _ladder_rows_with(rows, probes) -> list[dict]:
    """The completed runs at the default Courant number whose metrics hold all ``probes``."""
    return [r for r in rows if r["status"] == "completed" and ", C = " not in r["case"]
            and all(p in r["metrics"].get("probes", {}) for p in probes)]


def _p1_cells(p1) -> str:
    """A P1 record's cells: impact ΔT, first peak (raw), peak error, plateau, plateau error,
    RMSE."""
    return (f"{_f(p1['impact_time_error'], '{:+.2f}')} | {_f(p1['sim']['first_peak'], '{:.2f}')} "
            f"({_f(p1['sim_unfiltered']['first_peak'], '{:.2f}')}) | "
            f"{_f(p1['first_peak_error'], '{:+.0%}')} | {_f(p1['sim']['plateau_mean'], '{:.3f}')} | "
            f"{_f(p1['plateau_error'], '{:+.0%}')} | {_f(p1['rmse_window'], '{:.3f}')}")


def force_table(rows) -> list[str]:
    """P1 and P2 read as the wall's force on the water per length of their faces
    (``quantity = "wall_force"``), one row per run at the default Courant number."""
    found = _ladder_rows_with(rows, ("P1_force", "P2_force"))
    if not found:
        return []
    lines = ["", "The same faces read as the force the ghosts behind them exert on the water, "
             "per unit length (`quantity = \"wall_force\"`: the momentum the wall takes from "
             "the flow, which a transducer's membrane integrates), against Buchner 2002 as "
             "above.", "",
             "| case | P1 impact ΔT | P1 first peak (raw) | peak error | P1 plateau | "
             "plateau error | P1 RMSE (T 2–6.5) | P2 RMSE |", "|---|---|---|---|---|---|---|---|"]
    for r in found:
        p1, p2 = r["metrics"]["probes"]["P1_force"], r["metrics"]["probes"]["P2_force"]
        lines.append(f"| {r['case']} | {_p1_cells(p1)} | {_f(p2['rmse_window'], '{:.3f}')} |")
    return lines


# The settings the wall points are tabled and drawn for, in this order, with their names.
CONVERGED_OF = (("default walls", "default (dummy particles, Adami et al. 2012)"),
                (MIRROR, "mirror ghosts (the earlier default)"),
                (RENORMALISED, "mirror ghosts, renormalised wall continuity, shifting R = 0"))


def _four(probes, key, fmt):
    return " / ".join(_f(probes[w][key], fmt) for w in WALL_POINTS)


def _front_at_T2(row) -> float | None:
    """A run's front x/H at T = 2, as the peer records its own (the largest particle
    centre: validation.front_records), None where the run does not hold it."""
    records = row["metrics"].get("front_records", {})
    found = next(iter(records.values()), None)
    return found["sim_at_end"] if found and found["T_end"] == 2.0 else None


def converged_table(rows) -> list[str]:
    """The dam break at the four wall points against De Courcy et al. (2024)'s incompressible
    δ-SPH, resolution by resolution: our settings (CONVERGED_OF) at the default Courant
    number, and TrixiParticles.jl's own records, scored by the same code."""
    by_case = {r["case"]: r for r in rows}
    peers = trixi_rows(_dam_break())
    lines = ["", "## Against converged simulations: the wall points", "",
             "The pressure at points on the right wall at y = 6, 30, 60 and 160 mm against De "
             "Courcy et al. (2024)'s incompressible δ-SPH there (TrixiParticles.jl's reference "
             "for this case): RMSE over T = 2.6–5.8, after the impact spike and before the "
             "second impact; first peak (T 2–3.5) and plateau (T 3.5–4.5) as for P1, the same "
             "running mean over ΔT = 0.1. Our points are Shepard averages of the water within "
             "2h of the wall point, unclipped; TrixiParticles.jl's records (`taichi_sph/"
             "reference/dam_break_peers/`: WCSPH and EDAC, Adami et al. 2012 dummy walls, "
             "Wendland C2 with h = 2Δx) read 8.4 mm faces with a support of 8Δx, negative "
             "pressures clipped, and are scored here by the same code. Front: x/H at T = 2 "
             "(the largest particle centre, as the peer records it).", "",
             "| H/Δx | setting | RMSE at 6 / 30 / 60 / 160 mm | plateau error | first peak "
             "error | front x/H at T = 2 | M p-steps/s | energy rise / E0 |",
             "|---|---|---|---|---|---|---|---|"]
    for n in (20, 40, 80, FINE, 400):
        for of, name in CONVERGED_OF:
            r = by_case.get(_dam_break_label(n, of))
            if r is None:
                continue
            if r["status"] != "completed":
                lines.append(f"| {n} | {name} | {r['message']} | – | – | – | – | – |")
                continue
            p = r["metrics"]["probes"]
            lines.append(f"| {n} | {name} | {_four(p, 'rmse_window', '{:.3f}')} | "
                         f"{_four(p, 'plateau_error', '{:+.0%}')} | "
                         f"{_four(p, 'first_peak_error', '{:+.0%}')} | "
                         f"{_f(_front_at_T2(r), '{:.2f}')} | "
                         f"{r['particle_steps_per_s'] / 1e6:.2f} | {_energy(r['metrics']['energy'])} |")
        for peer in (q for q in peers if q["n"] == n):
            p = peer["probes"]
            lines.append(f"| {n} | {peer['case'].split(',')[0]} (record) | "
                         f"{_four(p, 'rmse_window', '{:.3f}')} | "
                         f"{_four(p, 'plateau_error', '{:+.0%}')} | "
                         f"{_four(p, 'first_peak_error', '{:+.0%}')} | "
                         f"{peer['front_at_T2']:.2f} | – | – |")
    lines += acceptance_lines(by_case, peers)
    return lines


def acceptance_lines(by_case, peers) -> list[str]:
    """Point by point at H/Δx = 40 and 80: is the default at least as close to De Courcy as
    the peer's WCSPH record at the same H/Δx, by RMSE and by |plateau error|, and how does
    any excess compare with the converged references' own spread (reference_spread); and
    does its RMSE fall at every rung of 20 → 40 → 80 → 160 (issue 23's acceptance)."""
    lines = []
    spread = reference_spread(_dam_break())
    for n in (40, 80):
        ours = by_case.get(_dam_break_label(n))
        theirs = next((q for q in peers if q["n"] == n and "WCSPH" in q["case"]), None)
        if ours is None or ours["status"] != "completed" or theirs is None:
            continue
        for w in WALL_POINTS:
            a, b = ours["metrics"]["probes"][w], theirs["probes"][w]
            floor = spread[w]["De Courcy – WCSPH 400"]
            excess = a["rmse_window"] - b["rmse_window"]
            lines.append(
                f"| {n} | {w.removeprefix('wall_')} | {a['rmse_window']:.4f}, "
                f"{b['rmse_window']:.4f} | {'yes' if a['rmse_window'] <= b['rmse_window'] else 'NO'}"
                f" | {excess:+.4f} / {floor:.4f} = {excess / floor:+.2f}"
                f" | {a['plateau_error']:+.1%}, {b['plateau_error']:+.1%} | "
                f"{'yes' if abs(a['plateau_error']) <= abs(b['plateau_error']) else 'NO'} |")
    if lines:
        lines = ["", "Point by point, the default against TrixiParticles.jl's WCSPH record at "
                 "the same H/Δx (at least as close: ours ≤ theirs). The spread: the RMSE between "
                 "De Courcy and the peer's own H/Δx = 400 record at the point, how far apart the "
                 "two converged simulations the acceptance names are there (the table after "
                 "this one).", "",
                 "| H/Δx | point | RMSE: ours, theirs | at least as close | ours − theirs / "
                 "spread | plateau error: ours, theirs | at least as close |",
                 "|---|---|---|---|---|---|---|", *lines]
        lines += ["", "The converged simulations against each other (RMSE over T 2.6–5.8, the "
                  "peer's records after the same running mean):", "",
                  "| pair | 6 mm | 30 mm | 60 mm | 160 mm |", "|---|---|---|---|---|"]
        for pair in spread[WALL_POINTS[0]]:
            lines.append(f"| {pair} | " + " | ".join(f"{spread[w][pair]:.4f}"
                                                     for w in WALL_POINTS) + " |")
    ladder = [by_case.get(_dam_break_label(n)) for n in (20, 40, 80, FINE)]
    if all(r is not None and r["status"] == "completed" for r in ladder):
        falls = []
        for w in WALL_POINTS:
            values = [r["metrics"]["probes"][w]["rmse_window"] for r in ladder]
            falls.append(f"{w.removeprefix('wall_')}: " + " → ".join(f"{v:.3f}" for v in values)
                         + (" (falls at every rung)" if all(np.diff(values) < 0) else
                            " (does NOT fall at every rung)"))
        lines += ["", "The default's RMSE at H/Δx = 20 → 40 → 80 → 160: " + "; ".join(falls) + "."]
    return lines


def wall_convergence_figure(rows, path: Path) -> Path:
    """The RMSE at each wall point against H/Δx: our settings (CONVERGED_OF; bars: the
    spread over C = 0.24–0.26 where run) beside TrixiParticles.jl's WCSPH and EDAC records."""
    from taichi_sph.validation import plots
    by_case = {r["case"]: r for r in rows}
    peers = trixi_rows(_dam_break())
    panels = []
    for w in WALL_POINTS:
        ladders = {}
        for of, name in CONVERGED_OF:
            x, y, low, high = [], [], [], []
            for n in (20, 40, 80, FINE):
                r = by_case.get(_dam_break_label(n, of))
                if r is None or r["status"] != "completed":
                    continue
                values = [r["metrics"]["probes"][w]["rmse_window"]]
                for cfl in SPREAD_CFL:
                    other = by_case.get(_dam_break_label(n, of, cfl))
                    if other is not None and other["status"] == "completed":
                        values.append(other["metrics"]["probes"][w]["rmse_window"])
                x.append(n)
                y.append(values[0])
                low.append(min(values))
                high.append(max(values))
            if x:
                ladders[name] = plots.Ladder(x, y, low, high)
        for scheme in ("wcsph", "edac"):
            mine = [q for q in peers if scheme.upper() in q["case"]]
            ladders[f"TrixiParticles.jl {scheme.upper()} (records)"] = plots.Ladder(
                [q["n"] for q in mine], [q["probes"][w]["rmse_window"] for q in mine])
        panels.append((f"{w.removeprefix('wall_')}: RMSE against De Courcy et al. 2024",
                       "RMSE of P (T 2.6–5.8)", ladders, None))
    return plots.plot_error_ladders(
        path, panels, "Dam break: the wall points against a converged simulation of the same "
        "flow\n(bars: the spread over C = 0.24–0.26)")


def wall_points_figure(rows, path: Path, n: int = 80) -> Path | None:
    """The four wall points at H/Δx = n: the default walls and the mirror ghosts (where its
    run folder is here) beside De Courcy et al. (2024) and TrixiParticles.jl's WCSPH record
    at the same H/Δx, after the same running mean as the tables; None when the default's
    run folder is not here (a --table-only rewrite on a fresh checkout)."""
    from taichi_sph.validation.cases import normalised_probes
    from taichi_sph.validation.plots import plot_pressure_panels
    runs = {name: next((r for r in rows if r["case"] == _dam_break_label(n, of)), None)
            for of, name in CONVERGED_OF[:2]}
    runs = {name: r for name, r in runs.items()
            if r is not None and (ROOT / r["run_dir"] / "probes.csv").exists()}
    if CONVERGED_OF[0][1] not in runs:
        return None
    cfg = load_config(ROOT / "configs/dam_break.toml")
    read = {name: normalised_probes(cfg, ROOT / r["run_dir"]) for name, r in runs.items()}
    peer = f"dam_break_peers/trixiparticles_wcsph_Hdx{n}.csv"
    panels = []
    for point in WALL_POINTS:
        sims = {}
        for name, probes in read.items():
            T, P, ref = probes[point]
            sims[name] = (T, metrics.running_mean(T, P, cfg.validation.pressure_filter_T))
        T, P = record(peer, None, "P_" + point.removeprefix("wall_"))
        sims[f"TrixiParticles.jl WCSPH record, H/Δx = {n}"] = (
            T, metrics.running_mean(T, P, cfg.validation.pressure_filter_T))
        panels.append((f"dam break H/Δx = {n}: {point}", sims,
                       {ref.label: load_series(ref.reference)}))
    return plot_pressure_panels(path, panels)


def _ladder(rows_by_case, of: str, key: str, needs_T: float, per_second_in_T: float,
            resolutions) -> "plots.Ladder | None":
    """One setting's P1 ``key`` at each resolution it ran at (C = 0.25), with the spread over
    C = 0.24–0.26 where those runs are there; a run that went unstable counts, marked, where
    it reached ``needs_T`` (the end of the measure's window) before it did."""
    from taichi_sph.validation import plots
    x, y, low, high, partial = [], [], [], [], []
    for n in resolutions:
        row = rows_by_case.get(_dam_break_label(n, of)) or {}
        read = row.get("metrics", {})
        if row.get("status") == "unstable":
            reached_T = row["simulated_s"] * per_second_in_T
            read = (row.get("metrics_until_unstable") or {}) if reached_T >= needs_T else {}
        p1 = read.get("probes", {}).get("P1")
        if p1 is None or p1.get(key) is None or not np.isfinite(p1[key]):
            continue
        values = [p1[key]]
        for cfl in SPREAD_CFL:
            other = rows_by_case.get(_dam_break_label(n, of, cfl))
            if other is not None and other["status"] == "completed":
                values.append(other["metrics"]["probes"]["P1"][key])
        x.append(n)
        y.append(p1[key])
        low.append(min(values))
        high.append(max(values))
        partial.append(row["status"] != "completed")
    return plots.Ladder(x, y, low, high, partial) if x else None


# The convergence figure's panels: the P1 measures the issue names, then the RMSE.
# Each with the T its window ends at: a run that went unstable later still reads it.
CONVERGENCE_MEASURES = (("impact_time_error", "P1 impact (first P ≥ 0.1)",
                         "ΔT, simulation − experiment", metrics.PEAK_WINDOW_T[1]),
                        ("first_peak_error", "P1 first peak (T 2–3.5)", "relative error",
                         metrics.PEAK_WINDOW_T[1]),
                        ("plateau_error", "P1 plateau (T 3.5–4.5)", "relative error",
                         metrics.PLATEAU_T[1]),
                        ("rmse_window", "P1 RMSE (T 2–6.5)", "RMSE of P",
                         metrics.RMSE_INTERVAL_T[1]))


def convergence_figure(rows, path: Path) -> Path:
    """P1's errors against Buchner at every resolution: the default walls, the mirror ghosts
    and their renormalised wall continuity (bars: the spread over C = 0.24–0.26; hollow: a run that went unstable, read
    up to there), Marrone et al. 2011's own δ-SPH records, and the band that Buchner's record
    itself is known to. Drawn from results_water.json and the stored records alone."""
    from taichi_sph.validation import plots
    from taichi_sph.validation.cases import per_second_in_T
    by_case = {r["case"]: r for r in rows}
    resolutions = (20, 40, 80, FINE)
    T_per_s = per_second_in_T(load_config(ROOT / "configs/dam_break.toml"))
    bands = experiment_bands()
    marrone = {n: judged(MARRONE["P1"], "time", column, "P1", 0.1) for column, n in MARRONE_RUNS}
    panels = []
    for key, title, y_label, needs_T in CONVERGENCE_MEASURES:
        ladders = {}
        for of, name in CONVERGED_OF:
            ladder = _ladder(by_case, of, key, needs_T, T_per_s, resolutions)
            if ladder is not None:
                ladders[name] = ladder
        ladders["Marrone et al. 2011 δ-SPH (records)"] = plots.Ladder(
            list(marrone), [m[key] for m in marrone.values()])
        panels.append((title, y_label, ladders, bands[key]))
    return plots.plot_error_ladders(
        path, panels, "Dam break P1 against Buchner 2002: the errors at each resolution\n"
        "(bars: the spread over C = 0.24–0.26; hollow: a run that went unstable after the "
        "measure's window, read up to there)")


# The walls' cost side by side: the dam break at H/Δx = 80 to t = COST_T (the collapse and
# the impact), each wall in a process of its own, alternating, COST_PAIRS times; no frames.
COST_T = 0.8
COST_PAIRS = 3
COST_OF = (("default walls", []), (MIRROR, MIRROR_GHOSTS))


def cost_rows() -> list[dict]:
    """ms per step and particle-steps/s of each wall, run by run, alternating."""
    out = []
    for k in range(COST_PAIRS):
        for of, options in COST_OF:
            summary, _, _ = run_process(
                "configs/dam_break.toml",
                [f"numerics.dx={DAM_BREAK_H / 80!r}", f"run.end_time={COST_T}",
                 "run.output_interval=0.0", *options],
                OUT / f"wall_cost_{k}_{of.replace(' ', '_')}")
            out.append({"walls": of, "pair": k, "steps": summary["steps"],
                        "run_s": summary["wall_time_s"]["run"],
                        "ms_per_step": 1e3 * summary["wall_time_s"]["run"] / summary["steps"],
                        "particle_steps_per_s": summary["particle_steps_per_s"],
                        "date": time.strftime("%Y-%m-%d")})
            print(f"cost, {of}, pair {k}: {out[-1]['ms_per_step']:.2f} ms a step", flush=True)
    return out


def cost_lines(cost: list[dict]) -> list[str]:
    if not cost:
        return []
    day = cost[0]["date"]
    lines = ["", "## The walls' cost, side by side", "",
             f"The dam break at H/Δx = 80 (12 800 water particles) to t = {COST_T} s, each "
             f"wall in a process of its own, alternating, {COST_PAIRS} pairs, no frames, on {day} "
             "(`python benchmarks/water.py --cost`). Stepping loop only.", "",
             "| walls | ms a step, each run | mean | M p-steps/s, mean |", "|---|---|---|---|"]
    runs = {of: [c for c in cost if c["walls"] == of] for of, _ in COST_OF}
    means = {of: float(np.mean([c["ms_per_step"] for c in mine])) for of, mine in runs.items()}
    for of, mine in runs.items():
        each = ", ".join(f"{c['ms_per_step']:.2f}" for c in mine)
        lines.append(f"| {of} | {each} | {means[of]:.2f} | "
                     f"{np.mean([c['particle_steps_per_s'] for c in mine]) / 1e6:.2f} |")
    (default, default_runs), (mirror, mirror_runs) = runs.items()
    ratio = means[default] / means[mirror]
    ratios = [a["ms_per_step"] / b["ms_per_step"] for a, b in zip(default_runs, mirror_runs)]
    lines += ["", f"A step with the default walls costs {ratio:.3f} times one with mirror ghosts "
              f"(pair by pair: {', '.join(f'{r:.3f}' for r in ratios)})."]
    return lines


def write_table(rows, path: Path, command: str, day: str, cost: list[dict] | None = None):
    lines = ["# Benchmark results: water", "",
             f"Written by `{command}` on {day}, {platform.machine()}, "
             f"{len(__import__('os').sched_getaffinity(0))} cores, taichi 1.7.4 `ti.cpu`, f32. "
             "Wall time of the stepping loop; compile time (first step included) apart. "
             "Particle-steps/s count water particles only (walls are extra work). The soil's "
             "table is [RESULTS_soil.md](RESULTS_soil.md) (`python benchmarks/soil.py`), the "
             "coupling's [RESULTS_coupled.md](RESULTS_coupled.md) (`python "
             "benchmarks/coupled.py`).", "",
             "The dam break's convergence is judged against converged simulations of the "
             "same flow (the wall points, first below); its errors against Buchner's "
             "experiment are reported with the sensor's definition, not gated."]
    lines += converged_table(rows)
    lines += cost_lines(cost or [])
    lines += ["", "## Run time against error: water (P1 and P2 against Buchner 2002)", "",
             "Dam break (paper 3.1) against Buchner 2002: P1 read as a 90 mm face on the right "
             "wall from y = 0.160 down to 0.070 m (the paper's probe diameter below the "
             "experiment's centre: this project's convention, taichi_sph/reference/"
             "PROVENANCE.md); the point at y = 0.160 m is in the last columns. Simulated records smoothed by a "
             "running mean over ΔT = 0.1, raw first peak in brackets; the impact (first "
             "P ≥ 0.1) is read from the raw record, which a centred mean would move earlier "
             "by up to ΔT/2. Experiment: impact T = 2.48, first peak 0.687, plateau "
             "(T 3.5–4.5) 0.549. Energy rise: the largest rise of kinetic + potential + "
             "compressional energy above its initial value, then the largest rise from one "
             "5 ms sample to the next, both over E0.", "",
             "| case | water / walls | steps | compile s | run s | M p-steps/s | P1 impact ΔT | "
             "P1 first peak (raw) | peak error | P1 plateau | plateau error | P1 RMSE (T 2–6.5) | "
             "P2 RMSE | energy rise / E0: above E0, between samples | point 0.16 m: impact ΔT, RMSE |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        m, case = r["metrics"], r["case"]
        if r.get("status") == "unstable" and r["config"].endswith("dam_break.toml"):
            m = r.get("metrics_until_unstable") or {}
            if "probes" not in m:
                lines.append(f"| {case} | {r['water']} / {r['walls']} | {r['steps']} | "
                             f"{r['compile_s']:.1f} | {r['run_s']:.1f} | – | "
                             f"{r['message']} |" + " – |" * 8)
                continue
            case += f" ({r['message']}; read up to there)"  # what it read, where it stopped
        if "probes" not in m:
            continue
        p1 = m["probes"]["P1"]
        lines.append(
            f"| {case} | {r['water']} / {r['walls']} | {r['steps']} | {r['compile_s']:.1f} | "
            f"{r['run_s']:.1f} | {r['particle_steps_per_s'] / 1e6:.2f} | {_p1_cells(p1)} | "
            f"{_f(m['probes']['P2']['rmse_window'], '{:.3f}')} | "
            f"{_energy(m['energy'])} | {_point(m['probes'].get('P1_point'))} |")
    lines += other_days_line(rows, day)
    lines += spread_table(rows)
    lines += force_table(rows)
    lines += ["", "The same metrics on published simulations (stored in "
              "`taichi_sph/reference/dam_break_pressure/`, same running mean): Marrone et al. "
              "(2011)'s δ-SPH at its sensors, and De Courcy et al. (2024)'s point sensors at "
              "60 and 160 mm, against the P1 record:", "",
              "| record | P1 impact ΔT | P1 first peak | peak error | P1 plateau | plateau error | "
              "P1 RMSE (T 2–6.5) | P2 RMSE |", "|---|---|---|---|---|---|---|---|"]
    for r in peer_rows():
        p1 = r["probes"]["P1"]
        lines.append(
            f"| {r['case']} | {_f(p1['impact_time_error'], '{:+.2f}')} | "
            f"{_f(p1['sim']['first_peak'], '{:.2f}')} | {_f(p1['first_peak_error'], '{:+.0%}')} | "
            f"{_f(p1['sim']['plateau_mean'], '{:.3f}')} | {_f(p1['plateau_error'], '{:+.0%}')} | "
            f"{_f(p1['rmse_window'], '{:.3f}')} | "
            f"{_f(r['probes']['P2']['rmse_window'], '{:.3f}') if 'P2' in r['probes'] else '–'} |")
    lines += ["", "Martin & Moyce (1952) column, n² = 2: front Z = x/a against T = t·sqrt(2g/a).", "",
              "Raw, and in brackets with T + 0.175 for the experiment's gate opening.", "",
              "| case | water / walls | steps | compile s | run s | M p-steps/s | RMSE Z, table (T ≤ 3.3) | "
              "RMSE Z, Fig. 3 digitisation (T ≤ 8.6) | energy rise / E0: above E0, between "
              "samples |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        m = r["metrics"]
        if "front" not in m:
            continue
        lines.append(
            f"| {r['case']} | {r['water']} / {r['walls']} | {r['steps']} | {r['compile_s']:.1f} | "
            f"{r['run_s']:.1f} | {r['particle_steps_per_s'] / 1e6:.2f} | "
            f"{_front(m['front'][MM_TABLE])} | {_front(m['front'][MM_PYSPH])} | "
            f"{_energy(m['energy'])} |")
    hs = [r for r in rows if "hydrostatic" in r["metrics"]]
    if hs:
        lines += ["", "Hydrostatic tank (acceptance: no particle leaves, max speed < 1% sqrt(gH), "
                  "layer pressure within 3% of ρgh below the top three layers).", "",
                  "| case | water / walls | t·sqrt(g/H) | run s | M p-steps/s | particles left | "
                  "max speed / sqrt(gH) | layer pressure max error | mean error |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for r in hs:
            h = r["metrics"]["hydrostatic"]
            lines.append(
                f"| {r['case']} | {r['water']} / {r['walls']} | {h['t_sqrt_g_over_H']:.1f} | "
                f"{r['run_s']:.1f} | {r['particle_steps_per_s'] / 1e6:.2f} | {h['particles_left']} | "
                f"{h['max_speed_over_sqrt_gH']:.2%} | {h['layer_pressure_max_rel_error']:.2%} | "
                f"{h['layer_pressure_mean_rel_error']:.2%} |")
    lines += ["", "Peers on this machine (`../shared/PEERS.md`): DualSPHysics 5.4 CPU 2.52 M "
              "fluid particle-steps/s on 2 threads, PySPH δ-SPH 0.69 M, SPH_Taichi 0.62–2.8 M.", ""]
    old = path.read_text(encoding="utf-8") if path.exists() else ""
    notes = old[old.index(NOTES):] if NOTES in old else NOTES + "\n\n## Reading the numbers\n"
    lines.append(notes.rstrip("\n"))
    lines.append("")
    path.write_text("\n".join(lines), encoding="utf-8")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true",
                    help="H/Δx = 20 and 40, default walls only; written under benchmarks/out/")
    ap.add_argument("--table-only", action="store_true",
                    help="rewrite RESULTS_water.md from results_water.json without running")
    ap.add_argument("--only", metavar="TEXT",
                    help="run only the cases whose name contains TEXT, replacing or adding "
                         "their rows in results_water.json and keeping the others")
    ap.add_argument("--fine", action="store_true",
                    help="run the dam break at H/Δx = 160 (the default walls; with --mirror "
                         "the mirror ghosts and their renormalised wall continuity too), adding "
                         "their rows to results_water.json")
    ap.add_argument("--cost", action="store_true",
                    help="time a step of the default walls against the mirror ghosts' side by "
                         "side (H/Δx = 80, alternating) into results_water_cost.json, only that")
    ap.add_argument("--mirror", action="store_true",
                    help="rerun the mirror ghosts' rows too (about 50 min more on the reference "
                         "day); without it they are kept from results_water.json")
    args = ap.parse_args()
    where = OUT if args.quick else ROOT / "benchmarks"
    results = where / ("results_water_quick.json" if args.quick else "results_water.json")
    table = where / ("RESULTS_water_quick.md" if args.quick else "RESULTS_water.md")
    command = "python benchmarks/water.py" + (" --quick" if args.quick else "")
    where.mkdir(parents=True, exist_ok=True)
    cost_file = ROOT / "benchmarks" / "results_water_cost.json"
    if args.cost:
        cost_file.write_text(json.dumps(cost_rows(), indent=2))
    cost = json.loads(cost_file.read_text()) if cost_file.exists() and not args.quick else []
    if args.table_only or args.cost:
        rows = json.loads(results.read_text())
    elif args.only or args.fine:
        every = [*cases(args.quick), *fine_cases()]
        chosen = ([c for c in every if args.only in c[0]] if args.only
                  else list(fine_cases(args.mirror)))
        if not chosen:
            ap.error(f"--only {args.only!r}: no case's name contains it")
        rows = merge_rows(results, [run_one(*c) for c in chosen],
                          [c[0] for c in every])   # the benchmark's order kept
    else:
        fresh = [run_one(*c) for c in cases(args.quick, args.mirror)]
        order = [c[0] for c in (*cases(args.quick), *fine_cases())]
        # kept, not rerun: --fine's rows, and the mirror ghosts' without --mirror
        rows = merge_rows(results, fresh, order) if not args.quick else fresh
        if args.quick:
            results.write_text(json.dumps(rows, indent=2, default=float))
    day = time.strftime("%Y-%m-%d")
    if args.table_only or args.cost or args.only or args.fine:   # the full run's day stays
        day = _written_on(table) or day
    write_table(rows, table, command, day, cost)
    print(table.read_text())
    if not args.quick:
        print(f"figure: {convergence_figure(rows, ROOT / 'docs' / 'dam_break_convergence.png')}")
        print(f"figure: {wall_convergence_figure(rows, ROOT / 'docs' / 'dam_break_wall_convergence.png')}")
        figure = wall_points_figure(rows, ROOT / "docs" / "dam_break_wall_points.png")
        print(f"figure: {figure}" if figure else "figure: the H/Δx = 80 run folders are not here")


if __name__ == "__main__":
    main()
