"""Three dimensions from the same solver (issue 29), measured: the 3D checks at their
acceptance resolutions, the 3D slab of the dam break beside the 2D run at the same H/Δx and
h/Δx, and the 3D water's speed at 50k, 200k and 1M particles, with the neighbours a particle
has and the memory a particle takes.

    python benchmarks/three_d.py                 # every part (about 4 h here)
    python benchmarks/three_d.py --only speed    # one part: checks, slab, fine_front,
                                                 # granular, granular_fine, spheric,
                                                 # spheric_speed, grid, step, hour,
                                                 # second_by_base or speed
    python benchmarks/three_d.py --only grid --base a5f749c   # side by side with a commit
    python benchmarks/three_d.py --only step     # the same beside STEP_BASE
    python benchmarks/three_d.py --only second_by_base   # the hour's run by HOUR_BASE
    python benchmarks/three_d.py --table-only    # the table from results_3d.json

Writes benchmarks/RESULTS_3d.md and results_3d.json; the runs go to benchmarks/out/3d_*/.
"""
from __future__ import annotations

import json
import math
import platform
import sys
from datetime import date
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from taichi_sph.bench.harness import (OUT, arguments, commit, markdown_table,  # noqa: E402
                                      run_process, run_row, worktree)
from taichi_sph.validation.metrics import pressure_metrics  # noqa: E402
from taichi_sph.validation.run_data import read_csv  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results_3d.json"
TABLE = ROOT / "benchmarks" / "RESULTS_3d.md"
PARTS = ("checks", "slab", "fine_front", "granular", "granular_fine", "spheric",
         "spheric_speed", "grid", "step", "hour", "second_by_base", "speed")

# the checks as the issue states them, each at H/Δx = 20
CHECKS = [("still tank 3D H/dx=20", "configs/3d/still_tank_3d.toml", []),
          ("geostatic layer 3D H/dx=20", "configs/3d/geostatic_layer_3d.toml", []),
          # the still tank round a cylinder wall 4Δx across, to t·sqrt(g/H) = 5
          ("still tank 3D round a pier H/dx=20", "configs/3d/still_tank_3d.toml",
           ["run.end_time=1.13", "run.output_interval=0.565",
            'walls=[{name = "pier", shape = "cylinder", min = [0.2, 0.075, 0.0], '
            'max = [0.3, 0.175, 0.6]}]'])]
# the dam break at H/Δx = 20 in 2D and as the 3D slab, both with the 3D defaults: h = 1.3 Δx
# and the walls' normal artificial viscosity
SLAB_DX = 0.03
SLAB = [("dam break 2D H/dx=20 h=1.3dx", "configs/dam_break.toml",
         [f"numerics.dx={SLAB_DX}", "numerics.h_over_dx=1.3",
          "numerics.wall_artificial_viscosity=true"]),
        ("dam break slab 3D H/dx=20", "configs/3d/dam_break_slab_3d.toml",
         [f"numerics.dx={SLAB_DX}"])]
SLAB_PROBES = ("wall_6mm", "wall_30mm", "wall_60mm", "wall_160mm", "P1", "P2")
FRONT_T = (0.3, 2.4)       # T: the front on the floor, after the first spacings, before the wall
# the front at H/Δx = 40 (Δx = 0.015 m), 2D beside the slab, to T = 2.4 (t = 0.6 s)
FINE_DX = 0.015
FINE_FRONT = [(label.replace("H/dx=20", "H/dx=40"), config,
               [o.replace(f"numerics.dx={SLAB_DX}", f"numerics.dx={FINE_DX}") for o in overrides]
               + ["run.end_time=0.6"]) for label, config, overrides in SLAB]
# the axisymmetric collapse at three aspect ratios a = h0/r0, r0/Δx = 10, against Lube et al.
GRANULAR = [(f"granular collapse a={a}", "configs/3d/granular_collapse_3d.toml",
             [f"bodies.0.max=[0.1, 0.1, {0.1 * a}]", "run.end_time=1.0"])
            for a in (0.5, 1.0, 2.0)]
# a = 1 again at r0/Δx = 14, against the r0/Δx = 10 row: how far the run-out has converged
GRANULAR_FINE = [("granular collapse a=1.0 r0/dx=14", "configs/3d/granular_collapse_3d.toml",
                  ["numerics.dx=0.00714", "run.end_time=1.0"])]
# SPHERIC Test 2 at two resolutions to t = 6 s against the measured water heights H1-H4
SPHERIC_DX = (0.04, 0.03)
SPHERIC_T = 6.0
SPHERIC = [(f"SPHERIC Test 2 dx={dx}", "configs/3d/dam_break_obstacle_3d.toml",
            [f"numerics.dx={dx}", f"run.end_time={SPHERIC_T}", "run.output_interval=0.02"])
           for dx in SPHERIC_DX]
# SPHERIC Test 2 at 200k water particles (Δx = 0.015 m): the step's cost on the case itself
SPHERIC_SPEED = [("SPHERIC Test 2 200k", "configs/3d/dam_break_obstacle_3d.toml",
                  ["numerics.dx=0.015", "run.end_time=0.015", "run.output_interval=1.0",
                   "run.series_interval=0.0"])]
# the same stretch side by side with an earlier commit (--base; by default a5f749c, the 3D
# grid's cells of 2h before they became cells of h), alternating, GRID_PAIRS runs of each
GRID_BASE = "a5f749c"
GRID_PAIRS = 2
# the step part: the same beside 8b69428, before the parallel scan of large grids, the skipped
# ghost loops of water far from the walls and the frames' faster deflate
STEP_BASE = "8b69428"
STEP_PAIRS = 4
SIDE_BY_SIDE = {"grid": "the 3D neighbour grid", "step": "the 3D step"}
# the same to 1 s of flow, as a user would run it: the config's frames, series and probes
HOUR = [("SPHERIC Test 2 200k to 1 s", "configs/3d/dam_break_obstacle_3d.toml",
         ["numerics.dx=0.015", "run.end_time=1.0"])]
HOUR_BOUND_S = 3600.0          # the issue's: 1 s of this flow within an hour here
# the same run by the commit that first measured it end to end (61.7 min on its day), taken on
# this part's day: how much of a change in the hour is the code's and how much the machine's
HOUR_BASE = "2b60589"
# the steps 1 s of this flow takes against its starting dt's count (the 40 mm run over 1.5 s:
# 4122 steps against run.json's 3791), as |v| grows into the CFL limit (E33)
SPHERIC_STEP_GROWTH = 4122 / 3791
# the 3D water's speed: the slab's column made 0.6 m deep in a tank as deep, N = 0.432/Δx³
SPEED_N = (50_000, 200_000, 1_000_000)
SPEED_STEPS = 60


def speed_rows() -> list[tuple[str, str, list[str]]]:
    rows = []
    for n in SPEED_N:
        dx = round((1.2 * 0.6 * 0.6 / n) ** (1.0 / 3.0), 5)
        rows.append((f"3D water {n // 1000}k", "configs/3d/dam_break_slab_3d.toml",
                     [f"numerics.dx={dx}", "tank.max=[3.22, 0.6, 1.8]",
                      "bodies.0.max=[1.2, 0.6, 0.6]", "domain.max=[3.32, 0.7, 3.5]",
                      "probes=[]", "validation.probes=[]", "validation.front_records=[]",
                      "run.output_interval=0", f"run.max_steps={SPEED_STEPS}"]))
    return rows


def neighbours_per_particle(config: str, overrides: list[str], sample: int = 4000) -> float:
    """The mean count of water neighbours within 2h of a water particle at the start (a
    sample of the scene's particles, counted against all of them by a cell list in numpy)."""
    from taichi_sph.config import load_config
    from taichi_sph.scene import build_scene
    scene = build_scene(load_config(ROOT / config, overrides))
    x, r = scene.water.x, 2.0 * scene.h
    cell = np.floor((x - x.min(axis=0)) / r).astype(np.int64)
    keys: dict[tuple, list[int]] = {}
    for i, c in enumerate(map(tuple, cell)):
        keys.setdefault(c, []).append(i)
    rng = np.random.default_rng(0)
    picks = rng.choice(x.shape[0], size=min(sample, x.shape[0]), replace=False)
    counts = []
    for i in picks:
        near = [j for d in np.ndindex(3, 3, 3)
                for j in keys.get(tuple(cell[i] + np.array(d) - 1), ())]
        d2 = np.sum((x[near] - x[i]) ** 2, axis=1)
        counts.append(int(np.count_nonzero(d2 < r * r)) - 1)
    return float(np.mean(counts))


def side_by_side(base: str, pairs: int = GRID_PAIRS, part: str = "grid") -> dict:
    """SPHERIC_SPEED's stretch run by ``base``'s checkout (a git worktree under
    benchmarks/out/3d_<part>/) and by this tree, alternating, ``pairs`` runs of each: the
    particle-steps per second of each run, their medians and the ratio new / base."""
    _, config, overrides = SPHERIC_SPEED[0]
    under = OUT / f"3d_{part}"
    trees = {"base": worktree(base, under), "new": ROOT}
    runs: dict[str, list[float]] = {"base": [], "new": []}
    for k in range(pairs):
        for tag, tree in trees.items():
            s, _, _ = run_process(tree / config, overrides, under / f"{tag}{k}", tree=tree)
            runs[tag].append(s["particle_steps_per_s"])
            print(f"{part} {tag} {k}: {s['particle_steps_per_s'] / 1e6:.3f} M p-steps/s",
                  flush=True)
    med = {tag: float(np.median(v)) for tag, v in runs.items()}
    return {"base": commit(base), "water": s["counts"]["water"], "steps": s["steps"],
            "particle_steps_per_s": runs, "median": med, "ratio": med["new"] / med["base"]}


def add_memory(row: dict) -> None:
    """The run's peak host memory (its summary.json's, of the process) and that over its
    particles, water and ghosts, into its row."""
    summary = json.loads((ROOT / row["run_dir"] / "summary.json").read_text())
    row["peak_memory_MiB"] = summary["peak_memory_MiB"]
    row["memory_per_particle_B"] = (summary["peak_memory_MiB"] * 2**20
                                    / (row["counts"]["water"] + row["counts"]["walls"]))


def slice_fronts(run_dir: Path, dx: float) -> tuple[np.ndarray, np.ndarray]:
    """(t, front) from a run's frames: the largest x plus Δx/2, and in 3D its mean over the
    slab's slices of one spacing in y, each slice's own largest x: the like of the 2D front.
    (The largest x over all the slab's slices is the largest of ten such fronts, which runs
    ahead of any one of them.)"""
    times, fronts = [], []
    for path in sorted((run_dir / "frames").glob("frame_*.npz")):
        frame = np.load(path)
        x = frame["x"]
        if x.shape[1] == 3:
            sl = np.floor(x[:, 1] / dx).astype(int)
            front = float(np.mean([x[sl == k, 0].max() for k in np.unique(sl)]))
        else:
            front = float(x[:, 0].max())
        times.append(float(frame["time"]))
        fronts.append(front + 0.5 * dx)
    return np.array(times), np.array(fronts)


def slab_comparison(rows: dict, plan=SLAB, dx: float = SLAB_DX, probes: bool = True) -> dict:
    """The 3D slab against the 2D run: the front's largest relative difference over FRONT_T
    (the slices' mean front at the frames, and the largest x of all, series.csv's), and each
    wall point's plateau (T 3.5–4.5, validation.metrics) and first peak (``probes``)."""
    two, three = rows[plan[0][0]], rows[plan[1][0]]
    height, g = 0.6, 9.81
    out = {"front": {}, "probes": {}}
    s2, s3 = (read_csv(ROOT / r["run_dir"] / "series.csv") for r in (two, three))
    t = np.linspace(FRONT_T[0], FRONT_T[1], 200) / math.sqrt(g / height)
    f2 = np.interp(t, s2["time_s"], s2["front_x_m"])
    f3 = np.interp(t, s3["time_s"], s3["front_x_m"])
    (t2, c2), (_, c3) = (slice_fronts(ROOT / r["run_dir"], dx) for r in (two, three))
    on = (t2 * math.sqrt(g / height) >= FRONT_T[0]) & (t2 * math.sqrt(g / height) <= FRONT_T[1])
    out["front"] = {"max_rel_diff": float(np.max(np.abs(f3 - f2) / f2)),
                    "mean_rel_diff": float(np.mean(np.abs(f3 - f2) / f2)),
                    "slices_max_rel_diff": float(np.max(np.abs(c3[on] - c2[on]) / c2[on])),
                    "slices_mean_rel_diff": float(np.mean(np.abs(c3[on] - c2[on]) / c2[on])),
                    "frames_compared": int(np.count_nonzero(on))}
    if not probes:
        return out
    p2, p3 = (read_csv(ROOT / r["run_dir"] / "probes.csv") for r in (two, three))
    scale = 1000.0 * g * height
    for name in SLAB_PROBES:
        col = f"{name}_p_Pa"
        m2 = pressure_metrics(p2["time_s"] * math.sqrt(g / height), p2[col] / scale)
        m3 = pressure_metrics(p3["time_s"] * math.sqrt(g / height), p3[col] / scale)
        out["probes"][name] = {
            "plateau_2d": m2["plateau_mean"], "plateau_3d": m3["plateau_mean"],
            "plateau_rel_diff": (m3["plateau_mean"] - m2["plateau_mean"]) / m2["plateau_mean"],
            "peak_2d": m2["first_peak"], "peak_3d": m3["first_peak"],
            "impact_2d": m2["impact_time"], "impact_3d": m3["impact_time"]}
    return out


def spheric_comparison(rows: dict) -> dict:
    """SPHERIC Test 2's gauges at the two resolutions over the window both runs reached (the
    shorter run's last frame): each one's RMSE against the record, the RMS difference between
    the two (how far the coarser has converged), and the times the front and the bore that
    returns from the left wall first reach 2 cm and, after the height has fallen below its
    first plateau, rise again by 5 cm (run and record)."""
    from taichi_sph.config import load_config
    from taichi_sph.validation.heights import gauge_heights
    from taichi_sph.validation.reference import load_series
    series = {}
    for label, r in rows.items():
        cfg = load_config(ROOT / r["config"], r["overrides"])
        series[label] = gauge_heights(cfg, ROOT / r["run_dir"])
    window = min(float(t[-1]) for t, _ in series.values())
    wh = cfg.validation.water_heights
    coarse, fine = list(rows)[:2]
    out = {"window_s": window, "gauges": {}}
    for k, g in enumerate(wh.gauges):
        ref_t, ref_h = load_series(wh.reference, "time_s", g.column)
        on = ref_t <= window
        ref_t, ref_h = ref_t[on], ref_h[on]
        at = {label: np.interp(ref_t, t, h[:, k]) for label, (t, h) in series.items()}
        rmse = {label: float(np.sqrt(np.mean((h - ref_h) ** 2))) for label, h in at.items()}
        out["gauges"][g.name] = {
            "rmse_m": rmse, "between_m": float(np.sqrt(np.mean((at[coarse] - at[fine]) ** 2))),
            "arrival_s": {label: _first_rise(ref_t, h, 0.02) for label, h in at.items()},
            "reference_arrival_s": _first_rise(ref_t, ref_h, 0.02),
            "bore_s": {label: _bore(ref_t, h) for label, h in at.items()},
            "reference_bore_s": _bore(ref_t, ref_h)}
    return out


def _first_rise(t: np.ndarray, h: np.ndarray, level: float) -> float:
    hit = np.flatnonzero(h >= level)
    return float(t[hit[0]]) if hit.size else math.nan


def _bore(t: np.ndarray, h: np.ndarray, rise: float = 0.05) -> float:
    """When the height, past its first arrival and after 1.5 s, first stands ``rise`` above
    the lowest it has fallen to since 1.5 s: the bore that returns from the left wall."""
    after = t >= 1.5
    t, h = t[after], h[after]
    low = np.minimum.accumulate(h)
    hit = np.flatnonzero(h - low >= rise)
    return float(t[hit[0]]) if hit.size else math.nan


def measure(parts: list[str], base: str = GRID_BASE) -> dict:
    stored = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
    plan = {"checks": CHECKS, "slab": SLAB, "fine_front": FINE_FRONT, "granular": GRANULAR,
            "granular_fine": GRANULAR_FINE, "spheric": SPHERIC, "spheric_speed": SPHERIC_SPEED,
            "hour": HOUR, "speed": speed_rows()}
    for part in parts:
        if part in SIDE_BY_SIDE:
            stored[part] = {"commit": commit(), "comparison": side_by_side(
                *((base, GRID_PAIRS) if part == "grid" else (STEP_BASE, STEP_PAIRS)),
                part=part)}
            continue
        if part == "second_by_base":
            (label, config, overrides), = HOUR
            tree = worktree(HOUR_BASE, OUT / "3d_second_by_base")
            _, row = run_row(f"3d {label} by {commit(HOUR_BASE)}", config, overrides, tree=tree)
            stored[part] = {"commit": commit(HOUR_BASE), "rows": {label: row},
                            "date": date.today().isoformat()}
            continue
        rows = {}
        for label, config, overrides in plan[part]:
            extra = ["run.output_interval=0.0"] if part == "speed" else []
            _, row = run_row(f"3d {label}", config, overrides + extra)
            rows[label] = row
        if part == "spheric_speed":            # the starting dt, for the table (run.json's)
            for row in rows.values():
                run = json.loads((ROOT / row["run_dir"] / "run.json").read_text())
                row["starting_dt_s"] = run["time_step_limits"]["chosen"]
        if part == "speed":
            for (label, config, overrides) in plan[part]:
                row = rows[label]
                row["neighbours"] = neighbours_per_particle(config, overrides)
                add_memory(row)
        stored[part] = {"commit": commit(), "rows": rows, "date": date.today().isoformat()}
        if part == "slab":
            stored[part]["comparison"] = slab_comparison(rows)
        if part == "spheric":
            stored[part]["comparison"] = spheric_comparison(rows)
        if part == "fine_front":
            stored[part]["comparison"] = slab_comparison(rows, FINE_FRONT, FINE_DX, False)
    stored["machine"] = f"{platform.machine()}, {platform.processor() or 'cpu'}"
    RESULTS.write_text(json.dumps(stored, indent=2, default=float))
    return stored


def _pc(v) -> str:
    return f"{100 * v:.2f}%" if v is not None and math.isfinite(v) else "n/a"


def write_table(stored: dict) -> None:
    lines = ["# Three dimensions: checks, the slab against 2D, speed", "",
             "Made by `python benchmarks/three_d.py` (issue 29); the runs are under "
             "`benchmarks/out/3d_*/`. Every timing is on this 2-core CPU; the speed table's "
             "runs had the machine to themselves, the other parts' run times are indicative "
             "(other work shared the machine while they ran).", ""]
    if "checks" in stored:
        rows = stored["checks"]["rows"]
        lines += [f"## The 3D checks (commit {stored['checks']['commit']})", ""]
        st = rows[CHECKS[0][0]]["metrics"]["hydrostatic"]
        geo = rows[CHECKS[1][0]]["metrics"]["geostatic"]
        pier = rows[CHECKS[2][0]]["metrics"]["hydrostatic"] if CHECKS[2][0] in rows else None
        lines += markdown_table(
            ["check", "measured", "the issue's bound"],
            [["still tank, largest speed / sqrt(gH)", _pc(st["max_speed_over_sqrt_gH"]), "1%"],
             ["still tank, worst layer's pressure against ρgh (below the top 3)",
              _pc(st["layer_pressure_max_rel_error"]), "3%"],
             ["geostatic layer, worst layer's σ_zz against -ρg·depth",
              _pc(geo["layer_sigma_yy_max_rel_error"]), "1%"],
             ["geostatic layer, σ_xx / σ_zz against K0 (worst layer)",
              _pc(geo["lateral_ratio_xx_max_rel_error"]), "2%"],
             ["geostatic layer, σ_yy / σ_zz against K0 (worst layer)",
              _pc(geo["lateral_ratio_zz_max_rel_error"]), "2%"]]
            + ([["still tank round a pier (4Δx across, 5 time units), largest speed / "
                 "sqrt(gH) / at the end", f"{_pc(pier['max_speed_over_sqrt_gH'])} / "
                 f"{_pc(pier['final_max_speed_over_sqrt_gH'])}", "(the box tank's 1%)"],
                ["still tank round a pier, worst layer's pressure against ρgh",
                 _pc(pier["layer_pressure_max_rel_error"]), "(the box tank's 3%)"]]
               if pier is not None else []))
        lines += [""] + [f"- {label}: {r['counts']['water'] + r['counts']['soil']} particles, "
                         f"{r['counts']['walls']} ghosts, {r['steps']} steps in "
                         f"{r['run_s']:.0f} s ({r['particle_steps_per_s'] / 1e6:.2f} M "
                         "particle-steps/s)" for label, r in rows.items()] + [""]
    if "slab" in stored:
        c = stored["slab"]["comparison"]
        lines += [f"## The dam break as a 3D slab against 2D (commit {stored['slab']['commit']})",
                  "", f"Both at H/Δx = 20 (Δx = {SLAB_DX} m) and h = 1.3 Δx; the slab is "
                  "0.3 m (10 Δx) deep between the tank's free-slip front and back walls, its "
                  "probes on the right wall's mid-line; both with the 3D defaults (h = 1.3 Δx, "
                  "the walls' normal artificial viscosity). The front over "
                  f"T = {FRONT_T[0]}–{FRONT_T[1]} (on the floor, before the wall), the issue's "
                  "bound 1%:", "",
                  f"- each slice of the slab (one Δx in y) its own largest x plus Δx/2, their "
                  f"mean against the 2D front, at the {c['front']['frames_compared']} frames: "
                  f"largest difference **{_pc(c['front']['slices_max_rel_diff'])}**, mean "
                  f"{_pc(c['front']['slices_mean_rel_diff'])};",
                  f"- the largest x of the whole slab (series.csv's front, the largest of its "
                  f"ten slices' fronts): largest difference {_pc(c['front']['max_rel_diff'])}, "
                  f"mean {_pc(c['front']['mean_rel_diff'])}.", ""]
        lines += markdown_table(
            ["probe", "plateau 2D", "plateau 3D", "difference", "first peak 2D / 3D",
             "impact T 2D / 3D"],
            [[n, f"{p['plateau_2d']:.3f}", f"{p['plateau_3d']:.3f}", _pc(p["plateau_rel_diff"]),
              f"{p['peak_2d']:.2f} / {p['peak_3d']:.2f}",
              f"{p['impact_2d']:.2f} / {p['impact_3d']:.2f}"] for n, p in c["probes"].items()])
        lines += ["", "Plateaus: the mean of p/(ρgH) over T = 3.5–4.5 (validation.metrics); "
                  "the issue's bound on the wall points' plateaus is 5%.", ""]
    if "fine_front" in stored:
        c = stored["fine_front"]["comparison"]["front"]
        lines += [f"### The front at H/Δx = 40 (commit {stored['fine_front']['commit']})", "",
                  f"The same pair at Δx = {FINE_DX} m (the slab 20 Δx deep) to t = 0.6 s: the "
                  f"slices' mean front against the 2D front at {c['frames_compared']} frames, "
                  f"largest difference **{_pc(c['slices_max_rel_diff'])}**, mean "
                  f"{_pc(c['slices_mean_rel_diff'])}; the slab's largest x "
                  f"{_pc(c['max_rel_diff'])} at most, {_pc(c['mean_rel_diff'])} on average.", ""]
    if "granular" in stored:
        rows = stored["granular"]["rows"]
        lines += [f"## The axisymmetric granular collapse (commit {stored['granular']['commit']})",
                  "", "configs/3d/granular_collapse_3d.toml: a sand column of r0 = 0.1 m "
                  "(r0/Δx = 10), φ = 30°, on a floor, to t = 1 s; the run-out radius holds 99% "
                  "of the soil (validation/granular.py), against Lube et al. 2004's "
                  "(r∞ - r0)/r0 = 1.24 a (a < 1.7), 1.6 a^(1/2); the issue's bound 25%.", ""]
        lines += markdown_table(
            ["a = h0/r0", "particles", "(r∞ - r0)/r0", "Lube 2004", "error",
             "height at the axis / r0", "quarters' spread", "final / peak kinetic", "run"],
            [[f"{m['aspect_ratio']:.2f}", r["counts"]["soil"], f"{m['runout_over_r0']:.3f}",
              f"{m['lube2004_runout_over_r0']:.3f}", _pc(m["runout_rel_error"]),
              f"{m['axis_height_over_r0']:.3f}", _pc(m["quarter_runout_spread"]),
              f"{m['final_over_peak_kinetic']:.1e}", f"{r['run_s']:.0f} s"]
             for r in rows.values() for m in [r["metrics"]["granular_collapse"]]])
        lines += [""]
    if "granular_fine" in stored:
        r = next(iter(stored["granular_fine"]["rows"].values()))
        m = r["metrics"]["granular_collapse"]
        lines += [f"a = 1 at r0/Δx = 14 (commit {stored['granular_fine']['commit']}, "
                  f"{r['counts']['soil']} particles, {r['run_s']:.0f} s): (r∞ - r0)/r0 = "
                  f"{m['runout_over_r0']:.3f} ({_pc(m['runout_rel_error'])} off Lube's), the "
                  f"height at the axis {m['axis_height_over_r0']:.3f} r0, the quarters within "
                  f"{_pc(m['quarter_runout_spread'])}.", ""]
    if "spheric" in stored:
        rows, c = stored["spheric"]["rows"], stored["spheric"]["comparison"]
        labels = list(rows)
        lines += [f"## SPHERIC Test 2 against the experiment (commit "
                  f"{stored['spheric']['commit']})", "",
                  "configs/3d/dam_break_obstacle_3d.toml at Δx = "
                  + " and ".join(f"{rows[k]['dx']} m ({rows[k]['counts']['water']} water, "
                                 f"{rows[k]['status']} at {rows[k]['simulated_s']:.2f} s, "
                                 f"{rows[k]['run_s']:.0f} s)" for k in labels)
                  + f", compared over t = 0–{c['window_s']:.2f} s, what both reached. Each gauge "
                  "reads the water's volume about its line weighted by a 2D Wendland kernel of "
                  "support 2.6Δx, Σ V_j W(r_j) (validation/heights.py), against Kleefsman et "
                  "al. 2005's record (taichi_sph/reference/spheric_test2/, every 5 ms). "
                  "Arrival: the first height of 2 cm; the bore: when the height, after 1.5 s, "
                  "first stands 5 cm above its lowest since (the wave back from the left "
                  "wall).", ""]
        table = []
        for g, m in c["gauges"].items():
            table.append([g] + [f"{m['rmse_m'][k]:.4f}" for k in labels]
                         + [f"{m['between_m']:.4f}",
                            " / ".join(f"{m['arrival_s'][k]:.2f}" for k in labels)
                            + f" / {m['reference_arrival_s']:.2f}",
                            " / ".join(f"{m['bore_s'][k]:.2f}" for k in labels)
                            + f" / {m['reference_bore_s']:.2f}"])
        lines += markdown_table(
            ["gauge"] + [f"RMSE, m, Δx = {rows[k]['dx']}" for k in labels]
            + ["RMS between the two, m", "arrival, s (runs / experiment)",
               "the bore, s (runs / experiment)"], table)
        lines += [""]
    if "spheric_speed" in stored:
        r = next(iter(stored["spheric_speed"]["rows"].values()))
        start_dt = r.get("starting_dt_s")
        per_step = r["run_s"] / r["steps"]
        lines += [f"### SPHERIC Test 2 at 200k particles (commit "
                  f"{stored['spheric_speed']['commit']})", "",
                  f"Δx = 0.015 m: {r['counts']['water']} water, {r['counts']['walls']} ghosts; "
                  f"{r['steps']} steps in {r['run_s']:.1f} s ({per_step:.3f} s a step, "
                  f"{r['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s)."]
        if start_dt is not None:
            steps = 1.0 / start_dt * SPHERIC_STEP_GROWTH
            lines[-1] += (f" 1 s of the flow: {1.0 / start_dt:.0f} "
                          f"steps at the starting dt, about {steps:.0f} as the flow speeds up "
                          f"(×{SPHERIC_STEP_GROWTH:.3f}, the 40 mm run's), so about "
                          f"{steps * per_step / 60:.0f} min here at the cost of these first "
                          "steps.")
            hour = next(iter(stored.get("hour", {}).get("rows", {}).values()), None)
            if hour is not None:
                lines[-1] += (f" The whole second, measured end to end below, averaged "
                              f"{hour['run_s'] / hour['steps']:.3f} s a step with its outputs.")
        lines += [""]
    for part, what in SIDE_BY_SIDE.items():
        if part not in stored:
            continue
        c = stored[part]["comparison"]
        runs = "; ".join(f"{tag} " + ", ".join(f"{v / 1e6:.3f}" for v in vals)
                         for tag, vals in c["particle_steps_per_s"].items())
        lines += [f"### {what[0].upper() + what[1:]} side by side (commit "
                  f"{stored[part]['commit']} against {c['base']})", "",
                  f"The same stretch ({c['water']} water, {c['steps']} steps) run by both "
                  f"commits' `taichi-sph run`, alternating: {c['median']['new'] / 1e6:.3f} M "
                  f"against {c['median']['base'] / 1e6:.3f} M particle-steps/s (medians), "
                  f"**{c['ratio']:.2f}×** (each run, M particle-steps/s: {runs}).", ""]
    if "hour" in stored:
        r = next(iter(stored["hour"]["rows"].values()))
        met = r["status"] == "completed" and r["total_s"] <= HOUR_BOUND_S
        lines += [f"### SPHERIC Test 2 at 200k particles to 1 s (commit "
                  f"{stored['hour']['commit']})", "",
                  f"`taichi-sph run` with Δx = 0.015 m to t = 1 s, the config's frames, series "
                  f"and probes: {r['counts']['water']} water, {r['counts']['walls']} ghosts, "
                  f"{r['steps']} steps, {r['status']} at {r['simulated_s']:.3f} s; compile and "
                  f"first step {r['compile_s']:.0f} s, the rest {r['run_s']:.0f} s "
                  f"({r['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s), "
                  f"**{r['total_s'] / 60:.1f} min** in all against the issue's "
                  f"{HOUR_BOUND_S / 60:.0f}: {'met' if met else 'not met'}."]
        base = stored.get("second_by_base", {})
        if base and base.get("date") == stored["hour"].get("date"):
            b = next(iter(base["rows"].values()))
            lines[-1] += (f" The same run by {base['commit']}'s checkout (`--only "
                          f"second_by_base`, one run after the other on {base['date']}, not "
                          f"alternating): {b['steps']} steps, {b['status']}, "
                          f"**{b['total_s'] / 60:.1f} min** "
                          f"({b['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s), so "
                          f"{b['total_s'] / r['total_s']:.2f}× from the code on that day.")
        lines += [""]
    if "speed" in stored:
        rows = stored["speed"]["rows"]
        lines += [f"## 3D water's speed (commit {stored['speed']['commit']})", "",
                  f"The dam break's column, 0.6 m deep in a tank as deep, Δx set for N "
                  f"particles; {SPEED_STEPS} steps after the first (compile) one, no outputs.", ""]
        lines += markdown_table(
            ["particles", "Δx, m", "ghosts", "neighbours within 2h", "particle-steps/s",
             "peak memory", "memory a particle (water and ghosts)"],
            [[r["counts"]["water"], r["dx"], r["counts"]["walls"], f"{r['neighbours']:.1f}",
              f"{r['particle_steps_per_s'] / 1e6:.3f} M", f"{r.get('peak_memory_MiB', 0):.0f} MiB",
              f"{r['memory_per_particle_B']:.0f} B"] for r in rows.values()])
        lines += [""]
    TABLE.write_text("\n".join(lines) + "\n")


def main() -> None:
    args = arguments(__doc__.split("\n\n")[0], only="checks, slab, fine_front, granular, granular_fine, spheric, "
                     "spheric_speed, grid, step, hour, second_by_base or speed",
                     extra=lambda ap: ap.add_argument(
                         "--base", default=GRID_BASE,
                         help=f"the commit the grid part runs beside (default {GRID_BASE})"))
    if not args.table_only:
        parts = [p for p in PARTS if not args.only or any(o in p for o in args.only)]
        stored = measure(parts, args.base)
    else:
        stored = json.loads(RESULTS.read_text())
        for row in stored.get("speed", {}).get("rows", {}).values():
            if not row.get("peak_memory_MiB"):        # a table from before it was kept
                add_memory(row)
        RESULTS.write_text(json.dumps(stored, indent=2, default=float))
    write_table(stored)
    print(f"wrote {TABLE.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
