"""A particle set: Structure-of-Arrays fields allocated by need, kept in cell order."""

import numpy as np
import taichi as ti

from .grid import CellList, Grid
from .transfer import FieldTransfer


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
        self._n = int(capacity if count is None else count)   # a fixed set's count
        self.dynamic = count is not None
        self.cells = CellList(grid, self.capacity, deterministic, with_dead=self.dynamic)
        self._state: list[tuple] = []
        self.transfer = FieldTransfer()      # uploads and reads: one kernel each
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
        """Copy initial numpy arrays into the fields named by the keywords (the slots past
        them zeroed), in one launch."""
        self.transfer.write(self.initial_values(**arrays))

    def initial_values(self, **arrays: np.ndarray) -> list[tuple]:
        """What ``upload`` writes, as (field, array) pairs for a ``FieldTransfer``: the
        arrays padded to the capacity, the ids, a dynamic set's counts."""
        pairs = []
        for name, values in arrays.items():
            buf = np.zeros((self.capacity,) + values.shape[1:], dtype=values.dtype)
            buf[: values.shape[0]] = values
            pairs.append((getattr(self, name), buf))
        pairs.append((self.id, np.arange(self.capacity, dtype=np.int32)))
        if self.dynamic:
            pairs += [(self.total, np.array(self._n)), (self.next_id, np.array(self._n))]
        return pairs

    @property
    def n(self) -> int:
        """Particles in use: a fixed set's count, a dynamic set's live count since its last
        sort (read from the device)."""
        return int(self.total[None]) if self.dynamic else self._n

    @ti.func
    def count(self):
        """``n`` inside a kernel: a constant for a fixed set, read from the device for a
        dynamic one (its live particles until the next sort; the slots an inflow adds
        during a step are past it)."""
        if ti.static(self.dynamic):
            return self.total[None]
        else:
            return ti.static(self._n)

    def sort(self) -> None:
        """Rebuild the cell list and move every state field to its cell-ordered slot (a
        dynamic set: every slot in use, the removed ones last, then ``n`` = the live)."""
        self._sort_kernel()

    @ti.kernel
    def _sort_kernel(self):
        self.sort_by_cell(1)

    @ti.func
    def sort_by_cell(self, go):
        """``sort`` inside the caller's kernel, its loops at the kernel's top level (so
        parallel), none of them run where ``go`` is 0: counting sort by cell
        (CellList.build), each state field moved to its slot; a dynamic set's removed
        particles go last and its count becomes the live ones."""
        if ti.static(self.dynamic):
            self._sort_slots(self.total[None] * go, self.kind, go)
            if go != 0:
                self.total[None] = self.cells.start[self.cells.grid.num_cells]
        else:
            self._sort_slots(ti.static(self._n) * go, self.id, go)

    @ti.func
    def _sort_slots(self, n, kind: ti.template(), go):
        """The first ``n`` particles by cell: the cell list, then the state fields through
        their spare copies."""
        self.cells.build(self.x, n, kind, go)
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
        fields = [self.id] + [getattr(self, name) for name in names]
        if self.dynamic:                  # the live count read with them
            total, *arrays = self.transfer.read(self.total, *fields)
            n = int(total)
        else:
            arrays, n = self.transfer.read(*fields), self._n
        ids, *values = (a[:n] for a in arrays)
        if self.dynamic:
            order = np.argsort(ids, kind="stable")
            return {name: v[order] for name, v in zip(names, values)}
        out = {}
        for name, v in zip(names, values):
            ordered = np.empty_like(v)
            ordered[ids] = v
            out[name] = ordered
        return out
