"""core/transfer.py: arrays into and out of several fields in one kernel, exactly as
from_numpy and to_numpy move them, and run-time constants written all at once."""
import numpy as np
import pytest

from taichi_sph.core.transfer import Constants, FieldTransfer


def _fields(ti, n=7):
    return [ti.field(ti.f32, shape=n), ti.Vector.field(2, ti.f32, shape=n),
            ti.Matrix.field(2, 2, ti.f64, shape=n), ti.field(ti.i32, shape=n),
            ti.field(ti.f64, shape=()), ti.Vector.field(3, ti.f32, shape=())]


def _arrays(rng, n=7):
    return [rng.random(n), rng.random((n, 2)), rng.random((n, 2, 2)),
            rng.integers(-5, 5, n), np.array(3.25), rng.random(3)]


def test_write_puts_each_array_where_from_numpy_would(taichi_cpu):
    ti = taichi_cpu
    fields, arrays = _fields(ti), _arrays(np.random.default_rng(1))
    twins = _fields(ti)
    FieldTransfer().write(list(zip(fields, arrays)))
    for f, twin, a in zip(fields, twins, arrays):
        twin.from_numpy(a.astype(twin.to_numpy().dtype))
        assert np.array_equal(f.to_numpy(), twin.to_numpy())


def test_read_gives_what_to_numpy_gives_shape_dtype_and_bits(taichi_cpu):
    ti = taichi_cpu
    fields, arrays = _fields(ti), _arrays(np.random.default_rng(2))
    for f, a in zip(fields, arrays):
        f.from_numpy(a.astype(f.to_numpy().dtype))
    transfer = FieldTransfer()
    for _ in range(2):                        # the second read reuses the compiled kernel
        for got, f in zip(transfer.read(*fields), fields):
            want = f.to_numpy()
            assert got.shape == want.shape and got.dtype == want.dtype
            assert np.array_equal(got, want)
    assert len(transfer._kernels) == 1


def test_a_wrong_shape_is_refused_with_both_shapes(taichi_cpu):
    ti = taichi_cpu
    f = ti.Vector.field(2, ti.f32, shape=4)
    with pytest.raises(ValueError, match=r"\(4, 3\).*\(4, 2\)"):
        FieldTransfer().write([(f, np.zeros((4, 3)))])


def test_more_fields_than_one_loop_unrolls_all_arrive(taichi_cpu):
    ti = taichi_cpu
    fields = [ti.field(ti.f32, shape=()) for _ in range(70)]
    FieldTransfer().write([(f, np.array(k + 0.5)) for k, f in enumerate(fields)])
    assert [f[None] for f in fields] == [k + 0.5 for k in range(70)]


def test_constants_wait_for_the_first_upload_then_write_at_once(taichi_cpu):
    ti = taichi_cpu
    params = ti.Struct.field({"c0": ti.f32, "gravity": ti.types.vector(2, ti.f32)},
                             shape=())
    constants = Constants(params)
    constants.set(c0=20.0, gravity=(0.0, -9.81))
    assert params[None].c0 == 0.0                    # kept on the host until the upload
    FieldTransfer().write(constants.initial_values())
    assert params[None].c0 == 20.0
    assert np.allclose(params[None].gravity.to_numpy(), [0.0, -9.81])
    constants.set(c0=30.0)                           # from then on, at once, the rest kept
    assert params[None].c0 == 30.0
    assert np.allclose(params[None].gravity.to_numpy(), [0.0, -9.81])
    with pytest.raises(KeyError, match="'mu'.*c0, gravity"):
        constants.set(mu=1e-3)
