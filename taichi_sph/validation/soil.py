"""Final-state measures of the soil-collapse case against Bui et al. 2008 (numpy only).

The case: a column of cohesionless soil, 0.2 m long and 0.1 m high, stands against a fixed back
wall at x = ``origin_x`` on a floor at y = 0 and collapses towards +x. Bui et al. measured the
final free surface (23 points, from the wall to the run-out toe at x = 0.442 m) and the failure
line, the boundary of the non-deforming wedge of soil next to the back-bottom corner that never
moved (9 points, from about (0.02, 0.099) down to (0.18, 0), some 32° to the horizontal). Both are
headerless ``x,y`` files in metres, x from the back wall, read by
:func:`~taichi_sph.validation.reference.load_points`; :func:`load_bui2008` returns them as
(N, 2) arrays.

A simulated frame gives per particle its position ``x`` (N, 2) and its accumulated plastic
strain (>= 0, zero where a particle never yielded). Only soil particles should be passed: wall
particles would be read as soil. Every measure works on the same bins: the x range from
``origin_x`` is cut into bins of width Δx, bin k being ``origin_x + k Δx <= x < origin_x +
(k + 1) Δx``, and heights come from the column scan of
:func:`~taichi_sph.validation.interfaces.column_tops` (the top of the gap-free particle stack
climbed from the lowest particle of a bin, with vertical gaps up to STACK_GAP = 4Δx, plus
Δx/2). Particles
left of ``origin_x`` are ignored.

- :func:`surface_profile`, the free surface: the column tops of all particles per bin; detached
  grains above the body do not count, and an empty bin is NaN.
- :func:`runout_toe`, the run-out toe: the right edge of the last bin of the run of non-empty
  bins that starts at the back wall (bin 0). The run ends at the first empty bin, so grains
  flung ahead past an empty bin do not count. The toe is therefore resolved to one bin, Δx.
- :func:`failure_line`, the top of the wedge that never yielded: per bin, the column top of
  the particles whose plastic strain is <= ``threshold``, counted only when that stack stands
  on the floor (its lowest particle centre at most 2Δx above y = 0, the stacking gap), so a
  rigid clump riding on a sheared layer is not mistaken for the wedge. Bins without such a
  stack are NaN.
- :func:`compare_soil_collapse` reduces a frame to numbers against the two reference lines:
  the E34 RMSE and largest error of the surface height at the reference x, the toe and its
  error, and the RMSE and mean point-to-polyline distance of the failure line.
"""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from .interfaces import STACK_GAP, column_tops, interpolate_profile
from .metrics import rmse
from .reference import load_points

COLUMN_LENGTH = 0.2     # m, initial soil column of Bui et al. 2008
COLUMN_HEIGHT = 0.1     # m

BUI2008_SURFACE = "soil_collapse_bui2008/bui2008_exp_final_surface.csv"
BUI2008_FAILURE_LINE = "soil_collapse_bui2008/bui2008_exp_failure_line.csv"

RefPoints = ArrayLike | tuple[ArrayLike, ArrayLike]



def load_bui2008() -> tuple[np.ndarray, np.ndarray]:
    """Bui et al. 2008's measured final surface (23 points, x increasing) and failure line
    (9 points) as (N, 2) arrays of (x, y) in metres, rows as stored in the files."""
    return (np.column_stack(load_points(BUI2008_SURFACE)),
            np.column_stack(load_points(BUI2008_FAILURE_LINE)))


def _reference_points(ref: RefPoints, name: str) -> np.ndarray:
    """Reference points as a finite (N, 2) float array. A tuple of two 1-D arrays is read as
    (x, y), as :func:`load_points` returns them; anything else must be an (N, 2) array."""
    if isinstance(ref, tuple) and len(ref) == 2:
        pts = np.column_stack([np.asarray(ref[0], dtype=float), np.asarray(ref[1], dtype=float)])
    else:
        pts = np.asarray(ref, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"{name}: need (N, 2) points or a pair (x, y), got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise ValueError(f"{name}: contains non-finite values")
    return pts


def _positions(x: ArrayLike) -> np.ndarray:
    """Particle positions as an (N, 2) float array."""
    pts = np.asarray(x, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"particle positions must have shape (N, 2), got {pts.shape}")
    return pts


def _edges(x: np.ndarray, dx: float, x_max: float | None, origin_x: float) -> np.ndarray:
    """Bin edges ``origin_x + k Δx`` up to ``x_max``, or, by default, up to the bin holding the
    right-most particle; at least one bin."""
    if dx <= 0.0:
        raise ValueError(f"dx must be positive, got {dx}")
    if x_max is not None:
        n_bins = int(np.ceil((x_max - origin_x) / dx - 1e-9))
    elif x.size:
        n_bins = int(np.floor((float(np.max(x[:, 0])) - origin_x) / dx)) + 1
    else:
        n_bins = 1
    return origin_x + dx * np.arange(max(n_bins, 1) + 1)


def surface_profile(x: ArrayLike, dx: float, x_max: float | None = None,
                    origin_x: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The free surface on bins of width Δx from ``origin_x`` (up to ``x_max``, by default up
    to the bin of the right-most particle): the column top of all particles in each bin.

    Returns (bin centres, heights), heights NaN where a bin holds no particle.
    """
    pts = _positions(x)
    edges = _edges(pts, dx, x_max, origin_x)
    heights = column_tops(pts, np.ones(len(pts), bool), edges, dx, max_gap=STACK_GAP * dx)
    return 0.5 * (edges[1:] + edges[:-1]), heights


def _run_length(heights: np.ndarray) -> int:
    """Number of non-empty bins in the run that starts at bin 0."""
    empty = np.flatnonzero(np.isnan(heights))
    return int(empty[0]) if empty.size else int(heights.size)


def runout_toe(x: ArrayLike, dx: float, origin_x: float = 0.0) -> float:
    """The run-out toe: the right edge ``origin_x + n Δx`` of the last of the n non-empty bins
    of width Δx that follow each other from the back wall (bin 0).

    The run stops at the first empty bin, so particles flung ahead past a gap do not move the
    toe; the toe is resolved to one bin. NaN when the bin at the wall is empty.
    """
    _, heights = surface_profile(x, dx, origin_x=origin_x)
    n = _run_length(heights)
    return origin_x + n * dx if n else math.nan


RUNOUT_FRACTIONS = (0.95, 0.99)   # the run-out is read where these fractions of the soil lie


def runout_quantiles(x: ArrayLike, fractions=RUNOUT_FRACTIONS) -> list[float]:
    """The run-out as mass quantiles: the x left of which these fractions of the particles
    (of equal mass) lie. Unlike the toe, a sheet one particle thick that slides on ahead, or
    a gap in it, moves these only by the little mass it holds."""
    return [float(np.quantile(_positions(x)[:, 0], f)) for f in fractions]


def reference_runout_quantiles(surface_ref: RefPoints, fractions=RUNOUT_FRACTIONS) -> list[float]:
    """The same quantiles of a measured surface: the x left of which these fractions of the
    area under it (trapezoids between its points, from its first point to its last) lie."""
    surf = _reference_points(surface_ref, "surface_ref")
    if len(surf) < 2:
        return [math.nan for _ in fractions]
    area = np.concatenate([[0.0], np.cumsum(0.5 * (surf[1:, 1] + surf[:-1, 1])
                                            * np.diff(surf[:, 0]))])
    return [float(np.interp(f * area[-1], area, surf[:, 0])) for f in fractions]


def failure_line(x: ArrayLike, plastic_strain: ArrayLike, dx: float, threshold: float,
                 origin_x: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The top of the wedge that never yielded, on the bins of :func:`surface_profile`.

    Per bin, the column top of the particles whose accumulated plastic strain is <=
    ``threshold``, climbed from the lowest of them, where that one's centre lies at most 2Δx
    (the stacking gap) above the floor y = 0; NaN elsewhere. Returns (bin centres, heights).
    """
    pts = _positions(x)
    strain = np.asarray(plastic_strain, dtype=float)
    if strain.shape != (len(pts),):
        raise ValueError(f"plastic_strain must have shape ({len(pts)},), got {strain.shape}")
    edges = _edges(pts, dx, None, origin_x)
    rigid = strain <= threshold
    heights = column_tops(pts, rigid, edges, dx, max_gap=STACK_GAP * dx)
    # Lowest non-yielded particle per bin: the stack must stand on the floor.
    k = np.searchsorted(edges, pts[rigid, 0], side="right") - 1
    inside = (k >= 0) & (k < heights.size)
    lowest = np.full(heights.size, np.inf)
    np.minimum.at(lowest, k[inside], pts[rigid, 1][inside])
    heights[lowest > 2.0 * dx] = np.nan
    return 0.5 * (edges[1:] + edges[:-1]), heights


def _polyline_distance(points: np.ndarray, centres: np.ndarray, heights: np.ndarray
                       ) -> np.ndarray:
    """Shortest distance of each point to the polyline through (centre, height) of the
    non-empty bins, drawn only between neighbouring non-empty bins (an empty bin breaks it; a
    lone non-empty bin is a point). Infinite when no bin carries a height."""
    good = ~np.isnan(heights)
    if not np.any(good):
        return np.full(len(points), np.inf)
    joined = good[:-1] & good[1:]
    starts = np.column_stack([centres[:-1][joined], heights[:-1][joined]])
    ends = np.column_stack([centres[1:][joined], heights[1:][joined]])
    lone = good & ~np.r_[False, joined] & ~np.r_[joined, False]
    singles = np.column_stack([centres[lone], heights[lone]])
    a = np.concatenate([starts, singles])
    b = np.concatenate([ends, singles])
    ab = b - a                                            # (S, 2)
    ap = points[:, None, :] - a[None, :, :]               # (P, S, 2)
    length2 = np.sum(ab ** 2, axis=1)
    t = np.where(length2 > 0, np.sum(ap * ab, axis=2) / np.where(length2 > 0, length2, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    nearest = a[None, :, :] + t[:, :, None] * ab[None, :, :]
    return np.min(np.linalg.norm(points[:, None, :] - nearest, axis=2), axis=1)


def compare_soil_collapse(x: ArrayLike, plastic_strain: ArrayLike, dx: float,
                          surface_ref: RefPoints, failure_ref: RefPoints, *,
                          plastic_threshold: float, origin_x: float = 0.0
                          ) -> dict[str, float | int]:
    """Compare a final soil-collapse frame with the measured surface and failure line.

    ``surface_ref`` and ``failure_ref`` are (N, 2) arrays or (x, y) pairs in metres with x
    from the back wall (:func:`load_bui2008`). Returns a dict of plain floats and ints:

    - ``surface_rmse_m``, ``surface_max_abs_error_m``: E34 RMSE and largest |error| of the
      simulated surface height at the ``surface_points`` reference x (all of them). The
      simulated height there is linear interpolation between the bin centres of
      :func:`surface_profile` over the run of bins from the wall to the toe (held at the end
      values between a centre and the run's outer edges); a reference point outside that
      extent, beyond the toe, counts as simulated height 0 because there is no soil there, so a
      run-out that falls short is penalised.
    - ``toe_x_m``: :func:`runout_toe`; ``toe_reference_x_m``: the largest x of the reference
      surface (its last point); ``toe_error_m`` = sim - ref.
    - ``runout_x95_m``, ``runout_x99_m`` (:func:`runout_quantiles`), against the same
      quantiles of the area under the measured surface (``..._reference_m``) and their
      ``..._error_m``; ``front_x_m``, the farthest particle plus Δx/2.
    - ``failure_line_rmse_m``: E34 RMSE of the :func:`failure_line` height (non-yielded:
      plastic strain <= ``plastic_threshold``), linearly interpolated between the two bin
      centres bracketing each reference point, at the ``failure_line_points`` reference points
      where both bins hold a non-yielded stack on the floor; the others are left out (NaN when
      none is compared).
    - ``failure_line_mean_distance_m``: the mean over all failure-line reference points of
      their shortest distance to the simulated failure polyline (segments between neighbouring
      non-empty bins); this one also sees a wedge that is too short or too long. NaN when the
      simulation has no non-yielded stack.
    - ``plastic_threshold``: the threshold used.
    """
    pts = _positions(x)
    surf = _reference_points(surface_ref, "surface_ref")
    fail = _reference_points(failure_ref, "failure_ref")

    centres, heights = surface_profile(pts, dx, origin_x=origin_x)
    n_run = _run_length(heights)
    toe = origin_x + n_run * dx if n_run else math.nan
    if n_run:
        within = (surf[:, 0] >= origin_x) & (surf[:, 0] <= toe)
        sim_surface = np.where(
            within, np.interp(surf[:, 0], centres[:n_run], heights[:n_run]), 0.0)
    else:
        sim_surface = np.zeros(len(surf))
    surface_error = sim_surface - surf[:, 1]

    f_centres, f_heights = failure_line(pts, plastic_strain, dx, plastic_threshold, origin_x)
    sim_failure = interpolate_profile(fail[:, 0], f_centres, f_heights, dx)
    compared = ~np.isnan(sim_failure)
    distance = _polyline_distance(fail, f_centres, f_heights)

    toe_ref = float(np.max(surf[:, 0])) if len(surf) else math.nan
    runout = dict(zip(("95", "99"), runout_quantiles(pts)))
    runout_ref = dict(zip(("95", "99"), reference_runout_quantiles(surf)))
    return {
        **{f"runout_x{q}_m": runout[q] for q in runout},
        **{f"runout_x{q}_reference_m": runout_ref[q] for q in runout_ref},
        **{f"runout_x{q}_error_m": runout[q] - runout_ref[q] for q in runout},
        "front_x_m": float(np.max(pts[:, 0]) + 0.5 * dx) if len(pts) else math.nan,
        "surface_rmse_m": rmse(sim_surface, surf[:, 1]),
        "surface_max_abs_error_m": (float(np.max(np.abs(surface_error))) if len(surf)
                                    else math.nan),
        "surface_points": int(len(surf)),
        "toe_x_m": float(toe),
        "toe_reference_x_m": toe_ref,
        "toe_error_m": float(toe - toe_ref),
        "failure_line_rmse_m": rmse(sim_failure[compared], fail[compared, 1]),
        "failure_line_mean_distance_m": (float(np.mean(distance))
                                         if len(fail) and np.all(np.isfinite(distance))
                                         else math.nan),
        "failure_line_points": int(np.count_nonzero(compared)),
        "plastic_threshold": float(plastic_threshold),
    }


def stress_roughness(x: ArrayLike, sigma_yy: ArrayLike, radius: float, scale: float,
                     full_fraction: float = 0.8, chunk: int = 2048) -> dict[str, float | int]:
    """Particle-scale noise of the vertical stress: the RMS over particles of σ_yy,i less the
    mean of σ_yy over the particles within ``radius`` of it (itself included), over
    ``scale`` (ρ g H). A smooth field, linear across a neighbourhood, gives 0 wherever the
    neighbourhood is whole, so only particles with at least ``full_fraction`` of the largest
    neighbour count are measured (the free surface and walls truncate the others'). The
    measure the paper's figure 6 reads by eye: what the stress diffusion (E24–E27) smooths.
    Brute force in chunks of ``chunk`` particles (numpy only). Returns the RMS, the 95th
    percentile of the absolute departure and the particles measured."""
    pts = _positions(x)
    s = np.asarray(sigma_yy, dtype=float)
    means = np.empty(len(pts))
    counts = np.empty(len(pts), dtype=int)
    r2 = radius * radius
    for start in range(0, len(pts), chunk):
        block = pts[start:start + chunk]
        near = np.sum((block[:, None, :] - pts[None, :, :]) ** 2, axis=2) < r2
        counts[start:start + chunk] = near.sum(axis=1)
        means[start:start + chunk] = (near @ s) / counts[start:start + chunk]
    whole = counts >= full_fraction * counts.max()
    departure = (s - means)[whole] / scale
    return {"rms": float(np.sqrt(np.mean(departure ** 2))),
            "p95": float(np.percentile(np.abs(departure), 95)),
            "particles": int(np.count_nonzero(whole))}
