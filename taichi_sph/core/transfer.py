"""Numpy arrays into and out of several fields with one kernel: one compile for them all.

Taichi's ``from_numpy`` and ``to_numpy`` compile a kernel for every field they are called on
(0.05–0.2 s each here, a third of a small scene's start-up); a ``FieldTransfer`` compiles
one kernel per set of fields it moves, whatever their number. Fields of one dimension (a
value, a vector or a matrix per element) or none (``shape=()``); f32, f64 or i32.
"""

import numpy as np
import taichi as ti

_DTYPES = (ti.f32, ti.f64, ti.i32)                 # one flat buffer each
_NUMPY = {ti.f32: np.float32, ti.f64: np.float64, ti.i32: np.int32}
_UNROLL = 32                     # fields a loop moves, at most (Taichi warns past 32)


def _element_shape(f) -> tuple:
    """A field's per-element shape, as ``to_numpy`` gives it: () a value, (n,) a vector,
    (n, m) a matrix."""
    if not hasattr(f, "n"):
        return ()
    return (f.n,) if f.ndim == 1 else (f.n, f.m)


def _size(shape: tuple) -> int:
    return int(np.prod(shape, dtype=np.int64))


def _buffers(sizes: list[int]) -> list[np.ndarray]:
    """One flat buffer of each dtype, of at least one element (an empty array is no
    kernel argument)."""
    return [np.zeros(max(n, 1), _NUMPY[d]) for n, d in zip(sizes, _DTYPES)]


def _layout(fields) -> tuple[list[tuple[int, int, tuple]], list[int]]:
    """Each field's (buffer, offset, numpy shape), and each buffer's length."""
    sizes = [0] * len(_DTYPES)
    layout = []
    for f in fields:
        if f.dtype not in _DTYPES or len(f.shape) > 1:
            raise TypeError(f"FieldTransfer moves f32/f64/i32 fields of at most one "
                            f"dimension; got {f.dtype} of shape {f.shape}")
        which = _DTYPES.index(f.dtype)
        shape = tuple(f.shape) + _element_shape(f)
        layout.append((which, sizes[which], shape))
        sizes[which] += _size(shape)
    return layout, sizes


def _rows(f) -> int:
    return f.shape[0] if len(f.shape) == 1 else 1


@ti.func
def _move(f: ti.template(), buf: ti.template(), offset: ti.template(), i, into: ti.template()):
    """Element ``i`` of one field (a field of shape () has only the one) to (``into`` = 0)
    or from (1) its stretch of a flat buffer, row-major as numpy lays it out."""
    base = offset + i * ti.static(_size(_element_shape(f)))
    if ti.static(len(f.shape) == 0):
        _move_at(f, (), buf, base, into)
    else:
        _move_at(f, i, buf, base, into)


@ti.func
def _move_at(f: ti.template(), index: ti.template(), buf: ti.template(), base,
             into: ti.template()):
    shape = ti.static(_element_shape(f))
    if ti.static(len(shape) == 0):
        if ti.static(into):
            f[index] = buf[base]
        else:
            buf[base] = f[index]
    elif ti.static(len(shape) == 1):
        for c in ti.static(range(shape[0])):
            if ti.static(into):
                f[index][c] = buf[base + c]
            else:
                buf[base + c] = f[index][c]
    else:
        for a, b in ti.static(ti.ndrange(shape[0], shape[1])):
            if ti.static(into):
                f[index][a, b] = buf[base + a * shape[1] + b]
            else:
                buf[base + a * shape[1] + b] = f[index][a, b]


class FieldTransfer:
    """Moves numpy arrays into (``write``) and out of (``read``) a set of fields in one
    launch, each set of fields compiled once (kept by the object that owns the fields, so
    a kernel lives no longer than its fields)."""

    def __init__(self):
        self._kernels: dict = {}

    def write(self, pairs) -> None:
        """``pairs``: (field, array) each, the array of the field's numpy shape (any dtype:
        cast to the field's, as ``from_numpy`` casts)."""
        fields = tuple(f for f, _ in pairs)
        layout, sizes = _layout(fields)
        buffers = _buffers(sizes)
        for (f, values), (which, offset, shape) in zip(pairs, layout):
            values = np.asarray(values)
            if values.shape != shape:
                raise ValueError(f"an array of shape {values.shape} for a field of shape "
                                 f"{shape}")
            buffers[which][offset: offset + values.size] = \
                values.astype(_NUMPY[f.dtype]).reshape(-1)
        self._kernel(fields, layout, into=1)(*buffers)

    def read(self, *fields) -> list[np.ndarray]:
        """The fields' values as numpy arrays (as ``to_numpy`` gives them)."""
        layout, sizes = _layout(fields)
        buffers = _buffers(sizes)
        self._kernel(fields, layout, into=0)(*buffers)
        ti.sync()
        return [buffers[which][offset: offset + _size(shape)].reshape(shape)
                for which, offset, shape in layout]

    def _kernel(self, fields, layout, into: int):
        key = (tuple(id(f) for f in fields), into)
        if key not in self._kernels:
            # one loop for the fields of each length (a particle set's: one loop in all),
            # each unrolling at most Taichi's quiet limit of fields
            by_rows = {}
            for f, (which, offset, _) in zip(fields, layout):
                by_rows.setdefault(_rows(f), []).append((f, which, offset))
            groups = [(rows, moves[k: k + _UNROLL]) for rows, moves in by_rows.items()
                      for k in range(0, len(moves), _UNROLL)]

            @ti.kernel
            def move(b32: ti.types.ndarray(dtype=ti.f32, ndim=1),
                     b64: ti.types.ndarray(dtype=ti.f64, ndim=1),
                     bi: ti.types.ndarray(dtype=ti.i32, ndim=1)):
                for g in ti.static(range(len(groups))):
                    for i in range(groups[g][0]):
                        for k in ti.static(range(len(groups[g][1]))):
                            f, which, offset = ti.static(groups[g][1][k])
                            if ti.static(which == 0):
                                _move(f, b32, offset, i, into)
                            elif ti.static(which == 1):
                                _move(f, b64, offset, i, into)
                            else:
                                _move(f, bi, offset, i, into)
            self._kernels[key] = move
        return self._kernels[key]


class Constants:
    """A struct field of run-time constants (``shape=()``) set from the host: a host copy
    of every member. Until ``initial_values`` hands them to the first upload, ``set`` only
    keeps them; from then on it writes them all in one launch (one compile, where setting
    members one by one compiles an accessor kernel for each)."""

    def __init__(self, struct_field):
        self.field = struct_field
        self.values = {key: np.zeros(_element_shape(struct_field.get_member_field(key)))
                       for key in struct_field.keys}
        self.on_device = False
        self._transfer = FieldTransfer()

    def set(self, **values) -> None:
        for key, value in values.items():
            if key not in self.values:
                raise KeyError(f"no run-time constant {key!r}; there are "
                               f"{', '.join(self.values)}")
            self.values[key] = np.asarray(value, dtype=np.float64).reshape(
                self.values[key].shape)
        if self.on_device:
            self._transfer.write(self.initial_values())

    def initial_values(self) -> list[tuple]:
        """Every member's (field, value) pair, for a ``FieldTransfer`` that writes them with
        other arrays; ``set`` writes at once from then on."""
        self.on_device = True
        return [(self.field.get_member_field(key), value)
                for key, value in self.values.items()]
