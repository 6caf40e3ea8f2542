"""Scalar measures that compare simulated histories with the reference data (numpy only).

Wall pressure is judged by the features an experimentalist reads off Buchner's P1 record (impact
time, first peak, the quasi-static plateau before the second impact) and by a pointwise RMSE;
the dam-break front by its RMSE against Martin & Moyce. All inputs are dimensionless:
T = t sqrt(g/H), P = p/(ρ g H) for pressure; T = t sqrt(2g/a), Z = x/a for the front.
"""

import math

import numpy as np
from numpy.typing import ArrayLike

from ..config.schema import RMSE_INTERVAL_T  # noqa: F401 (the metrics' default)


def _series(t: ArrayLike, y: ArrayLike, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Two equally long, finite 1-D float arrays, or ValueError naming the series."""
    t_arr = np.asarray(t, dtype=float)
    y_arr = np.asarray(y, dtype=float)
    if t_arr.ndim != 1 or t_arr.shape != y_arr.shape:
        raise ValueError(
            f"{name}: need two 1-D arrays of equal length, got {t_arr.shape} and {y_arr.shape}"
        )
    if not (np.all(np.isfinite(t_arr)) and np.all(np.isfinite(y_arr))):
        raise ValueError(f"{name}: contains non-finite values")
    return t_arr, y_arr


def _sorted_by_time(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The series reordered by increasing time; ties keep their stored order."""
    order = np.argsort(t, kind="stable")
    return t[order], y[order]


def _require_increasing(t: np.ndarray, name: str) -> None:
    """ValueError unless the time samples of a simulated series strictly increase."""
    if np.any(np.diff(t) <= 0.0):
        raise ValueError(f"{name} must be strictly increasing (a simulated time history)")


def _relative_error(value: float, reference: float) -> float:
    """(value - reference)/reference, NaN where the reference is zero or undefined."""
    if reference == 0.0 or not math.isfinite(reference):
        return math.nan
    return (value - reference) / reference


def rmse(y: ArrayLike, y_ref: ArrayLike) -> float:
    """Root-mean-square error, MODEL.md E34: sqrt((1/N) Σ (y_i - y_ref,i)²).

    NaN for empty input, so that a comparison with no overlapping points cannot pass as perfect.
    """
    y_arr = np.asarray(y, dtype=float)
    ref_arr = np.asarray(y_ref, dtype=float)
    if y_arr.shape != ref_arr.shape:
        raise ValueError(f"rmse: shapes differ, {y_arr.shape} and {ref_arr.shape}")
    if y_arr.size == 0:
        return math.nan
    return float(np.sqrt(np.mean((y_arr - ref_arr) ** 2)))


# pressure_metrics' windows (in T) and impact threshold (in P), as the dam break reads them
PLATEAU_T = (3.5, 4.5)
IMPACT_THRESHOLD = 0.1
PEAK_WINDOW_T = (2.0, 3.5)


def pressure_metrics(
    T: ArrayLike,
    P: ArrayLike,
    plateau: tuple[float, float] = PLATEAU_T,
    impact_threshold: float = IMPACT_THRESHOLD,
    peak_window: tuple[float, float] = PEAK_WINDOW_T,
) -> dict[str, float]:
    """Features of a normalised wall-pressure history P(T), T = t sqrt(g/H), P = p/(ρ g H).

    The samples are first sorted by T (stable), so scattered digitisations and simulated
    histories are treated alike. Windows are closed intervals.

    - ``impact_time``: the first T at or after ``peak_window[0]`` where P >= ``impact_threshold``,
      linearly interpolated with the sample before it when that one lies below the threshold;
      NaN if P never reaches it. The search starts at the peak window because the impact is what
      opens the first peak, and because pre-impact values are noise: pysph's P1 digitisation
      scatters up to |P| = 0.16 for T < 2.4, which would otherwise put the "impact" at T = 0.55.
    - ``first_peak``, ``first_peak_time``: the largest P among the samples inside ``peak_window``
      and its T (the earliest one on ties); NaN if the window holds no sample.
    - ``plateau_mean``, ``plateau_std``: time-weighted mean and standard deviation of P over the
      samples inside ``plateau``, by the trapezoidal rule between the first and last of them:
      mean = ∫P dT / ΔT, std = sqrt(∫(P - mean)² dT / ΔT). With one sample, or samples all at one
      T, the plain mean and standard deviation; NaN if the window holds no sample.
    """
    t, p = _sorted_by_time(*_series(T, P, "pressure history"))

    after_start = np.flatnonzero((t >= peak_window[0]) & (p >= impact_threshold))
    if after_start.size == 0:
        impact_time = math.nan
    else:
        i = after_start[0]
        if i == 0 or p[i - 1] >= impact_threshold:
            impact_time = float(t[i])
        else:
            fraction = (impact_threshold - p[i - 1]) / (p[i] - p[i - 1])
            impact_time = float(t[i - 1] + fraction * (t[i] - t[i - 1]))

    in_peak = (t >= peak_window[0]) & (t <= peak_window[1])
    if np.any(in_peak):
        k = int(np.argmax(p[in_peak]))
        first_peak, first_peak_time = float(p[in_peak][k]), float(t[in_peak][k])
    else:
        first_peak = first_peak_time = math.nan

    in_plateau = (t >= plateau[0]) & (t <= plateau[1])
    t_pl, p_pl = t[in_plateau], p[in_plateau]
    span = float(t_pl[-1] - t_pl[0]) if t_pl.size else 0.0
    if t_pl.size == 0:
        plateau_mean = plateau_std = math.nan
    elif span == 0.0:
        plateau_mean, plateau_std = float(np.mean(p_pl)), float(np.std(p_pl))
    else:
        plateau_mean = float(np.trapezoid(p_pl, t_pl) / span)
        plateau_std = float(np.sqrt(np.trapezoid((p_pl - plateau_mean) ** 2, t_pl) / span))

    return {
        "impact_time": impact_time,
        "first_peak": first_peak,
        "first_peak_time": first_peak_time,
        "plateau_mean": plateau_mean,
        "plateau_std": plateau_std,
    }


def running_mean(t: ArrayLike, y: ArrayLike, width: float) -> np.ndarray:
    """Centred running mean of y(t) over a window of ``width`` in t, time-weighted.

    Computed from the cumulative trapezoid integral Y of y: (Y(t + w/2) - Y(t - w/2)) / w, the
    window shrinking at the ends of the record. ``t`` must strictly increase. A width of 0
    returns y unchanged. Used to take the acoustic ringing of a weakly compressible model
    (period about 2H/c_f0) out of a simulated pressure record before it is compared with a
    measured one, whose sensor and sampling do not resolve it.
    """
    t_arr, y_arr = _series(t, y, "running_mean input")
    if width <= 0.0 or t_arr.size < 2:
        return y_arr.copy()
    _require_increasing(t_arr, "t")
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (y_arr[1:] + y_arr[:-1]) * np.diff(t_arr))])
    lo = np.clip(t_arr - 0.5 * width, t_arr[0], t_arr[-1])
    hi = np.clip(t_arr + 0.5 * width, t_arr[0], t_arr[-1])
    span = hi - lo
    area = np.interp(hi, t_arr, integral) - np.interp(lo, t_arr, integral)
    return np.where(span > 0, area / np.where(span > 0, span, 1.0), y_arr)




def compare_pressure(
    sim_T: ArrayLike,
    sim_P: ArrayLike,
    ref_T: ArrayLike,
    ref_P: ArrayLike,
    *,
    rmse_interval: tuple[float, float] = RMSE_INTERVAL_T,
    sim_P_unfiltered: ArrayLike | None = None,
    **metric_kw: float | tuple[float, float],
) -> dict[str, float | int | dict[str, float]]:
    """Compare a simulated wall-pressure history with a reference one (both T, P normalised).

    ``metric_kw`` (plateau, impact_threshold, peak_window) go to :func:`pressure_metrics`, which
    is applied to both; ``sim_T`` must strictly increase, the reference may be scattered.
    ``sim_P`` may be a smoothed record (:func:`running_mean`); its unsmoothed values, given as
    ``sim_P_unfiltered`` on the same T, are then what the impact time is read from (their
    metrics are returned as ``sim_unfiltered``). A centred mean moves a sharp rise earlier
    by up to half its width, the more the higher the spike behind it (a jump to P = 5 read
    through ΔT = 0.1 crosses P = 0.1 at 0.048 before the jump), which would tie the impact's
    timing to the first peak's height.
    Returns the two metric dicts under ``sim`` and ``ref`` and:

    - ``impact_time_error`` = sim - ref (in units of sqrt(H/g));
    - ``first_peak_error`` = (sim - ref)/ref, ``plateau_error`` likewise on ``plateau_mean``
      (NaN where the reference value is zero or NaN);
    - ``rmse_window``: E34 RMSE of the simulation, linearly interpolated at the reference T
      points inside ``rmse_interval`` that also lie within the simulated T range, against the
      reference P there (the set of points, hence the value, does not depend on their order);
      ``rmse_n_points`` is how many points entered it.
    """
    sim = pressure_metrics(sim_T, sim_P, **metric_kw)
    ref = pressure_metrics(ref_T, ref_P, **metric_kw)
    extra = {}
    if sim_P_unfiltered is not None:
        extra["sim_unfiltered"] = pressure_metrics(sim_T, sim_P_unfiltered, **metric_kw)
        sim["impact_time"] = extra["sim_unfiltered"]["impact_time"]

    t_sim, p_sim = _series(sim_T, sim_P, "simulated pressure")
    _require_increasing(t_sim, "sim_T")
    t_ref, p_ref = _series(ref_T, ref_P, "reference pressure")
    used = (
        (t_ref >= rmse_interval[0])
        & (t_ref <= rmse_interval[1])
        & (t_ref >= t_sim[0])
        & (t_ref <= t_sim[-1])
    )
    return {
        "sim": sim,
        "ref": ref,
        "impact_time_error": sim["impact_time"] - ref["impact_time"],
        "first_peak_error": _relative_error(sim["first_peak"], ref["first_peak"]),
        "plateau_error": _relative_error(sim["plateau_mean"], ref["plateau_mean"]),
        "rmse_window": rmse(np.interp(t_ref[used], t_sim, p_sim), p_ref[used]),
        "rmse_n_points": int(np.count_nonzero(used)),
        **extra,
    }


def front_rmse(
    sim_T: ArrayLike, sim_Z: ArrayLike, ref_T: ArrayLike, ref_Z: ArrayLike
) -> dict[str, float | int]:
    """E34 RMSE of a simulated surge front Z(T) against measured points (Martin & Moyce axes).

    The simulation (``sim_T`` strictly increasing) is linearly interpolated at the reference T
    points within [sim_T[0], sim_T[-1]]; points outside are left out, not extrapolated. Returns
    ``rmse``, ``max_abs_error`` (largest |Z_sim - Z_ref|), ``n_points`` compared and
    ``T_max_compared`` (largest reference T compared); NaN values when no point overlaps.
    """
    t_sim, z_sim = _series(sim_T, sim_Z, "simulated front")
    _require_increasing(t_sim, "sim_T")
    t_ref, z_ref = _series(ref_T, ref_Z, "reference front")
    used = (t_ref >= t_sim[0]) & (t_ref <= t_sim[-1])
    error = np.interp(t_ref[used], t_sim, z_sim) - z_ref[used]
    n_points = int(error.size)
    return {
        "rmse": rmse(error, np.zeros_like(error)),
        "max_abs_error": float(np.max(np.abs(error))) if n_points else math.nan,
        "n_points": n_points,
        "T_max_compared": float(np.max(t_ref[used])) if n_points else math.nan,
    }


def slab_middle(x: ArrayLike, v: ArrayLike, p: ArrayLike, half_width: float,
                bottom_fraction: float = 0.125) -> dict[str, float]:
    """State of the middle of a slab of water sliding along a floor at y = 0 (the
    sliding-slab check of the free-slip wall): the particles within ``half_width`` of the
    median x, away from the slab's collapsing ends. Returns the mean height and pressure of
    their lowest ``bottom_fraction`` (the bottom row, for a slab eight rows deep), their
    largest height (the depth), and the mean x velocity of them all."""
    x_arr, v_arr, p_arr = (np.asarray(a, dtype=np.float64) for a in (x, v, p))
    middle = np.abs(x_arr[:, 0] - np.median(x_arr[:, 0])) < half_width
    if not np.any(middle):
        raise ValueError("slab_middle: no particle within half_width of the median x")
    y = x_arr[middle, 1]
    n_bottom = max(1, int(round(bottom_fraction * y.size)))
    bottom = np.argsort(y, kind="stable")[:n_bottom]
    return {"bottom_y": float(np.mean(y[bottom])),
            "bottom_p": float(np.mean(p_arr[middle][bottom])),
            "depth": float(np.max(y)),
            "speed_x": float(np.mean(v_arr[middle, 0]))}
