"""The cell-linked list against brute force, on random clouds reaching the domain edges."""
import numpy as np
import pytest


def _neighbour_counts(ti, points, lo, hi, support, deterministic):
    from taichi_sph.core.grid import Grid
    from taichi_sph.core.particles import ParticleSet

    grid = Grid(lo, hi, support)
    pset = ParticleSet("cloud", len(points), grid, deterministic)
    pset.add("x", ti.f64, (2,), state=True)
    pset.upload(x=points)
    pset.sort()
    counts = ti.field(ti.i32, shape=len(points))
    sums = ti.field(ti.f64, shape=len(points))
    support2 = support * support

    @ti.kernel
    def count(n: ti.i32):
        for i in range(n):
            xi = pset.x[i]
            cx, cy = grid.cell_coords(xi)
            c, s = 0, 0.0
            for dy in range(-grid.reach, grid.reach + 1):
                begin, end = pset.cells.row_range(cx, cy, dy)
                for j in range(begin, end):
                    r2 = (xi - pset.x[j]).norm_sqr()
                    if r2 < support2 and j != i:
                        c += 1
                        s += pset.id[j]
            counts[i] = c
            sums[i] = s

    count(len(points))
    # back to the cloud's own order, through the ids the sort carried along
    ids = pset.id.to_numpy()
    by_id_counts = np.empty(len(points), np.int64)
    by_id_sums = np.empty(len(points))
    by_id_counts[ids] = counts.to_numpy()
    by_id_sums[ids] = sums.to_numpy()
    sorted_x = pset.x.to_numpy()
    return by_id_counts, by_id_sums, sorted_x, pset


def _brute_force(points, support):
    d2 = np.sum((points[:, None, :] - points[None, :, :]) ** 2, axis=-1)
    near = (d2 < support * support) & ~np.eye(len(points), dtype=bool)
    return near.sum(axis=1), (near * np.arange(len(points))[None, :]).sum(axis=1)


@pytest.mark.parametrize("deterministic", [True, False])
def test_cell_list_finds_exactly_the_brute_force_neighbours(taichi_cpu_f64, deterministic):
    rng = np.random.default_rng(7)
    lo, hi, support = (-0.3, 0.1), (1.1, 0.9), 0.07
    inner = rng.uniform(lo, hi, size=(1500, 2))
    # particles exactly on the domain's edges and corners, where cells are clamped
    edges = np.array([[lo[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]], [hi[0], lo[1]],
                      [lo[0], 0.5], [hi[0], 0.5], [0.4, lo[1]], [0.4, hi[1]],
                      [hi[0] - 1e-9, hi[1] - 1e-9]])
    points = np.vstack([inner, edges, edges + [[0.01, 0.0]] * len(edges)])
    counts, sums, _, _ = _neighbour_counts(taichi_cpu_f64, points, lo, hi, support, deterministic)
    ref_counts, ref_sums = _brute_force(points, support)
    assert counts.sum() > 10 * len(points)          # the test actually has neighbours
    np.testing.assert_array_equal(counts, ref_counts)
    np.testing.assert_allclose(sums, ref_sums)


def test_particles_are_stored_in_cell_order(taichi_cpu_f64):
    rng = np.random.default_rng(3)
    lo, hi, support = (0.0, 0.0), (1.0, 0.5), 0.05
    points = rng.uniform(lo, hi, size=(800, 2))
    _, _, sorted_x, pset = _neighbour_counts(taichi_cpu_f64, points, lo, hi, support, True)
    grid = pset.cells.grid
    cx = np.clip(np.floor((sorted_x[:, 0] - lo[0]) / grid.cell_size), 0, grid.nx - 1)
    cy = np.clip(np.floor((sorted_x[:, 1] - lo[1]) / grid.cell_size), 0, grid.ny - 1)
    cell = (cy * grid.nx + cx).astype(int)
    assert np.all(np.diff(cell) >= 0)
    start = pset.cells.start.to_numpy()
    assert start[-1] == len(points)
    np.testing.assert_array_equal(np.bincount(cell, minlength=grid.num_cells), np.diff(start))
