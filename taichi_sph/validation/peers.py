"""The dam break's other records scored as the project's runs are: the digitisations of
Buchner's experiment against each other (what the experiment itself pins a measure to),
Marrone et al. 2011's and De Courcy et al. 2024's published simulations, and
TrixiParticles.jl's converged records at the wall points (taichi_sph/reference/, its
PROVENANCE.md). benchmarks/water.py tables them beside the runs."""
from __future__ import annotations

import numpy as np

from . import metrics
from .reference import load_series

BUCHNER_P1 = "dam_break_pressure/trixiparticles_buchner2002_P1.csv"


# The three digitisations of Buchner's P1 record (taichi_sph/reference/PROVENANCE.md); the
# first is the one every error is read against.
P1_DIGITISATIONS = (BUCHNER_P1, "dam_break_pressure/pysph_buchner2002_P1.csv",
                    "dam_break_pressure/jaxsph_buchner2002_P1.csv")


# Marrone et al. (2011)'s own δ-SPH records (a published simulation, stored with the
# experiment), judged by the metrics our runs are judged by: the bar a δ-SPH code reaches.
MARRONE = {"P1": "dam_break_pressure/trixiparticles_marrone2011_deltaSPH_P1_sim.csv",
           "P2": "dam_break_pressure/trixiparticles_marrone2011_deltaSPH_P2_sim.csv"}


MARRONE_RUNS = (("h40", 40), ("h80", 80), ("h320", 320))   # their columns: H/Δx


EXPERIMENT = {"P1": BUCHNER_P1,
              "P2": "dam_break_pressure/trixiparticles_buchner2002_P2.csv"}


# De Courcy et al. (2024)'s simulated point sensors, judged against the P1 record: where on
# the wall a point reads what the record shows.
DE_COURCY = {"point 60 mm": ("dam_break_pressure/trixiparticles_decourcy2024_P3_sim.csv", "P3"),
             "point 160 mm": ("dam_break_pressure/trixiparticles_decourcy2024_P4_sim.csv", "P4")}


# The wall points compared with De Courcy et al. (2024)'s simulation (configs/dam_break.toml).
WALL_POINTS = ("wall_6mm", "wall_30mm", "wall_60mm", "wall_160mm")


def record(relative: str, x: str | None = None, y: str | None = None
            ) -> tuple[np.ndarray, np.ndarray]:
    """A stored record (T, P) sorted by T, the first of any repeated T kept (stored records
    may hold repeated or unsorted T)."""
    T, P = load_series(relative, x, y)
    order = np.argsort(T, kind="stable")
    T, P = T[order], P[order]
    keep = np.concatenate([[True], np.diff(T) > 0])
    return T[keep], P[keep]


def judged(relative: str, x: str, y: str, probe: str, filter_T: float) -> dict:
    """compare_pressure of a stored simulated record against the experiment, after the
    same running mean our runs get."""
    T, P = record(relative, x, y)
    ref_T, ref_P = load_series(EXPERIMENT[probe])
    return metrics.compare_pressure(T, metrics.running_mean(T, P, filter_T), ref_T, ref_P,
                                    sim_P_unfiltered=P)


def peer_rows(filter_T: float = 0.1) -> list[dict]:
    """Marrone's records per resolution (sensors P1, P2) and De Courcy's point sensors (P1
    record only), judged as our runs are."""
    rows = [{"case": f"Marrone et al. 2011 δ-SPH, H/dx={n}",
             "probes": {probe: judged(MARRONE[probe], "time", column, probe, filter_T)
                        for probe in ("P1", "P2")}}
            for column, n in MARRONE_RUNS]
    rows += [{"case": f"De Courcy et al. 2024, {label}",
              "probes": {"P1": judged(path, "time", column, "P1", filter_T)}}
             for label, (path, column) in DE_COURCY.items()]
    return rows


# TrixiParticles.jl's own records of this dam break (reference/dam_break_peers/), scored at
# the wall points against De Courcy et al. (2024) by the same code as our runs.
TRIXI_RUNS = tuple((scheme, n) for scheme in ("wcsph", "edac") for n in (40, 80, 400))


def trixi_label(scheme: str, n: int) -> str:
    return f"TrixiParticles.jl {scheme.upper()}, H/dx={n}"


def trixi_rows(cfg) -> list[dict]:
    """The peer's records at each wall point, judged against each point's reference in
    ``cfg`` (configs/dam_break.toml: De Courcy et al. 2024, T 2.6–5.8) after the same
    running mean as our runs, and its front."""
    filter_T = cfg.validation.pressure_filter_T
    refs = {r.probe: r for r in cfg.validation.probes
            if r.probe in WALL_POINTS and r.key == r.probe}
    rows = []
    for scheme, n in TRIXI_RUNS:
        relative = f"dam_break_peers/trixiparticles_{scheme}_Hdx{n}.csv"
        judged = {}
        for point, ref in refs.items():
            T, P = record(relative, None, "P_" + point.removeprefix("wall_"))
            ref_T, ref_P = load_series(ref.reference)
            judged[point] = metrics.compare_pressure(
                T, metrics.running_mean(T, P, filter_T), ref_T, ref_P, sim_P_unfiltered=P,
                rmse_interval=tuple(ref.rmse_interval))
        T, X = record(relative, None, "front_x_over_H")
        rows.append({"case": trixi_label(scheme, n), "n": n, "probes": judged,
                     "front_at_T2": float(np.interp(2.0, T, X))})
    return rows


def reference_spread(cfg) -> dict[str, dict[str, float]]:
    """How far apart the converged simulations of this flow are at each wall point: E34 RMSE
    over the points' interval (T 2.6–5.8) between De Courcy et al. (2024) and the peer's
    H/Δx = 400 records (after the running mean our runs get), and between those two records.
    Below this, an RMSE against De Courcy cannot rank two runs (``cfg``: the dam break's
    config, whose [validation] names the points' references)."""
    filter_T = cfg.validation.pressure_filter_T
    refs = {r.probe: r for r in cfg.validation.probes
            if r.probe in WALL_POINTS and r.key == r.probe}
    out = {}
    for point, ref in refs.items():
        records = {}
        for scheme in ("wcsph", "edac"):
            T, P = record(f"dam_break_peers/trixiparticles_{scheme}_Hdx400.csv", None,
                           "P_" + point.removeprefix("wall_"))
            records[scheme] = (T, metrics.running_mean(T, P, filter_T))
        interval = tuple(ref.rmse_interval)
        de_courcy = load_series(ref.reference)
        out[point] = {
            f"De Courcy – {s.upper()} 400": metrics.compare_pressure(
                *records[s], *de_courcy, rmse_interval=interval)["rmse_window"]
            for s in records}
        out[point]["WCSPH 400 – EDAC 400"] = metrics.compare_pressure(
            *records["wcsph"], *records["edac"], rmse_interval=interval)["rmse_window"]
    return out


def experiment_bands() -> dict[str, tuple[float, float]]:
    """What Buchner's record itself pins each P1 measure to, as an error against the
    reference digitisation: for the impact, from the earliest digitised sample before any
    digitisation's first P >= 0.1 to the latest sample at or after it (the digitisations sample
    the rise 0.02–0.04 apart, so the crossing lies somewhere between); for the first peak,
    the plateau and the RMSE, the other digitisations read as if they were simulations."""
    ref_T, ref_P = record(BUCHNER_P1)
    ref_impact = metrics.pressure_metrics(ref_T, ref_P)["impact_time"]
    before, after = [], []
    readings = {"first_peak_error": [0.0], "plateau_error": [0.0], "rmse_window": [0.0]}
    for relative in P1_DIGITISATIONS:
        T, P = record(relative)
        i = int(np.flatnonzero((T >= metrics.PEAK_WINDOW_T[0])
                               & (P >= metrics.IMPACT_THRESHOLD))[0])
        before.append(T[i - 1])
        after.append(T[i])
        judged = metrics.compare_pressure(T, P, ref_T, ref_P)
        for key in readings:
            readings[key].append(judged[key])
    bands = {key: (min(v), max(v)) for key, v in readings.items()}
    bands["impact_time_error"] = (min(before) - ref_impact, max(after) - ref_impact)
    return bands
