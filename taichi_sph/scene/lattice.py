"""Regular lattices that tile rectangles with particles."""
from __future__ import annotations


import numpy as np

from ..config.geometry import lattice_counts  # noqa: F401 (the lattice's own count)


def fill_box(lo, hi, dx: float) -> tuple[np.ndarray, float]:
    """Tile the box [lo, hi] with cell-centred points about Δx apart.

    Each axis gets n = round(extent/Δx) (at least 1) points spaced extent/n, so the
    particles' areas add up to the box's area exactly even when the extent is not
    a multiple of Δx (the Buchner tank is 3.22 m long). Returns (points (N, 2),
    area per particle).
    """
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    extent = hi - lo
    counts = np.array([int(c) for c in lattice_counts(extent, dx)], dtype=np.int64)
    spacing = extent / counts
    axes = [lo[k] + (np.arange(counts[k]) + 0.5) * spacing[k] for k in range(2)]
    gx, gy = np.meshgrid(axes[0], axes[1], indexing="xy")
    points = np.column_stack([gx.ravel(), gy.ravel()])
    return points, float(spacing[0] * spacing[1])
