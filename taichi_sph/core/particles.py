"""A particle set: Structure-of-Arrays fields allocated by need, kept in cell order."""

import numpy as np
import taichi as ti

from .grid import CellList, Grid


@ti.data_oriented
class ParticleSet:
    """Fields of one kind of particle (water, walls, ...), one Taichi field per quantity.

    ``state`` fields travel with the particles when they are re-sorted by cell;
    the others are recomputed each step and need not. ``id`` holds each particle's
    row in the scene's initial arrays, so outputs can be put back in that order.

    A *dynamic* set (``count`` particles to start with in ``capacity`` slots: inflows add
    particles, outflow removes them) has a ``kind`` per particle (scene.build.FLUID, BUFFER, or DEAD once removed),
    ``total`` slots in use (live, removed this step and added this step) and the next id to
    give; each sort moves the removed ones past the live ones and ``n`` becomes the live
    count, so their slots are reused and no dead particle stays in a neighbour loop. Ids
    of added particles count on from the initial ones.
    """

    DEAD = -1

    def __init__(self, name: str, capacity: int, grid: Grid, deterministic: bool,
                 count: int | None = None):
        self.name = name
        self.capacity = max(int(capacity), 1)
        self.n = int(capacity if count is None else count)
        self.dynamic = count is not None
        self.cells = CellList(grid, self.capacity, deterministic, with_dead=self.dynamic)
        self._state: list[tuple] = []
        self.id = self.add("id", ti.i32, state=True)
        if self.dynamic:
            self.kind = self.add("kind", ti.i32, state=True)
            self.total = ti.field(ti.i32, shape=())
            self.next_id = ti.field(ti.i32, shape=())

    def add(self, name: str, dtype, shape=(), state: bool = False):
        """Allocate a field of ``shape`` per particle (() scalar, (2,) vector, (2, 2) matrix)."""
        if shape == ():
            f = ti.field(dtype, shape=self.capacity)
        elif len(shape) == 1:
            f = ti.Vector.field(shape[0], dtype, shape=self.capacity)
        else:
            f = ti.Matrix.field(shape[0], shape[1], dtype, shape=self.capacity)
        setattr(self, name, f)
        if state:
            tmp = ti.field(dtype, shape=self.capacity) if shape == () else (
                ti.Vector.field(shape[0], dtype, shape=self.capacity) if len(shape) == 1 else
                ti.Matrix.field(shape[0], shape[1], dtype, shape=self.capacity))
            self._state.append((f, tmp))
        return f

    def upload(self, **arrays: np.ndarray) -> None:
        """Copy initial numpy arrays into the fields named by the keywords."""
        for name, values in arrays.items():
            f = getattr(self, name)
            buf = np.zeros((self.capacity,) + values.shape[1:], dtype=values.dtype)
            buf[: values.shape[0]] = values
            f.from_numpy(buf.astype(_numpy_dtype(f)))
        self.id.from_numpy(np.arange(self.capacity, dtype=np.int32))
        if self.dynamic:
            self.total[None] = self.n
            self.next_id[None] = self.n

    def sort(self) -> None:
        """Rebuild the cell list and move every state field to its cell-ordered slot (a
        dynamic set: every slot in use, the removed ones last, then ``n`` = the live)."""
        if self.dynamic:
            total = int(self.total[None])
            if total > 0:
                self._sort(total)
            self.n = int(self.cells.start[self.cells.grid.num_cells]) if total > 0 else 0
            self.total[None] = self.n
        elif self.n > 0:
            self._sort(self.n)

    def bound_sort(self):
        """``sort`` as a call bound once, for a loop that sorts at every step: a fixed set's
        kernel with its count (its count never changes), a dynamic set's ``sort``."""
        if self.dynamic:
            return self.sort
        kernel, n = self._sort, self.n
        return (lambda: kernel(n)) if n > 0 else (lambda: None)

    @ti.kernel
    def _sort(self, n: ti.i32):
        if ti.static(self.dynamic):
            self.cells.build(self.x, n, self.kind)
        else:
            self.cells.build(self.x, n, self.id)
        for i in range(n):
            d = self.cells.slot(i)
            for k in ti.static(range(len(self._state))):
                self._state[k][1][d] = self._state[k][0][i]
        for i in range(n):
            for k in ti.static(range(len(self._state))):
                self._state[k][0][i] = self._state[k][1][i]

    def gather(self, *names: str) -> dict[str, np.ndarray]:
        """Fields as numpy arrays in the scene's initial particle order (by ``id``; a
        dynamic set's live particles by increasing id, ``id`` among the names to tell
        which is which)."""
        ids = self.id.to_numpy()[: self.n]
        out = {}
        if self.dynamic:
            order = np.argsort(ids, kind="stable")
            for name in names:
                out[name] = getattr(self, name).to_numpy()[: self.n][order]
            return out
        for name in names:
            values = getattr(self, name).to_numpy()[: self.n]
            ordered = np.empty_like(values)
            ordered[ids] = values
            out[name] = ordered
        return out


def _numpy_dtype(f) -> type:
    dt = f.dtype
    return {ti.f32: np.float32, ti.f64: np.float64, ti.i32: np.int32, ti.i64: np.int64}[dt]
