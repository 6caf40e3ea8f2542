"""The jets' [validation.scour] table: the jet's axis and when it reaches the bed, the
stress wave it sends into the soil, the scour pit's depth and width from the frames."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..config.schema import SceneConfig
from ..io.run_folder import atomic_write, frame_files, read_frame
from .run_data import gravity_of, read_csv


def jet_axis(cfg: SceneConfig, level: float) -> tuple[tuple[float, float], float, float]:
    """The first inflow's axis down to the height ``level``: its unit direction, the
    distance along it from the exit (0 for a level jet), and gravity's component along it."""
    from ..config.geometry import inflow_frame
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


def scour_check(cfg: SceneConfig, run_dir: Path) -> dict:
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
                          (lo, hi), cfg.materials.soil.density, gravity_of(cfg),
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
