"""Scour metrics of a jet on a bed, read off the soil particles of one frame (numpy only).

The bed's surface z_s(x) is a column scan of the soil (``interfaces.column_tops``, bins of
Δx, climbing gaps of up to STACK_GAP spacings). From it, against the initial bed level:

- the pit's largest depth, on each side of the jet's axis as well (its symmetry);
- the pit's width at the initial bed level: the run of bins around the deepest one whose
  surface lies more than half a spacing below that level, and how far it reaches to each
  side of the axis;
- the soil displaced: the pit's area below the initial level (m² per metre of depth) and
  the area heaped above it;
- the stress wave's front: the depth below the initial level of the deepest soil particle
  whose vertical stress departs from the geostatic -ρ_s g (top - y) by more than
  ``fraction`` of it.
"""
from __future__ import annotations

import numpy as np

from .interfaces import STACK_GAP, column_tops


def surface(x_soil: np.ndarray, dx: float, x_range: tuple[float, float]):
    """Bin centres and the bed's surface height in each (NaN where a bin holds no soil)."""
    n = max(1, int(round((x_range[1] - x_range[0]) / dx)))
    edges = np.linspace(x_range[0], x_range[1], n + 1)
    tops = column_tops(x_soil, np.ones(len(x_soil), bool), edges, dx, STACK_GAP * dx)
    return 0.5 * (edges[:-1] + edges[1:]), tops


def scour_metrics(x_soil: np.ndarray, sigma_yy: np.ndarray, dx: float, bed_top: float,
                  axis_x: float, x_range: tuple[float, float], rho_soil: float, g: float,
                  fraction: float = 0.1) -> dict:
    """The metrics of the module's docstring for one frame (lengths in m, areas in m²)."""
    centres, tops = surface(x_soil, dx, x_range)
    depth = bed_top - tops                                    # > 0 below the initial level
    below = np.nan_to_num(depth, nan=0.0)
    left, right = centres < axis_x, centres >= axis_x
    out = {"max_depth_m": float(max(below.max(), 0.0)),
           "left_depth_m": float(max(below[left].max(initial=0.0), 0.0)),
           "right_depth_m": float(max(below[right].max(initial=0.0), 0.0)),
           "pit_area_m2": float(np.sum(np.clip(below, 0.0, None)) * dx),
           "heap_area_m2": float(np.sum(np.clip(-below, 0.0, None)) * dx)}
    width = left_width = right_width = 0.0
    if out["max_depth_m"] > 0.5 * dx:
        deep = np.nan_to_num(depth, nan=np.inf) > 0.5 * dx     # an empty bin: the pit's
        k = int(np.argmax(below))
        lo, hi = k, k
        while lo > 0 and deep[lo - 1]:
            lo -= 1
        while hi < deep.size - 1 and deep[hi + 1]:
            hi += 1
        a, b = centres[lo] - 0.5 * dx, centres[hi] + 0.5 * dx
        width, left_width, right_width = b - a, max(axis_x - a, 0.0), max(b - axis_x, 0.0)
    out.update({"width_m": float(width), "left_width_m": float(left_width),
                "right_width_m": float(right_width)})
    geostatic = -rho_soil * g * (bed_top - x_soil[:, 1])
    departed = np.abs(sigma_yy - geostatic) > fraction * np.abs(geostatic)
    deepest = bed_top - x_soil[departed, 1] if departed.any() else np.zeros(0)
    out["stress_front_depth_m"] = float(deepest.max()) if deepest.size else 0.0
    return out
