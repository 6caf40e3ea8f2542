"""Error metrics of a finished run against the reference data its config names.

Reads the run folder (probes.csv, series.csv, the last frame), so a run can be
evaluated again later (``taichi-sph validate RUN_DIR``) without re-running it.
numpy only; the plots are written by ``write_plots``.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from ..config.schema import SceneConfig
from ..io.run_folder import RunFolderError, atomic_write, frame_files, read_frame, read_text
from . import metrics, plots
from .reference import load_points, load_series


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """A numeric CSV with a header as columns of float arrays; RunFolderError naming the
    file (and the row) where it cannot be read."""
    rows = list(csv.reader(read_text(path).splitlines()))
    if not rows:
        raise RunFolderError(path, "empty: not even its header was written")
    header, body = rows[0], rows[1:]
    for i, row in enumerate(body, 2):
        if len(row) != len(header):
            raise RunFolderError(path, f"line {i} has {len(row)} values, the header "
                                 f"{len(header)}")
    try:
        data = np.array(body, dtype=np.float64).reshape(len(body), len(header))
    except ValueError as err:
        raise RunFolderError(path, f"not numbers: {err}") from None
    return {name: data[:, k] for k, name in enumerate(header)}


def last_frame(run_dir: Path) -> dict[str, np.ndarray]:
    return read_frame(frame_files(run_dir)[-1])


def _gravity(cfg: SceneConfig) -> float:
    return math.hypot(*cfg.numerics.gravity)


def per_second_in_T(cfg: SceneConfig) -> float:
    """sqrt(g/H), H the validation's reference height: T = t sqrt(g/H) is t times this."""
    return math.sqrt(_gravity(cfg) / cfg.validation.reference_height)


def normalised_probes(cfg: SceneConfig, run_dir: Path):
    """T = t sqrt(g/H) and P = p/(ρ g H) of every compared probe."""
    v = cfg.validation
    g, rho0, height = _gravity(cfg), cfg.materials.water.density, v.reference_height
    probes = read_csv(run_dir / "probes.csv")
    t = probes["time_s"] * per_second_in_T(cfg)
    column = {p.name: p.column for p in cfg.probes}
    out = {}
    for ref in v.probes:
        out[ref.key] = (t, probes[column[ref.probe]] / (rho0 * g * height), ref)
    return out


def reference_record(ref) -> tuple[np.ndarray, np.ndarray]:
    """The record a [[validation.probes]] or [[validation.front_records]] entry names: its
    first column (T) and its ``column`` (the second where it names none), as stored."""
    return load_series(ref.reference, None, ref.column or None)


def _front(cfg: SceneConfig, run_dir: Path):
    """Martin & Moyce front Z = (x_f - x_0)/a against T = t sqrt(2g/a) (n² = 2)."""
    fr = cfg.validation.front
    series = read_csv(run_dir / "series.csv")
    a = fr.column_width
    T = series["time_s"] * math.sqrt(2.0 * _gravity(cfg) / a)
    Z = (series["front_x_m"] - fr.origin_x) / a
    keep = np.concatenate([[True], np.diff(T) > 0])
    return T[keep], Z[keep]


def front_over_height(cfg: SceneConfig, run_dir: Path, origin_x: float = 0.0):
    """The water's front as other simulations record theirs: T = t sqrt(g/H) and
    X = (x - origin_x)/H, x the largest particle centre (diagnostics.front_position less
    half a spacing), T strictly increasing."""
    series = read_csv(run_dir / "series.csv")
    T = series["time_s"] * per_second_in_T(cfg)
    X = (series["front_x_m"] - 0.5 * cfg.numerics.dx - origin_x) / cfg.validation.reference_height
    keep = np.concatenate([[True], np.diff(T) > 0])
    return T[keep], X[keep]


def front_records(cfg: SceneConfig, run_dir: Path) -> dict:
    """The water's front against each [[validation.front_records]] series
    (``front_over_height``): per record, the E34 RMSE of X over its interval and X at the
    interval's end, ours and theirs."""
    out = {}
    for fr in cfg.validation.front_records:
        T, X = front_over_height(cfg, run_dir, fr.origin_x)
        ref_T, ref_X = reference_record(fr)
        inside = (ref_T >= fr.interval[0]) & (ref_T <= fr.interval[1])
        end = min(fr.interval[1], float(T[-1]))
        out[fr.label] = {"reference": fr.reference, "interval_T": list(fr.interval),
                         **metrics.front_rmse(T, X, ref_T[inside], ref_X[inside]),
                         "T_end": end, "sim_at_end": float(np.interp(end, T, X)),
                         "ref_at_end": float(np.interp(end, ref_T, ref_X))}
    return out


def phase_codes(frame) -> np.ndarray:
    """A frame's phase code per particle (interfaces.WATER, SOIL): a coupled scene's frame
    holds the codes, a single phase's frame the phase's name."""
    from .interfaces import SOIL, WATER
    phase, n = np.asarray(frame["phase"]), frame["x"].shape[0]
    if phase.ndim == 0:
        return np.full(n, WATER if str(phase) == "water" else SOIL, np.int8)
    return phase


def _phase_frame(run_dir: Path, phase: str) -> dict[str, np.ndarray]:
    """The last frame's arrays of one phase (a coupled scene's frame holds both)."""
    frame = last_frame(run_dir)
    if frame["phase"].ndim == 0:
        return frame
    from .interfaces import SOIL, WATER
    mine = phase_codes(frame) == (WATER if phase == "water" else SOIL)
    return {k: (v[mine] if np.ndim(v) and v.shape[0] == mine.shape[0] else v)
            for k, v in frame.items()}


def _soil_top(cfg: SceneConfig) -> float | None:
    tops = [b.max[1] for b in cfg.bodies if b.phase == "soil"]
    return max(tops) if tops else None


def _hydrostatic(cfg: SceneConfig, run_dir: Path) -> dict:
    """Still water: largest speed over sqrt(gH), particles that left the tank, and the
    pressure along the depth (layers of Δx, below the top ``skip_top_layers``) against ρgh.
    Water standing on a soil bed is measured from the bed's top."""
    hc, dx = cfg.validation.hydrostatic, cfg.numerics.dx
    g, rho0 = _gravity(cfg), cfg.materials.water.density
    series = read_csv(run_dir / "series.csv")
    frame = _phase_frame(run_dir, "water")
    x, p = frame["x"], frame["p"]
    scale = math.sqrt(g * hc.depth)
    out = {"max_speed_over_sqrt_gH": float(np.max(series["max_speed_m_s"]) / scale),
           "final_max_speed_over_sqrt_gH": float(series["max_speed_m_s"][-1] / scale),
           "t_sqrt_g_over_H": float(series["time_s"][-1] * math.sqrt(g / hc.depth))}
    if cfg.tank is not None:
        (x0, y0), (x1, _) = cfg.tank.min, cfg.tank.max
        if _soil_top(cfg) is not None:
            y0 = _soil_top(cfg)
        outside = (x[:, 0] < x0) | (x[:, 0] > x1) | (x[:, 1] < y0) | (x[:, 1] > y0 + hc.depth + dx)
        out["particles_left"] = int(np.count_nonzero(outside))
        bottom = y0
    else:
        bottom = float(np.min(x[:, 1])) - 0.5 * dx
    out.update(layer_pressure_errors(x, p, bottom, hc.depth, dx, hc.skip_top_layers, rho0, g))
    return out


def layer_pressure_errors(x: np.ndarray, p: np.ndarray, bottom: float, depth: float, dx: float,
                          skip_top_layers: int, rho0: float, g: float) -> dict:
    """Still water of ``depth`` above ``bottom``: each layer's (Δx thick, below the top
    ``skip_top_layers``) mean pressure against ρ0 g (depth below the top), as the largest
    and the mean relative error, and each particle's error as an RMS over ρ0 g depth."""
    depth_below_top = bottom + depth - x[:, 1]
    layer = np.floor(depth_below_top / dx).astype(int)
    errors = []
    for k in range(skip_top_layers, int(np.max(layer)) + 1):
        sel = layer == k
        if not np.any(sel):
            continue
        expected = rho0 * g * float(np.mean(depth_below_top[sel]))
        errors.append(abs(float(np.mean(p[sel])) - expected) / expected)
    below = layer >= skip_top_layers
    particle_error = np.abs(p[below] - rho0 * g * depth_below_top[below]) / (rho0 * g * depth)
    return {"layer_pressure_max_rel_error": float(max(errors)),
            "layer_pressure_mean_rel_error": float(np.mean(errors)),
            "particle_pressure_rms_error_over_rho_g_H": float(np.sqrt(np.mean(particle_error ** 2))),
            "layers_compared": len(errors)}


def _geostatic(cfg: SceneConfig, run_dir: Path) -> dict:
    """A settled soil layer: largest speed over sqrt(gH), and the stress along the depth
    (layers of Δx, below the top ``skip_top_layers``, away from the side walls by
    ``wall_margin``) against the at-rest state, σ_yy = -ρ g (depth) and σ_xx/σ_yy =
    σ_zz/σ_yy = K0 (materials.soil.at_rest_ratio); under standing water, its pressure p_w
    is added in every direction (σ_yy = -(p_w + ρ g depth), the error taken over that
    whole, the ratio read as (σ_xx + p_w)/(σ_yy + p_w)), as the scene started
    (scene.build.water_overburden)."""
    from ..scene.derived import soil_constants

    gc, dx = cfg.validation.geostatic, cfg.numerics.dx
    g, rho0 = _gravity(cfg), cfg.materials.soil.density
    k0 = soil_constants(cfg).k0
    from ..scene.build import water_overburden

    series = read_csv(run_dir / "series.csv")
    frame = _phase_frame(run_dir, "soil")
    x = frame["x"]
    layer_body = next(b for b in cfg.bodies if b.phase == "soil")
    over = (water_overburden(cfg, layer_body)(x[:, 0]) if cfg.materials.water is not None
            else np.zeros(x.shape[0]))
    sigma = frame["sigma"] + over[:, None, None] * np.eye(2)     # the soil's own part
    sigma_zz = frame["sigma_zz"] + over
    scale = math.sqrt(g * gc.depth)
    margin = gc.wall_margin if gc.wall_margin > 0 else 3.0 * dx
    out = {"max_speed_over_sqrt_gH": float(np.max(series["max_speed_m_s"]) / scale),
           "final_max_speed_over_sqrt_gH": float(series["max_speed_m_s"][-1] / scale),
           "max_displacement_over_dx": float(np.max(np.linalg.norm(frame["displacement"],
                                                                   axis=1)) / dx),
           "k0": k0}
    if cfg.tank is not None:
        (x0, y0), (x1, _) = cfg.tank.min, cfg.tank.max
    else:
        x0, x1 = float(np.min(x[:, 0])) - 0.5 * dx, float(np.max(x[:, 0])) + 0.5 * dx
        y0 = float(np.min(x[:, 1])) - 0.5 * dx
    away = (x[:, 0] > x0 + margin) & (x[:, 0] < x1 - margin)
    depth = y0 + gc.depth - x[:, 1]
    layer = np.floor(depth / dx).astype(int)
    errors, ratios_xx, ratios_zz, spreads = [], [], [], []
    for k in range(gc.skip_top_layers, int(np.max(layer)) + 1):
        sel = away & (layer == k)
        if not np.any(sel):
            continue
        expected = -rho0 * g * float(np.mean(depth[sel]))
        syy = sigma[sel, 1, 1]
        # the error of the stress the soil carries: its own weight's and the water's on it
        carried = expected - float(np.mean(over[sel]))
        errors.append(abs(float(np.mean(syy)) - expected) / abs(carried))
        spreads.append(float(np.std(syy)) / abs(expected))
        ratios_xx.append(float(np.mean(sigma[sel, 0, 0]) / np.mean(syy)))
        ratios_zz.append(float(np.mean(sigma_zz[sel]) / np.mean(syy)))
    below = away & (layer >= gc.skip_top_layers)
    particle_error = (sigma[below, 1, 1] + rho0 * g * depth[below]) / (rho0 * g * gc.depth)
    out.update({"layer_sigma_yy_max_rel_error": float(max(errors)),
                "layer_sigma_yy_mean_rel_error": float(np.mean(errors)),
                "particle_sigma_yy_rms_error_over_rho_g_H": float(np.sqrt(np.mean(
                    particle_error ** 2))),
                "layer_sigma_yy_spread_mean": float(np.mean(spreads)),
                "lateral_ratio_xx_mean": float(np.mean(ratios_xx)),
                "lateral_ratio_xx_max_rel_error": float(max(abs(r - k0) / k0 for r in ratios_xx)),
                "lateral_ratio_zz_mean": float(np.mean(ratios_zz)),
                "layers_compared": len(errors)})
    return out


def _soil_collapse(cfg: SceneConfig, run_dir: Path) -> dict:
    """The final frame against Bui et al. 2008 (validation.soil.compare_soil_collapse),
    and whether the collapse came to rest: the kinetic energy's peak, and the times after
    it when it fell below 1% and 0.1% of the peak."""
    from . import soil

    sc = cfg.validation.soil_collapse
    frame = last_frame(run_dir)
    out = soil.compare_soil_collapse(frame["x"], frame["plastic_strain"], cfg.numerics.dx,
                                     load_points(sc.surface), load_points(sc.failure_line),
                                     plastic_threshold=sc.plastic_strain_threshold,
                                     origin_x=sc.origin_x)
    out["final_time_s"] = float(frame["time"])
    series = read_csv(run_dir / "series.csv")
    t, kinetic = series["time_s"], series["kinetic_J"]
    peak = int(np.argmax(kinetic))
    out["kinetic_peak_J"] = float(kinetic[peak])
    out["kinetic_peak_time_s"] = float(t[peak])
    out["final_kinetic_over_peak"] = float(kinetic[-1] / kinetic[peak]) if kinetic[peak] > 0 \
        else 0.0
    for fraction, name in ((1e-2, "rest_1pc_time_s"), (1e-3, "rest_0p1pc_time_s")):
        after = np.flatnonzero(kinetic[peak:] < fraction * kinetic[peak])
        out[name] = float(t[peak + after[0]]) if after.size else None
    return out


def frame_near(run_dir: Path, t: float) -> dict[str, np.ndarray]:
    """The saved frame whose time is nearest t (the last state of a failed run included)."""
    frames = frame_files(run_dir)
    times = [float(read_frame(f, ("time",))["time"]) for f in frames]
    return read_frame(frames[int(np.argmin(np.abs(np.array(times) - t)))])


FRONT_GAP_BINS = 3     # dry bins the water's front may skip (the thin tip breaks into drops)


def _interfaces(cfg: SceneConfig, run_dir: Path) -> dict:
    """The three interfaces (validation.interfaces, a column scan) at each requested time,
    from the nearest frame, written to ``interfaces.csv`` (time, x, z1, z2, z3); per time:
    the water's front over the bed (the far edge of the last bin that holds water at least
    half a spacing deep over the sediment, in the run of such bins from the reservoir's wall
    that no more than FRONT_GAP_BINS dry bins interrupt) and the eroded depth near the gate
    (the bed's top less the lowest z2 and z3 within 0.2 m of it). The column scan climbs
    over vertical gaps of up to interfaces.STACK_GAP spacings: in a flowing or sheared body a
    bin Δx wide holds its particles up to about 3Δx apart."""
    from . import interfaces as itf

    it, dx = cfg.validation.interfaces, cfg.numerics.dx
    lo = cfg.tank.min[0] if cfg.tank is not None else cfg.domain.min[0]
    hi = cfg.tank.max[0] if cfg.tank is not None else cfg.domain.max[0]
    rows, out = [], {}
    for t in it.times:
        f = frame_near(run_dir, t)
        phase = np.broadcast_to(f["phase"], f["x"].shape[:1])
        erodible = f.get("erodible")
        prof = itf.interfaces(f["x"], phase, np.nan_to_num(erodible).astype(bool)
                              if erodible is not None else None, dx, (lo, hi),
                              it.bin_width or None, max_gap=itf.STACK_GAP * dx)
        rows += [(float(f["time"]), *vals) for vals in zip(prof["x"], prof["z1"], prof["z2"],
                                                          prof["z3"])]
        depth = prof["z1"] - np.nan_to_num(prof["z2"], nan=0.0)
        wet = np.flatnonzero(np.nan_to_num(depth) >= 0.5 * dx)
        front = float("nan")
        if wet.size and wet[0] == 0:
            breaks = np.flatnonzero(np.diff(wet) > FRONT_GAP_BINS + 1)
            last = wet[breaks[0]] if breaks.size else wet[-1]
            front = prof["x"][last] + 0.5 * (prof["x"][1] - prof["x"][0])
        near = np.abs(prof["x"] - it.gate_x) <= 0.2
        out[f"{t:g}"] = {"frame_time_s": float(f["time"]), "water_front_x_m": float(front),
                         "eroded_depth_m": float(it.bed_top - np.nanmin(prof["z2"][near])),
                         "erodible_depth_m": float(it.bed_top - np.nanmin(prof["z3"][near]))}
        compared = [r for r in it.references if abs(r.time - t) < 1e-9]
        if compared:
            out[f"{t:g}"]["references"] = [
                {"file": r.file, "interface": r.interface, "label": r.label,
                 **profile_rmse(prof["x"], prof[r.interface], *load_points(r.file))}
                for r in compared]
    with atomic_write(run_dir / "interfaces.csv") as tmp, open(tmp, "w", encoding="utf-8") as fh:
        fh.write("time_s,x_m,z1_m,z2_m,z3_m\n")
        for r in rows:
            fh.write(",".join(f"{v:.6g}" for v in r) + "\n")
    return out


def darcy_history(cfg: SceneConfig, run_dir: Path) -> dict[str, np.ndarray]:
    """Water falling through a rigid porous skeleton (validation.darcy), frame by frame: the
    core's mean pore velocity along gravity (the water at least ``margin``, two h by
    default, from the tank's side walls, from the skeleton's top and bottom and from the
    water's own top and bottom, where the drag's kernel sum is whole and the column's
    pressure is free), its mean pressure, and how many particles it holds."""
    from .interfaces import WATER

    dc, dx = cfg.validation.darcy, cfg.numerics.dx
    margin = dc.margin or 2.0 * cfg.numerics.h_over_dx * dx
    g_vec = np.asarray(cfg.numerics.gravity, dtype=float)
    down = g_vec / np.linalg.norm(g_vec)
    soil = [b for b in cfg.bodies if b.phase == "soil"]
    lo = np.min([b.min for b in soil], axis=0) + margin
    hi = np.max([b.max for b in soil], axis=0) - margin
    if cfg.tank is not None:
        lo[0], hi[0] = max(lo[0], cfg.tank.min[0] + margin), min(hi[0], cfg.tank.max[0] - margin)
    rows = []
    for path in frame_files(run_dir):
        f = read_frame(path)
        water = np.broadcast_to(f["phase"], f["x"].shape[:1]) == WATER
        x, v, p = f["x"][water], f["v"][water], f["p"][water]
        t = float(f["time"])
        core = (np.all((x >= lo) & (x <= hi), axis=1) & (x[:, 1] >= x[:, 1].min() + margin)
                & (x[:, 1] <= x[:, 1].max() - margin))
        speed = v[core] @ down
        rows.append((t, float(np.mean(speed)) if core.any() else np.nan,
                     float(np.mean(p[core])) if core.any() else np.nan, int(core.sum())))
    t, speed, p, n = (np.array(c) for c in zip(*rows))
    return {"time_s": t, "pore_velocity_m_s": speed, "mean_pressure_Pa": p, "core_particles": n}


def _darcy(cfg: SceneConfig, run_dir: Path) -> dict:
    """validation.darcy: the core's pore velocity, averaged over the frames from
    settle_time on, against Darcy's k i / n for the unit gradient of gravity alone (E28 with
    E29's kernel sum whole: the drag g n v / k balances g), the flux n v against k, and the
    core's pressure against the column's hydrostatic scale ρ g H (a freely falling column
    carries none)."""
    soil = cfg.materials.soil
    hist = darcy_history(cfg, run_dir)
    late = hist["time_s"] >= cfg.validation.darcy.settle_time - 1e-12
    expected = soil.permeability / soil.porosity
    measured = float(np.nanmean(hist["pore_velocity_m_s"][late]))
    water = [b for b in cfg.bodies if b.phase == "water"]
    column = max(b.max[1] - b.min[1] for b in water)
    scale = cfg.materials.water.density * _gravity(cfg) * column
    return {"pore_velocity_m_s": measured, "darcy_pore_velocity_m_s": expected,
            "relative_error": (measured - expected) / expected,
            "darcy_flux_m_s": soil.porosity * measured, "permeability_m_s": soil.permeability,
            "relaxation_time_s": soil.permeability / (soil.porosity * _gravity(cfg)),
            "frames_averaged": int(np.count_nonzero(late)),
            "core_particles_min": int(np.min(hist["core_particles"][late])),
            "core_pressure_max_over_rho_g_H": float(np.nanmax(np.abs(
                hist["mean_pressure_Pa"][late])) / scale)}


def profile_rmse(x_bins, z_bins, x_ref, y_ref) -> dict:
    """E34: RMSE = sqrt((1/N) Σ (Y_i - f(x_i))²) of a measured profile (x_ref, y_ref)
    against a simulated interface f given on bin centres (NaN where a bin holds none of
    it), linear between centres. Only points between two defined centres count (N of the
    total are reported): a profile is not extrapolated past the interface's ends or gaps."""
    from .interfaces import interpolate_profile

    x_bins, z_bins = np.asarray(x_bins, float), np.asarray(z_bins, float)
    x_ref, y_ref = np.asarray(x_ref, float), np.asarray(y_ref, float)
    f = interpolate_profile(x_ref, x_bins, z_bins, float(x_bins[1] - x_bins[0]))
    ok = np.isfinite(f)
    out = {"points_compared": int(ok.sum()), "points_total": int(x_ref.size),
           "rmse_m": float("nan")}
    if ok.any():
        out["rmse_m"] = float(np.sqrt(np.mean((y_ref[ok] - f[ok]) ** 2)))
    return out


def jet_axis(cfg: SceneConfig, level: float) -> tuple[tuple[float, float], float, float]:
    """The first inflow's axis down to the height ``level``: its unit direction, the
    distance along it from the exit (0 for a level jet), and gravity's component along it."""
    from ..config.loader import inflow_frame
    f = cfg.inflows[0]
    (ux, uy), _ = inflow_frame(f)
    along = (level - f.position[1]) / uy if abs(uy) > 1e-12 else 0.0
    g_along = cfg.numerics.gravity[0] * ux + cfg.numerics.gravity[1] * uy
    return (ux, uy), along, g_along


def scour_axis(cfg: SceneConfig) -> tuple[float, float]:
    """(bed level, the jet axis's x there): validation.scour's, or from the soil's top and
    the first inflow's exit and direction."""
    sc = cfg.validation.scour
    top = sc.bed_top or max(b.max[1] for b in cfg.bodies if b.phase == "soil")
    if sc.axis_x:
        return top, sc.axis_x
    (ux, _), along, _ = jet_axis(cfg, top)
    return top, cfg.inflows[0].position[0] + along * ux


SCOUR_COLUMNS = ("max_depth_m", "left_depth_m", "right_depth_m", "width_m", "left_width_m",
                 "right_width_m", "pit_area_m2", "heap_area_m2", "stress_front_depth_m",
                 "depth_asymmetry", "width_asymmetry", "left_slope", "right_slope",
                 "jet_speed_m_s", "jet_width_m")


def jet_reaches_bed_s(cfg: SceneConfig, bed_top: float, above: float = 0.0) -> float:
    """When the first inflow's front, leaving its exit at t = 0 at its speed U, comes to
    ``above`` (m) over the bed's level along its axis, under gravity's component along it,
    g_a: d = U t + ½ g_a t², t = 2d / (U + sqrt(U² + 2 g_a d))."""
    f = cfg.inflows[0]
    _, along, g_along = jet_axis(cfg, bed_top + above)
    d = max(along, 0.0)
    return 2.0 * d / (f.speed + math.sqrt(max(f.speed ** 2 + 2.0 * g_along * d, 0.0)))


def stress_wave(cfg: SceneConfig, run_dir: Path, data=None) -> dict | None:
    """The stress wave timed by the soil-stress probes (probes.csv, every probe_interval):
    when each probe's σ_yy first departs from its geostatic start by
    validation.scour.stress_fraction (scour.stress_arrivals), against the elastic P wave's
    arrival t_contact + r / c_p: t_contact is when the jet's front comes within the
    kernel's support 2h of the bed, where the water starts to push on the soil (t_bed, when
    it reaches the bed's level, is given too; ``jet_reaches_bed_s``), r the probe's distance
    from where the axis meets the bed and c_p = sqrt((K + 4G/3)/ρ); the speed the arrivals
    imply, free of when the wave starts (scour.wave_speed); and the arrival at the bed's
    bottom (the deepest probe's, if within 2Δx of it). None without such probes.
    ``data``: probes.csv already read (read_csv), else it is read here."""
    from ..scene.derived import soil_constants
    from .scour import stress_arrivals, wave_speed
    probes = [p for p in cfg.probes if p.reads_soil]
    if not probes or (data is None and not (run_dir / "probes.csv").exists()):
        return None
    if data is None:
        data = read_csv(run_dir / "probes.csv")
    top, axis = scour_axis(cfg)
    arrivals = stress_arrivals(data["time_s"], np.column_stack([data[p.column] for p in probes]),
                               cfg.validation.scour.stress_fraction)
    t_bed = jet_reaches_bed_s(cfg, top) if cfg.inflows else 0.0
    support = 2.0 * cfg.numerics.h_over_dx * cfg.numerics.dx
    t_contact = jet_reaches_bed_s(cfg, top, support) if cfg.inflows else 0.0
    c_p = soil_constants(cfg).p_wave_speed
    distances = [math.hypot(p.position[0] - axis, top - p.position[1]) for p in probes]
    bottom = min(b.min[1] for b in cfg.bodies if b.phase == "soil")
    deepest = int(np.argmin([p.position[1] for p in probes]))
    at_bottom = (arrivals[deepest]
                 if probes[deepest].position[1] <= bottom + 2.0 * cfg.numerics.dx else None)
    return {"p_wave_speed_m_s": c_p, "jet_reaches_bed_s": t_bed,
            "jet_within_support_s": t_contact,
            "implied_speed_m_s": wave_speed(distances, arrivals),
            "at_bottom_s": at_bottom,
            "probes": {p.name: {"depth_m": top - p.position[1], "distance_m": r,
                                "arrival_s": a, "p_wave_arrival_s": t_contact + r / c_p}
                       for p, r, a in zip(probes, distances, arrivals)}}


def _scour(cfg: SceneConfig, run_dir: Path) -> dict:
    """validation.scour: the pit's metrics (validation.scour) at every frame, written to
    ``scour.csv``; returns the last frame's, the largest depth reached, when the stress
    wave's front first reached the bed's bottom in a frame (None if it did not), with an
    inflow the jet's column half-way to the bed against free fall (scour.jet_column), and
    with soil-stress probes the wave timed between frames (``stress_wave``)."""
    from .interfaces import SOIL, WATER
    from .scour import jet_column, scour_metrics

    sc, dx = cfg.validation.scour, cfg.numerics.dx
    top, axis = scour_axis(cfg)
    # the jet's column half-way from the exit to the bed (its first inflow's)
    jet = cfg.inflows[0] if cfg.inflows else None
    if jet is not None:
        direction, to_bed, g_along = jet_axis(cfg, top)
        expected_speed = math.sqrt(jet.speed ** 2 + g_along * to_bed)   # free fall to d/2

    bottom = min(b.min[1] for b in cfg.bodies if b.phase == "soil")
    lo = cfg.tank.min[0] if cfg.tank is not None else cfg.domain.min[0]
    hi = cfg.tank.max[0] if cfg.tank is not None else cfg.domain.max[0]
    rows = []
    for path in frame_files(run_dir):
        f = read_frame(path)
        phase = np.broadcast_to(f["phase"], f["x"].shape[:1])
        soil = phase == SOIL
        m = scour_metrics(f["x"][soil], f["sigma"][soil][:, 1, 1], dx, top, axis,
                          (lo, hi), cfg.materials.soil.density, _gravity(cfg),
                          sc.stress_fraction)
        m["jet_speed_m_s"] = m["jet_width_m"] = float("nan")
        if jet is not None:
            water = phase == WATER
            m["jet_speed_m_s"], m["jet_width_m"] = jet_column(
                f["x"][water], f["v"][water], jet.position, direction, jet.speed,
                jet.width, 0.5 * to_bed, dx)
        rows.append((float(f["time"]), m))
    with atomic_write(run_dir / "scour.csv") as tmp, open(tmp, "w", encoding="utf-8") as fh:
        fh.write("time_s," + ",".join(SCOUR_COLUMNS) + "\n")
        for t, m in rows:
            fh.write(",".join(f"{v:.6g}" for v in (t, *(m[c] for c in SCOUR_COLUMNS))) + "\n")
    reached = [t for t, m in rows if m["stress_front_depth_m"] >= top - bottom - dx]
    out = {"bed_top_m": top, "axis_x_m": axis, "final": rows[-1][1],
           "final_time_s": rows[-1][0],
           "largest_depth_m": max(m["max_depth_m"] for _, m in rows),
           "stress_wave_at_bottom_s": reached[0] if reached else None}
    if jet is not None:      # the column once the jet has reached the bed, against free fall
        t_bed = jet_reaches_bed_s(cfg, top)
        seen = [m for t, m in rows if t > t_bed and np.isfinite(m["jet_speed_m_s"])]
        out["jet_column"] = {
            "distance_from_exit_m": 0.5 * to_bed, "frames": len(seen),
            "speed_m_s": float(np.mean([m["jet_speed_m_s"] for m in seen])) if seen else None,
            "width_m": float(np.mean([m["jet_width_m"] for m in seen])) if seen else None,
            "expected_speed_m_s": expected_speed,
            "expected_width_m": jet.width * jet.speed / expected_speed}
    wave = stress_wave(cfg, run_dir)
    if wave is not None:
        out["stress_wave"] = wave
    return out


def read_interfaces(cfg: SceneConfig, run_dir: Path) -> dict[float, dict[str, np.ndarray]]:
    """interfaces.csv (written by evaluate_run) as {requested time: {"x", "z1", "z2", "z3"}},
    each time's profile the one read off the frame nearest it."""
    data = read_csv(run_dir / "interfaces.csv")
    frame_times = np.unique(data["time_s"])
    out = {}
    for t in cfg.validation.interfaces.times:
        sel = data["time_s"] == frame_times[int(np.argmin(np.abs(frame_times - t)))]
        out[t] = {"x": data["x_m"][sel], "z1": data["z1_m"][sel], "z2": data["z2_m"][sel],
                  "z3": data["z3_m"][sel]}
    return out


# The [validation] tables evaluated from the run's frames (config.schema.FRAME_CHECKS), in
# the order metrics.json lists them.
FRAME_CHECKS = {"hydrostatic": _hydrostatic, "geostatic": _geostatic,
                "soil_collapse": _soil_collapse, "interfaces": _interfaces, "darcy": _darcy,
                "scour": _scour}


def evaluate_run(cfg: SceneConfig, run_dir: str | Path) -> dict:
    """Every metric the config's [validation] asks for, as plain numbers."""
    run_dir = Path(run_dir)
    v = cfg.validation
    out: dict = {}
    series = read_csv(run_dir / "series.csv")
    if series["time_s"].size == 0:
        raise RunFolderError(run_dir / "series.csv", "holds no rows: the run stopped before "
                             "its first")
    if v.probes:
        out["probes"] = {}
        for name, (T, P, ref) in normalised_probes(cfg, run_dir).items():
            ref_T, ref_P = reference_record(ref)
            filtered = metrics.running_mean(T, P, v.pressure_filter_T)
            cmp = metrics.compare_pressure(T, filtered, ref_T, ref_P, sim_P_unfiltered=P,
                                           rmse_interval=tuple(ref.rmse_interval))
            out["probes"][name] = {"reference": ref.reference,
                                   "filter_width_T": v.pressure_filter_T, **cmp}
    if v.front is not None:
        T, Z = _front(cfg, run_dir)
        out["front"] = {}
        shift = v.front.gate_time_shift_T
        for ref in v.front.references:
            ref_T, ref_Z = load_series(ref)
            out["front"][ref] = metrics.front_rmse(T, Z, ref_T, ref_Z)
            if shift:
                out["front"][ref]["with_gate_shift"] = {
                    "shift_T": shift, **metrics.front_rmse(T + shift, Z, ref_T, ref_Z)}
    if v.front_records:
        out["front_records"] = front_records(cfg, run_dir)
    for name, evaluate in FRAME_CHECKS.items():     # each [validation] table that reads frames
        if getattr(v, name) is not None:
            out[name] = evaluate(cfg, run_dir)
    e = series["total_J"]
    scale = max(abs(e[0]), 1e-30)
    out["energy"] = {"initial_J": float(e[0]), "final_J": float(e[-1]),
                     "largest_rise_over_initial": float(np.max(e - e[0]) / scale),
                     "largest_step_rise_over_initial": float(np.max(np.diff(e), initial=0.0) / scale),
                     **{f"{name}_{k}": int(f(series[name])) for name in series
                        if name.startswith("n_") for k, f in (("min", np.min), ("max", np.max))}}
    return out


def write_plots(cfg: SceneConfig, run_dir: str | Path) -> list[Path]:
    """Overlay plots of simulation and reference for each compared quantity."""
    run_dir = Path(run_dir)
    v = cfg.validation
    written = []
    label = f"taichi-sph, Δx = {cfg.numerics.dx:g} m"
    for name, (T, P, ref) in (normalised_probes(cfg, run_dir).items() if v.probes else []):
        smooth = metrics.running_mean(T, P, v.pressure_filter_T)
        written.append(plots.plot_pressure(
            run_dir / f"pressure_{name}.png",
            {f"{label}, {name}": (T, P),
             f"running mean over ΔT = {v.pressure_filter_T:g}": (T, smooth)},
            {ref.label: reference_record(ref)}, f"{cfg.case.name}: wall pressure {name}"))
    if v.front_records:
        T, X = front_over_height(cfg, run_dir)
        end = max(fr.interval[1] for fr in v.front_records)
        refs = {}
        for fr in v.front_records:
            ref_T, ref_X = reference_record(fr)
            refs[fr.label] = (ref_T[ref_T <= end], ref_X[ref_T <= end] + fr.origin_x
                              / v.reference_height)
        written.append(plots.plot_front_records(
            run_dir / "front_records.png", {label: (T[T <= end], X[T <= end])}, refs,
            f"{cfg.case.name}: the front before the impact"))
    if v.front is not None:
        T, Z = _front(cfg, run_dir)
        series = {label: (T, Z)}
        if v.front.gate_time_shift_T:
            series[f"{label}, T + {v.front.gate_time_shift_T:g} (gate opening)"] = (
                T + v.front.gate_time_shift_T, Z)
        written.append(plots.plot_front(
            run_dir / "front.png", series,
            {Path(r).stem: load_series(r) for r in v.front.references},
            f"{cfg.case.name}: surge front"))
    if v.scour is not None and (run_dir / "scour.csv").exists():
        written.append(plots.plot_scour(run_dir / "scour.png", read_csv(run_dir / "scour.csv"),
                                        f"{cfg.case.name}: the pit, {label}"))
        if any(p.reads_soil for p in cfg.probes) and (run_dir / "probes.csv").exists():
            data = read_csv(run_dir / "probes.csv")           # read once for both
            wave = stress_wave(cfg, run_dir, data)
            written.append(plots.plot_stress_wave(
                run_dir / "stress_wave.png", data["time_s"],
                {p.name: data[p.column] for p in cfg.probes if p.reads_soil},
                wave, f"{cfg.case.name}: the stress wave under the jet, {label}"))
    if v.darcy is not None:
        soil = cfg.materials.soil
        hist = darcy_history(cfg, run_dir)
        written.append(plots.plot_darcy(
            run_dir / "darcy.png", hist["time_s"], hist["pore_velocity_m_s"],
            soil.permeability / soil.porosity,
            soil.permeability / (soil.porosity * _gravity(cfg)), label,
            f"{cfg.case.name}: k = {soil.permeability:g} m/s, n = {soil.porosity:g}"))
    if v.interfaces is not None and (run_dir / "interfaces.csv").exists():
        refs = [(r.time, r.interface, r.label, load_points(r.file))
                for r in v.interfaces.references]
        written.append(plots.plot_interfaces(run_dir / "interfaces.png",
                                             {label: read_interfaces(cfg, run_dir)},
                                             cfg.case.name, references=refs))
    if v.soil_collapse is not None:
        from . import soil

        sc = cfg.validation.soil_collapse
        frame = last_frame(run_dir)
        x, strain = frame["x"], frame["plastic_strain"]
        written.append(plots.plot_soil_collapse(
            run_dir / "soil_collapse.png", x, strain, load_points(sc.surface),
            load_points(sc.failure_line),
            soil.surface_profile(x, cfg.numerics.dx, origin_x=sc.origin_x),
            soil.failure_line(x, strain, cfg.numerics.dx, sc.plastic_strain_threshold,
                              origin_x=sc.origin_x),
            f"{cfg.case.name}: t = {float(frame['time']):.2f} s, {label}", cfg.numerics.dx))
    return written
