"""The cell-linked list against brute force, on random clouds reaching the domain edges."""
import numpy as np
import pytest


def _neighbour_counts(ti, points, lo, hi, support, deterministic, cells_per_support=1):
    """Each point's neighbours within ``support`` (count, and the sum of their ids) by the
    solver's own neighbour loop (core/neighbours.py), in 2D or 3D."""
    from taichi_sph.core.grid import Grid
    from taichi_sph.core.neighbours import Neighbourhood
    from taichi_sph.core.particles import ParticleSet

    dim = points.shape[1]
    grid = Grid(lo, hi, support, cells_per_support)
    nbr = Neighbourhood(grid, "cubic_spline", 0.5 * support)
    pset = ParticleSet("cloud", len(points), grid, deterministic)
    pset.add("x", ti.f64, (dim,), state=True)
    pset.upload(x=points)
    pset.sort()
    counts = ti.field(ti.i32, shape=len(points))
    sums = ti.field(ti.f64, shape=len(points))
    Found = ti.types.struct(count=ti.i32, ids=ti.f64)

    @ti.func
    def visit(me: ti.template(), j, x_ij, r2, acc: ti.template()):
        acc.count += 1
        acc.ids += pset.id[j]

    @ti.kernel
    def count(n: ti.i32):
        for i in range(n):
            acc = Found(count=0, ids=0.0)
            nbr.for_each_neighbour(pset.x[i], pset, visit, acc, acc)
            counts[i] = acc.count
            sums[i] = acc.ids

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
    """As the neighbour loop counts: 0 < r, with pairs closer than 1e-6 h (where ∇W is
    0/0) left out."""
    d2 = np.sum((points[:, None, :] - points[None, :, :]) ** 2, axis=-1)
    near = (d2 < support * support) & (d2 > (1e-6 * 0.5 * support) ** 2)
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


@pytest.mark.parametrize("deterministic, cells", [(True, 1), (False, 1), (True, 2),
                                                  (False, 2)])
def test_cell_list_finds_exactly_the_brute_force_neighbours_in_3d(taichi_cpu_f64,
                                                                   deterministic, cells):
    """In 3D the loop culls the rows and cells the support cannot reach (cells of 2h, and of
    h as the solver takes them): it still finds every neighbour and no other."""
    rng = np.random.default_rng(11)
    lo, hi, support = (-0.2, 0.0, 0.1), (0.5, 0.3, 0.6), 0.09
    inner = rng.uniform(lo, hi, size=(1500, 3))
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    points = np.vstack([inner, corners, corners * 0.999])
    counts, sums, sorted_x, pset = _neighbour_counts(taichi_cpu_f64, points, lo, hi, support,
                                                     deterministic, cells)
    ref_counts, ref_sums = _brute_force(points, support)
    assert counts.sum() > 10 * len(points)
    np.testing.assert_array_equal(counts, ref_counts)
    np.testing.assert_allclose(sums, ref_sums)
    grid = pset.cells.grid
    c = np.clip(np.floor((sorted_x - np.array(lo)) / grid.cell_size), 0,
                np.array(grid.shape) - 1).astype(int)
    cell = (c[:, 2] * grid.shape[1] + c[:, 1]) * grid.shape[0] + c[:, 0]
    assert np.all(np.diff(cell) >= 0)          # stored in cell order, x fastest, then y, z


def test_a_large_grid_scanned_in_blocks_sorts_as_the_serial_scan(taichi_cpu_f64, monkeypatch):
    """A grid of PARALLEL_SCAN_CELLS cells or more is cleared and scanned in parallel
    blocks (a 3D tank's cells of h): the cell starts, the sorted order and each particle's
    neighbours are those of the serial scan."""
    from taichi_sph.core import grid as grid_module
    from taichi_sph.core.grid import PARALLEL_SCAN_CELLS, SCAN_BLOCK

    rng = np.random.default_rng(19)
    lo, hi, support = (0.0, 0.0, 0.0), (1.0, 0.7, 0.5), 0.02      # 350k cells of 0.01
    points = rng.uniform(lo, hi, size=(40000, 3))
    counts, sums, blocked_x, blocked = _neighbour_counts(taichi_cpu_f64, points, lo, hi,
                                                         support, True, 2)
    assert blocked.cells.scan_blocks > 0 and blocked.cells.buckets >= PARALLEL_SCAN_CELLS
    assert blocked.cells.buckets % SCAN_BLOCK != 0          # a last block part full
    monkeypatch.setattr(grid_module, "PARALLEL_SCAN_CELLS", 10 ** 12)
    serial_counts, serial_sums, serial_x, serial = _neighbour_counts(
        taichi_cpu_f64, points, lo, hi, support, True, 2)
    assert serial.cells.scan_blocks == 0
    np.testing.assert_array_equal(blocked.cells.start.to_numpy(), serial.cells.start.to_numpy())
    np.testing.assert_array_equal(blocked_x, serial_x)
    assert counts.sum() > len(points)
    np.testing.assert_array_equal(counts, serial_counts)
    np.testing.assert_array_equal(sums, serial_sums)


@pytest.mark.parametrize("dim, cells", [(2, 1), (3, 2)])
def test_any_within_reach_marks_the_cells_whose_block_holds_a_particle(taichi_cpu_f64, dim,
                                                                        cells):
    """CellList.any_within_reach (what lets water far from every wall skip its loop over
    the ghosts, GhostWalls.near): 1 exactly for the cells whose block of neighbour cells
    holds a particle of the set, here a few clusters in a larger grid."""
    import taichi as ti

    from taichi_sph.core.grid import Grid
    from taichi_sph.core.particles import ParticleSet

    rng = np.random.default_rng(23)
    lo, hi, support = (0.0,) * dim, (1.0, 0.8, 0.6)[:dim], 0.1
    centres = rng.uniform(lo, hi, size=(3, dim))
    points = np.vstack([c + rng.normal(scale=0.02, size=(20, dim)) for c in centres])
    points = np.clip(points, lo, np.array(hi) - 1e-9)
    grid = Grid(lo, hi, support, cells)
    pset = ParticleSet("cloud", len(points), grid, True)
    pset.add("x", ti.f64, (dim,), state=True)
    pset.upload(x=points)
    pset.sort()
    marked = ti.field(ti.i32, shape=grid.num_cells)

    @ti.kernel
    def mark():
        for c in range(grid.num_cells):
            marked[c] = pset.cells.any_within_reach(grid.cell_of_index(c))

    mark()
    occupied = np.floor((points - np.array(lo)) / grid.cell_size).astype(int)
    coords = np.stack(np.unravel_index(np.arange(grid.num_cells), grid.shape[::-1])[::-1], axis=1)
    expected = np.array([np.any(np.all(np.abs(occupied - c) <= grid.reach, axis=1))
                         for c in coords])
    assert 0 < expected.sum() < grid.num_cells           # some cells near, some far
    np.testing.assert_array_equal(marked.to_numpy() != 0, expected)
