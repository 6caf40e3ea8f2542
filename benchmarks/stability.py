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
import math
import os
import platform
import re
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from runs import OUT, folder_name, run_process  # noqa: E402
from taichi_sph.config import load_config  # noqa: E402
from taichi_sph.config.schema import RunConfig  # noqa: E402
from taichi_sph.driver import inflow_speed_limit  # noqa: E402
from taichi_sph.validation.cases import read_csv  # noqa: E402

TIMEOUT_S = 1800.0           # a run still going after this is a hang
# the largest rise of the energy above its start, over E0: the bound the solver stops at
ENERGY_BOUND = RunConfig.__dataclass_fields__["max_energy_rise"].default
DT_FACTORS = (1.0, 1.5, 2.0, 3.0, 4.0)
DEFAULT_COEFFICIENTS = {"cfl": 0.25, "force_cfl": 0.25, "viscous_cfl": 0.125}   # the schema's
JITTERS = (0.1, 0.2, 0.3)
COLUMN_ASPECTS = (0.5, 1.0, 2.0, 3.0)     # the walls group: H/L of the soil columns
COLUMN_DX = (0.005, 0.004, 0.0025)
COLUMN_T = 1.5        # s: the H/L = 3 column is at rest by 1.2 s
COLUMN_REST = 1e-4    # at rest: the kinetic energy at the end below this of its largest
MESSAGE = re.compile(r"unstable at step \d+, t = \S+ s: (water|soil) particle \d+ \((.+)\)")


@dataclass(frozen=True)
class Stress:
    """One row: ``name`` unique, ``group`` one of cfl, long, violent, jitter; ``quick``: in
    the default test run (short enough for CI)."""
    name: str
    group: str
    config: str
    overrides: tuple[str, ...]
    quick: bool = False
    factor: float = 1.0            # the cfl group's dt factor k


def dt_factor(k: float) -> list[str]:
    return [f"numerics.{name}={min(value * k, 1.0)!r}"
            for name, value in DEFAULT_COEFFICIENTS.items()]


# The cfl sweep's cases, each shortened to its violent part (the dam break's impact and
# run-up, the collapse's flow, the surge's first half, the jet's first contact).
SWEPT = {"dam_break": ("configs/dam_break.toml",
                       ("numerics.dx=0.03", "run.end_time=1.2", "run.output_interval=0.1")),
         "soil_collapse": ("configs/soil_collapse.toml",
                           ("numerics.dx=0.01", "run.end_time=0.5", "run.output_interval=0.1")),
         "erodible_dam_break": ("configs/erodible_dam_break.toml",
                                ("numerics.dx=0.02", "run.end_time=0.5",
                                 "run.output_interval=0.1",
                                 "validation.interfaces.times=[0.25, 0.5]")),
         "jet_vertical": ("configs/jet_vertical.toml",
                          ("numerics.dx=0.01", "run.end_time=0.1", "run.output_interval=0.02"))}
TANK_T = 4.52          # s: the hydrostatic tank's usual run, t·sqrt(g/H) = 20
LAYER_T = 1.0          # s: the saturated layer's
SOIL = ("numerics.dx=0.01", "run.end_time=0.5", "run.output_interval=0.1")
DAM = SWEPT["dam_break"][1]
JET = ("numerics.dx=0.01", "run.end_time=0.1", "run.output_interval=0.02")


def matrix() -> list[Stress]:
    rows = []
    for case, (config, base) in SWEPT.items():
        for k in DT_FACTORS:
            rows.append(Stress(f"{case} dt×{k:g}", "cfl", config, base + tuple(dt_factor(k)),
                               quick=(case == "dam_break" and k in (1.0, 4.0)), factor=k))
    rows += [
        Stress("hydrostatic_tank H/dx=20, 20× (t·sqrt(g/H) = 400)", "long",
               "configs/checks/hydrostatic_tank.toml",
               ("numerics.dx=0.025", f"run.end_time={20 * TANK_T!r}",
                f"run.output_interval={TANK_T!r}", "run.series_interval=0.1")),
        Stress("saturated_layer dx=1cm, 20× (20 s)", "long", "configs/checks/saturated_layer.toml",
               ("numerics.dx=0.01", f"run.end_time={20 * LAYER_T!r}", "run.output_interval=1.0",
                "run.series_interval=0.02")),
        Stress("hydrostatic_tank H/dx=10, 2× (quick)", "long",
               "configs/checks/hydrostatic_tank.toml",
               ("numerics.dx=0.05", f"run.end_time={2 * TANK_T!r}",
                f"run.output_interval={TANK_T / 2!r}", "run.series_interval=0.05"), quick=True),
    ]
    jet, dam, soil = "configs/jet_vertical.toml", "configs/dam_break.toml", \
        "configs/soil_collapse.toml"
    violent = [  # name, config, its base, what changes, quick
        ("jet_vertical 2× speed (20 m/s)", jet, JET, ("inflows.0.speed=20.0",), False),
        ("jet_vertical 5× speed (50 m/s)", jet, JET, ("inflows.0.speed=50.0",), False),
        ("jet_vertical 5× speed, first 20 ms (quick)", jet,
         ("numerics.dx=0.01", "run.end_time=0.02", "run.output_interval=0.01"),
         ("inflows.0.speed=50.0",), True),
        ("dam_break column 2× taller (1.2 m × 1.2 m)", dam, DAM,     # its run-up climbs
         ("bodies.0.max=[1.2, 1.2]", "domain.max=[3.32, 7.0]"), False),  # past y = 3.5 m
        ("dam_break column 2× taller, what spills removed (domain.outflow)", dam, DAM,
         ("bodies.0.max=[1.2, 1.2]", "domain.max=[3.32, 7.0]", "domain.outflow=true"), False),
        ("soil_collapse φ = 1°", soil, SOIL, ("materials.soil.friction_angle=1.0",), False),
        ("soil_collapse φ = 45°", soil, SOIL, ("materials.soil.friction_angle=45.0",), False),
        ("soil_collapse c = 0 (the paper's)", soil, SOIL, (), False),
        ("soil_collapse c = 20 kPa", soil, SOIL, ("materials.soil.cohesion=20000.0",), False),
        ("soil_collapse E × 100 (80 MPa)", soil, SOIL, ("materials.soil.youngs_modulus=8.0e7",),
         False),
        ("soil_collapse E / 100 (8 kPa)", soil, SOIL, ("materials.soil.youngs_modulus=8.0e3",),
         False),
        ("soil_collapse E / 100, first 0.2 s (quick)", soil,
         ("numerics.dx=0.01", "run.end_time=0.2", "run.output_interval=0.1"),
         ("materials.soil.youngs_modulus=8.0e3",), True)]
    rows += [Stress(name, "violent", config, base + change, quick=quick)
             for name, config, base, change, quick in violent]
    jittered = {"hydrostatic_tank H/dx=20": ("configs/checks/hydrostatic_tank.toml",
                                             ("numerics.dx=0.025", "run.output_interval=1.13")),
                "dam_break H/dx=20": ("configs/dam_break.toml", DAM),
                "soil_collapse dx=1cm": ("configs/soil_collapse.toml", SOIL)}
    for case, (config, base) in jittered.items():
        for j in JITTERS:
            rows.append(Stress(f"{case}, jitter {j:.0%} Δx", "jitter", config,
                               base + (f"numerics.initial_jitter={j}",),
                               quick=(case.startswith("hydrostatic") and j == 0.3)))
    for aspect in COLUMN_ASPECTS:
        width = 0.2 if aspect == 0.5 else 0.1       # 0.5: the paper's 0.2 m × 0.1 m
        for dx in COLUMN_DX:
            rows.append(Stress(
                f"soil column H/L = {aspect:g} against the back wall, Δx = {1000 * dx:g} mm",
                "walls", soil, (f"numerics.dx={dx}", f"bodies.0.max=[{width}, {aspect * width:g}]",
                                "tank.max=[1.5, 0.35]", "domain.max=[1.52, 0.4]",
                                f"run.end_time={COLUMN_T}", "run.output_interval=0.25")))
    return rows


def past_walls(cfg, run_dir: Path) -> float:
    """How far the deepest particle of the last frame lies past a wall's face, in Δx (0:
    none): behind the tank's floor and walls or inside a [[walls]] box."""
    from taichi_sph.scene.build import wall_boxes
    frames = sorted((run_dir / "frames").glob("frame_*.npz"))
    with np.load(frames[-1]) as f:
        x = f["x"]
    deepest = 0.0
    for _, lo, hi in wall_boxes(cfg):
        inside = np.all((x > np.asarray(lo)) & (x < np.asarray(hi)), axis=1)
        if inside.any():
            depth = np.minimum(x[inside] - np.asarray(lo), np.asarray(hi) - x[inside]).min(axis=1)
            deepest = max(deepest, float(depth.max()))
    return deepest / cfg.numerics.dx


def drift(cfg, run_dir: Path) -> list[dict]:
    """Per frame of a still scene: each phase's largest and mean displacement from its start
    over Δx, and for still water the layers' pressure error (validation.hydrostatic)."""
    from taichi_sph.validation.cases import layer_pressure_errors, phase_codes, soil_top
    from taichi_sph.validation.interfaces import SOIL as SOIL_CODE, WATER
    dx, g = cfg.numerics.dx, math.hypot(*cfg.numerics.gravity)
    frames = sorted((run_dir / "frames").glob("frame_*.npz"))
    rows, start = [], None
    for path in frames:
        with np.load(path) as f:
            phase = phase_codes(f)
            x, p = f["x"], f["p"] if "p" in f.files else None
            t = float(f["time"])
        if start is None:
            start = x.copy()
        d = np.linalg.norm(x - start, axis=1) / dx
        row = {"time_s": t}
        for name, code in (("water", WATER), ("soil", SOIL_CODE)):
            sel = phase == code
            if sel.any():
                row[f"{name}_max_displacement_dx"] = float(d[sel].max())
                row[f"{name}_mean_displacement_dx"] = float(d[sel].mean())
        hc = cfg.validation.hydrostatic
        if hc is not None and p is not None:
            water = phase == WATER
            bottom = soil_top(cfg) if soil_top(cfg) is not None else cfg.tank.min[1]
            row.update(layer_pressure_errors(x[water], p[water], bottom, hc.depth, dx,
                                             hc.skip_top_layers, cfg.materials.water.density, g))
        rows.append(row)
    return rows


def judge(stress: Stress, run_dir: Path, summary: dict | None, hang: bool = False) -> dict:
    """What the row did and whether that is acceptable (module docstring)."""
    out = {"name": stress.name, "group": stress.group, "config": stress.config,
           "overrides": list(stress.overrides), "factor": stress.factor, "quick": stress.quick}
    if hang or summary is None:
        return {**out, "status": "hang" if hang else "crashed", "ok": False,
                "why": f"killed after {TIMEOUT_S:g} s" if hang else "no summary.json"}
    cfg = load_config(ROOT / stress.config, list(stress.overrides))
    series = read_csv(run_dir / "series.csv")
    speeds = series["max_speed_m_s"]
    out.update({"status": summary["status"], "steps": summary["steps"],
                "simulated_s": summary["simulated_time_s"], "end_time_s": cfg.run.end_time,
                "run_s": summary["wall_time_s"]["run"], "message": summary.get("message", ""),
                "mean_dt_s": summary.get("mean_dt_s"),
                "max_speed_m_s": float(np.nanmax(speeds)) if speeds.size else None,
                "finite_series": bool(all(np.all(np.isfinite(v)) for v in series.values()))})
    if summary["status"] == "completed":
        energy = summary["metrics"].get("energy", {})
        rise = energy.get("largest_rise_over_initial")
        bound = inflow_speed_limit(cfg)
        out["energy_rise_over_initial"] = rise
        if stress.group == "walls":
            kinetic = series["kinetic_J"]
            out["rest_kinetic_over_peak"] = float(kinetic[-1] / max(kinetic.max(), 1e-30))
            out["past_wall_dx"] = past_walls(cfg, run_dir)
            ok = (out["finite_series"] and out["rest_kinetic_over_peak"] < COLUMN_REST
                  and out["past_wall_dx"] == 0.0)
            why = (f"kinetic energy at the end {out['rest_kinetic_over_peak']:.1e} of its "
                   f"largest ({'<' if out['rest_kinetic_over_peak'] < COLUMN_REST else '≥'} "
                   f"{COLUMN_REST:g}), deepest grain past a wall "
                   f"{out['past_wall_dx']:.2f} Δx")
            return {**out, "ok": ok, "why": why}
        if bound is not None:
            ok = out["finite_series"] and out["max_speed_m_s"] <= bound
            why = (f"fastest particle {out['max_speed_m_s']:.3g} m/s "
                   f"{'≤' if ok else '>'} {bound:.3g} m/s (inflow bound)")
        else:
            ok = out["finite_series"] and rise is not None and rise <= ENERGY_BOUND
            why = (f"energy rise {rise:.2e} E0 {'≤' if ok else '>'} {ENERGY_BOUND} E0"
                   if rise is not None else "no energy record")
        if stress.group == "long":
            out["drift"] = drift(cfg, run_dir)
            pick = np.unique(np.linspace(0, len(series["time_s"]) - 1, 200).astype(int))
            e = series["total_J"]
            out["energy"] = {"time_s": series["time_s"][pick].tolist(),
                             "change_over_initial": ((e[pick] - e[0]) / abs(e[0])).tolist(),
                             "max_speed_m_s": speeds[pick].tolist()}
        return {**out, "ok": ok, "why": why}
    if summary["status"] == "unstable":
        inst = summary.get("instability", {})
        kept = sorted((run_dir / "frames").glob("frame_*_unstable.npz"))
        frame_t = float(np.load(kept[-1])["time"]) if kept else None
        named = bool(MESSAGE.search(out["message"])) and {"step", "time_s", "particle",
                                                          "reason"} <= set(inst)
        at_failure = frame_t is not None and "time_s" in inst and \
            abs(frame_t - inst["time_s"]) <= 1e-9 * max(1.0, inst["time_s"])
        out.update({"instability": inst, "last_frame_time_s": frame_t})
        ok = named and at_failure and out["finite_series"] and stress.group != "walls"
        why = ("stopped with the message, last frame kept" if ok else
               f"message named: {named}, last frame at the failure: {at_failure}, "
               f"series finite: {out['finite_series']}")
        return {**out, "ok": ok, "why": why}
    return {**out, "ok": False, "why": f"status {summary['status']}"}


def run_stress(stress: Stress, where: Path, timeout: float = TIMEOUT_S) -> dict:
    out = where / folder_name(stress.name)
    wall = None
    try:
        summary, wall, _ = run_process(stress.config, list(stress.overrides), out, timeout)
        row = judge(stress, out, summary)
    except subprocess.TimeoutExpired:
        row = judge(stress, out, None, hang=True)
    except RuntimeError as err:                  # no summary: a crash or a refused config
        row = judge(stress, out, None)
        row["message"] = str(err)[-400:]
    row["process_s"], row["run_dir"] = wall, str(out)
    print(f"{stress.name}: {row['status']} at t = {row.get('simulated_s', 0):.4g} s "
          f"({row.get('steps', 0)} steps), {'ok' if row['ok'] else 'NOT OK'}: {row['why']}",
          flush=True)
    return row


def run_sweep(stresses: list[Stress], where: Path) -> list[dict]:
    """The cfl group case by case, upward in k, stopping at a case's first failure (the
    rows above it are not run)."""
    rows, failed = [], set()
    for s in stresses:
        case = s.name.split(" dt×")[0]
        if s.group == "cfl" and case in failed:
            continue
        row = run_stress(s, where)
        rows.append(row)
        if s.group == "cfl" and (row["status"] != "completed" or not row["ok"]):
            failed.add(case)
    return rows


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
GROUP_DAYS = ("The walls group ran on 2026-12-20 and the cfl, violent and jitter groups on "
              "2026-12-23, with the defaults of 2026-12-20 (the cfl, violent and jitter rows "
              "beside benchmarks/soil.py and the test suite on the same two cores: their run s "
              "are high). The long "
              "group ran on 2026-12-16/17 with the defaults of then: the water's mirror ghosts "
              "(now numerics.water_wall = \"mirror_ghosts\"), the soil without its wall "
              "repulsion and density diffusion; it has not been rerun since. "
              "With the defaults of 2026-12-20, two rows that completed with those of "
              "2026-12-16/17 now stop (cleanly, so they pass): the 2× taller dam break, whose "
              "run-up climbs past the tank's top (1.8 m) at the right wall, so that spray "
              "falls outside the tank, where a dummy wall holds nothing, and leaks through the "
              "floor's outer end (the jets' first mode, benchmarks/WALL_STUDY.md); and the soil "
              "collapse jittered by 20% and 30% of Δx, which the soil's wall repulsion throws "
              "at step 39 and 44: its range r0 = Δx is the lattice's own distance to the first "
              "ghost, so a grain jittered nearer the floor is pushed hard (with "
              "numerics.soil_wall_repulsion = 0 the 20% row completes).")
WALLS_NOTE = (
    "Two mechanisms, measured on 2026-12-20 (the column of aspect 3 at Δx = 4 mm). Without "
    "the repulsive wall force a grain passes the back wall's first ghost layer at "
    "t = 0.56 s. With it (D = 0.03, 0.1 "
    "c_s0²) no grain crosses, but the run stops at t = 0.80–0.82 s: grains at the top of "
    "what stays by the wall, stress-free under the tension cut, have had their density "
    "driven by the continuity to 0.1–0.3 ρ_0 (at Δx = 2.5 mm below zero), and a neighbour "
    "that takes stress again is thrown by its m_j σ/ρ² terms (D = 0.3 lets this column "
    "through, with 0.13 ρ_0 left at its end). In the paper's collapse the "
    "same continuity spreads the density over 0.52–1.09 ρ_0 at Δx = 5 mm. A "
    "Molteni–Colagrossi density diffusion among the soil (numerics.soil_density_diffusion, "
    "δ = 0.1 with c_s0, the default since then) keeps it within 0.77–1.00 ρ_0 in the paper's "
    "case, and both columns of aspect 3 then reach rest.")


def sweep_margins(cfl_rows: list[dict]):
    """(case, largest stable k, first failing k or None) per swept case."""
    cases = dict.fromkeys(r["name"].split(" dt×")[0] for r in cfl_rows)
    for case in cases:
        mine = [r for r in cfl_rows if r["name"].split(" dt×")[0] == case]
        stable = [r["factor"] for r in mine if r["status"] == "completed" and r["ok"]]
        bad = [r["factor"] for r in mine if not (r["status"] == "completed" and r["ok"])]
        yield case, max(stable) if stable else None, min(bad) if bad else None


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


def still_water_bound(config: str, overrides) -> float:
    """Issue 2's still-water bound for a row's scene: 1% of sqrt(g H), H the depth its
    [validation.hydrostatic] names."""
    from taichi_sph.config import load_config
    cfg = load_config(ROOT / config, list(overrides))
    return 0.01 * math.sqrt(9.81 * cfg.validation.hydrostatic.depth)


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
