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

# cells in a block of the parallel scan (CellList._scan_in_blocks), and the grids that take it:
# Taichi gives a CPU loop of fewer than 1024 iterations to one thread, so a grid of at least
# 1024 blocks
SCAN_BLOCK = 256
PARALLEL_SCAN_CELLS = 1024 * SCAN_BLOCK


@ti.data_oriented
class Grid:
    """Geometry of the cell grid shared by all particle sets of a scene, in 2 or 3
    dimensions (the length of ``lo``); cells are numbered x fastest, then y, then z."""

    def __init__(self, lo, hi, support: float, cells_per_support: int = 1):
        self.dim = len(lo)
        self.lo = tuple(float(v) for v in lo)
        self.reach = int(cells_per_support)          # neighbour cells on each side
        self.cell_size = float(support) / self.reach
        self.shape = tuple(max(1, math.ceil((hi[a] - lo[a]) / self.cell_size))
                           for a in range(self.dim))
        self.nx, self.ny = self.shape[0], self.shape[1]
        self.num_cells = math.prod(self.shape)

    @ti.func
    def cell_coords(self, x):
        """Integer cell of a position, per axis, clamped into the grid (a particle outside
        the domain is caught by the integrator's checks, not by a crash here)."""
        c = ti.Vector.zero(ti.i32, self.dim)
        for a in ti.static(range(self.dim)):
            ca = ti.cast(ti.floor((x[a] - self.lo[a]) / self.cell_size), ti.i32)
            c[a] = ti.math.clamp(ca, 0, self.shape[a] - 1)
        return c

    @ti.func
    def cell_of_index(self, index):
        """The integer coordinates of cell number ``index`` (``cell_index``'s inverse)."""
        c = ti.Vector.zero(ti.i32, self.dim)
        rest = index
        for a in ti.static(range(self.dim)):
            c[a] = rest % self.shape[a]
            rest //= self.shape[a]
        return c

    @ti.func
    def cell_index(self, c):
        """The number of cell ``c`` (its integer coordinates): x fastest, then y, then z."""
        index = c[self.dim - 1]
        for a in ti.static(range(self.dim - 2, -1, -1)):
            index = index * self.shape[a] + c[a]
        return index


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
        # a grid of PARALLEL_SCAN_CELLS or more is cleared and scanned in blocks, in parallel
        self.scan_blocks = 0
        if self.buckets >= PARALLEL_SCAN_CELLS:
            self.scan_blocks = -(-(self.buckets + 1) // SCAN_BLOCK)
            self.block_total = ti.field(ti.i32, shape=self.scan_blocks)
            self.block_start = ti.field(ti.i32, shape=self.scan_blocks)

    @ti.func
    def bucket(self, x, kind):
        """The cell of a particle at x, or with_dead and kind < 0 (removed) the dead bucket."""
        c = self.grid.cell_index(self.grid.cell_coords(x))
        if ti.static(self.with_dead):
            if kind < 0:
                c = self.grid.num_cells
        return c

    @ti.func
    def build(self, x: ti.template(), n, kind: ti.template(), go=1):
        """Counting sort by cell (inside the caller's kernel): fills ``start``, and each
        particle's cell and rank, from which ``slot(i)`` gives where it moves to; nothing
        where ``go`` is 0 (the list stays as it was). Counting runs serially, so that the
        ranks are the same from run to run; the counts are cleared and scanned serially
        too on a small grid (a parallel loop costs a thread-pool round trip, ~0.1 ms on our
        2-core machine, more than their work), in parallel blocks on a large one
        (``_scan_in_blocks``: the 1.5M cells of h of a 3D tank at 200k particles took
        7 ms of a 280 ms step serially). ``kind`` (read with_dead only: < 0 removed) is
        any per-particle field otherwise."""
        ti.loop_config(serialize=ti.static(self.scan_blocks == 0))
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
        if ti.static(self.scan_blocks == 0):
            ti.loop_config(serialize=True)
            for c in range((self.buckets + 1) * go):
                if c == 0:
                    self.start[0] = 0
                else:
                    self.start[c] = self.start[c - 1] + self.count[c - 1]
        else:
            self._scan_in_blocks(go)

    @ti.func
    def _scan_in_blocks(self, go):
        """``start`` as the exclusive prefix sum of ``count`` in three loops: each block of
        SCAN_BLOCK cells' total (in parallel), the blocks' starts (serially, a thousandth of
        the cells), each block's cells from its start (in parallel). Integer sums: the same
        starts as the serial scan, so the same order and the same results."""
        buckets = ti.static(self.buckets)
        for b in range(self.scan_blocks * go):
            total = 0
            for c in range(b * SCAN_BLOCK, ti.min((b + 1) * SCAN_BLOCK, buckets)):
                total += self.count[c]
            self.block_total[b] = total
        ti.loop_config(serialize=True)
        for b in range(self.scan_blocks * go):
            if b == 0:
                self.block_start[0] = 0
            else:
                self.block_start[b] = self.block_start[b - 1] + self.block_total[b - 1]
        for b in range(self.scan_blocks * go):
            running = self.block_start[b]
            for c in range(b * SCAN_BLOCK, ti.min((b + 1) * SCAN_BLOCK, buckets + 1)):
                self.start[c] = running
                if c < buckets:
                    running += self.count[c]

    @ti.func
    def any_within_reach(self, cell):
        """Whether any particle of the set lies in the block of cells a neighbour loop
        from ``cell`` (integer coordinates) walks (``row_range``'s rows)."""
        found = 0
        reach = ti.static(self.grid.reach)
        if ti.static(self.grid.dim == 2):
            for dy in range(-reach, reach + 1):
                begin, end = self.row_range(cell, dy, 0)
                if end > begin:
                    found = 1
        else:
            for dz in range(-reach, reach + 1):
                for dy in range(-reach, reach + 1):
                    begin, end = self.row_range(cell, dy, dz)
                    if end > begin:
                        found = 1
        return found

    @ti.func
    def slot(self, i):
        """The cell-ordered slot of particle i after ``build``."""
        return self.start[self.cell[i]] + self.rank[i]

    @ti.func
    def row_range(self, cell, dy, dz):
        """Contiguous slot range of the cells (cx-reach..cx+reach) in the row (cy + dy,
        cz + dz) of ``cell`` (dz ignored in 2D); empty off-grid."""
        begin, end = 0, 0
        reach = ti.static(self.grid.reach)
        nx = ti.static(self.grid.shape[0])
        row = cell[1] + dy
        on_grid = 0 <= row < self.grid.shape[1]
        if ti.static(self.grid.dim == 3):
            layer = cell[2] + dz
            on_grid = on_grid and 0 <= layer < self.grid.shape[2]
            row += layer * self.grid.shape[1]
        if on_grid:
            first = row * nx + ti.max(cell[0] - reach, 0)
            last = row * nx + ti.min(cell[0] + reach, nx - 1)
            begin, end = self.start[first], self.start[last + 1]
        return begin, end
