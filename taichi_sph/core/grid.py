"""Cell-linked neighbour search: a uniform grid of cells (side 2h by default), counting sort.

Each particle set keeps its particles *stored in cell order*: after ``CellList.build``
the set moves its state to the sorted slots (``ParticleSet.sort``), so that the
particles of one cell, and of a whole row of three neighbouring cells, are
contiguous in memory. A neighbour loop then visits one contiguous index range
per row of cells (DualSPHysics' layout): no neighbour list is stored at all.

The build is O(N + cells): count particles per cell, an exclusive scan of the
counts, then each particle's slot = start of its cell + its rank in the cell. On
the CPU the rank pass runs serially so that the order (and so every sum) is the
same from run to run; on GPUs it uses atomics. ``ti.algorithms.PrefixSumExecutor``
does not run on the CPU backend, so the scan is a serial loop (cells number in the
tens of thousands here: microseconds).
"""

import math

import taichi as ti


@ti.data_oriented
class Grid:
    """Geometry of the cell grid shared by all particle sets of a scene."""

    def __init__(self, lo, hi, support: float, cells_per_support: int = 1):
        self.lo = (float(lo[0]), float(lo[1]))
        self.reach = int(cells_per_support)          # neighbour cells on each side
        self.cell_size = float(support) / self.reach
        self.nx = max(1, math.ceil((hi[0] - lo[0]) / self.cell_size))
        self.ny = max(1, math.ceil((hi[1] - lo[1]) / self.cell_size))
        self.num_cells = self.nx * self.ny

    @ti.func
    def cell_coords(self, x):
        """Integer cell of a position, clamped into the grid (a particle outside the
        domain is caught by the integrator's checks, not by a crash here)."""
        cx = ti.cast(ti.floor((x[0] - self.lo[0]) / self.cell_size), ti.i32)
        cy = ti.cast(ti.floor((x[1] - self.lo[1]) / self.cell_size), ti.i32)
        return ti.math.clamp(cx, 0, self.nx - 1), ti.math.clamp(cy, 0, self.ny - 1)


@ti.data_oriented
class CellList:
    """Cell ranges of one particle set: particles of cell c are slots
    ``start[c] .. start[c+1]-1`` once the set is reordered."""

    def __init__(self, grid: Grid, capacity: int, deterministic: bool, with_dead: bool = False):
        self.grid = grid
        self.deterministic = deterministic
        # with_dead: particles marked dead (kind < 0) go to a bucket past the last cell, so
        # that the sort puts them after every live one (start[num_cells] live in all)
        self.with_dead = with_dead
        self.buckets = grid.num_cells + (1 if with_dead else 0)
        self.count = ti.field(ti.i32, shape=self.buckets)
        self.start = ti.field(ti.i32, shape=self.buckets + 1)
        self.cell = ti.field(ti.i32, shape=max(capacity, 1))
        self.rank = ti.field(ti.i32, shape=max(capacity, 1))

    @ti.func
    def bucket(self, x, kind):
        """The cell of a particle at x, or with_dead and kind < 0 (removed) the dead bucket."""
        cx, cy = self.grid.cell_coords(x)
        c = cy * self.grid.nx + cx
        if ti.static(self.with_dead):
            if kind < 0:
                c = self.grid.num_cells
        return c

    @ti.func
    def build(self, x: ti.template(), n, kind: ti.template(), go=1):
        """Counting sort by cell (inside the caller's kernel): fills ``start``, and each
        particle's cell and rank, from which ``slot(i)`` gives where it moves to; nothing
        where ``go`` is 0 (the list stays as it was). Counting and the scan run serially:
        they are cheap, and a parallel loop costs a thread-pool round trip (~0.1 ms on
        our 2-core machine) that would exceed their work. ``kind`` (read with_dead only:
        < 0 removed) is any per-particle field otherwise."""
        ti.loop_config(serialize=True)
        for c in range(self.buckets * go):
            self.count[c] = 0
        if ti.static(self.deterministic):
            ti.loop_config(serialize=True)
            for i in range(n * go):
                c = self.bucket(x[i], kind[i])
                self.cell[i] = c
                self.rank[i] = self.count[c]
                self.count[c] += 1
        else:
            for i in range(n * go):
                c = self.bucket(x[i], kind[i])
                self.cell[i] = c
                self.rank[i] = ti.atomic_add(self.count[c], 1)
        ti.loop_config(serialize=True)
        for c in range((self.buckets + 1) * go):
            if c == 0:
                self.start[0] = 0
            else:
                self.start[c] = self.start[c - 1] + self.count[c - 1]

    @ti.func
    def slot(self, i):
        """The cell-ordered slot of particle i after ``build``."""
        return self.start[self.cell[i]] + self.rank[i]

    @ti.func
    def row_range(self, cx, cy, dy):
        """Contiguous slot range of the cells (cx-reach..cx+reach, cy+dy); empty off-grid."""
        begin, end = 0, 0
        row = cy + dy
        reach = ti.static(self.grid.reach)
        if 0 <= row < self.grid.ny:
            first = row * self.grid.nx + ti.max(cx - reach, 0)
            last = row * self.grid.nx + ti.min(cx + reach, self.grid.nx - 1)
            begin, end = self.start[first], self.start[last + 1]
        return begin, end
