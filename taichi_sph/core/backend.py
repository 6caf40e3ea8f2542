"""Starting Taichi on the backend a config or the command line asks for."""
import os
import re

import numpy as np
import taichi as ti


class BackendError(RuntimeError):
    """The backend a config asks for cannot be started here."""


_ARCHS = {"cpu": ti.cpu, "cuda": ti.cuda, "vulkan": ti.vulkan, "auto": ti.gpu}
_PRECISION = {"f32": ti.f32, "f64": ti.f64}
PIN_THREADS_ENV = "TAICHI_SPH_PIN_THREADS"    # "0": no run of this process binds its workers


def init_taichi(arch: str = "cpu", precision: str = "f32", cpu_threads: int = 0,
                kernel_profiler: bool = False, quiet: bool = True,
                pin_threads: bool = False) -> dict:
    """``ti.init`` for a backend name (cpu, cuda, vulkan, auto = any GPU, else the CPU);
    on the CPU with ``pin_threads``, its worker threads one to a core (core/affinity.py).

    Returns what was started: the backend actually used, the precision, the
    Taichi version, whether the neighbour sort runs deterministically (CPU), and the
    cores the workers were pinned to (empty: not pinned).
    """
    real = _PRECISION[precision]
    kwargs = dict(arch=_ARCHS[arch], default_fp=real, kernel_profiler=kernel_profiler,
                  log_level=ti.WARN if quiet else ti.INFO)
    if cpu_threads > 0:
        kwargs["cpu_max_num_threads"] = cpu_threads
    ti.init(**kwargs)
    used = ti.lang.impl.current_cfg().arch
    if used == ti.vulkan and precision == "f64":
        raise BackendError("run.precision = 'f64' needs a backend with doubles; Taichi started "
                           "on vulkan, which has none: use f32 or run.arch = cpu/cuda")
    if arch in ("cuda", "vulkan") and used != _ARCHS[arch]:
        raise BackendError(f"run.arch = {arch!r} was asked for, but Taichi started on "
                           f"{used.name}: no {arch} device is available here")
    on_cpu = used in (ti.x64, ti.arm64)
    pinned = []
    # several runs at once on the same cores (a test suite's workers): a bound worker could
    # not leave a core the other run holds, and its loop would wait for it
    if os.environ.get(PIN_THREADS_ENV) == "0":
        pin_threads = False
    if pin_threads and on_cpu:
        from .affinity import pin_workers
        started = ti.lang.impl.current_cfg()
        pinned = pin_workers(started.cpu_max_num_threads)
        if started.kernel_profiler:                     # (scripts/kernel_profile.py's too)
            ti.profiler.clear_kernel_profiler_info()   # the workers' probe is not the run's
    return {"arch": used.name, "precision": precision, "real": real,
            "taichi_version": ".".join(map(str, ti.__version__)),
            "deterministic": on_cpu, "pinned_cores": pinned}


def launched_kernels() -> dict[str, int]:
    """Kernels launched since ``ti.init(kernel_profiler=True)``, by name, with launch counts
    (offloaded tasks of one launch counted once). Shows that a scene runs only its passes."""
    from taichi.lang import impl
    ti.sync()
    counts: dict[str, list[str]] = {}
    for record in impl.get_runtime().prog.get_kernel_profiler_records():
        match = re.match(r"(.+?)_c\d+_\d+_kernel_(\d+)_", record.name)
        name, task = (match.group(1), match.group(2)) if match else (record.name, "0")
        counts.setdefault(name, []).append(task)
    return {name: tasks.count(min(tasks)) for name, tasks in counts.items()}


def close_field_tree() -> None:
    """Put the fields allocated so far in a tree of their own (as Taichi does at the next
    launch). Taichi 1.7.4's Vulkan backend (lavapipe here) miscompiled the step, which
    reported a failure of code 0, when the solver's fields shared a tree with the probes'
    and the series' (tests/physics/test_backends.py)."""
    from taichi.lang import impl
    impl.get_runtime().materialize()


class Launcher:
    """A data-oriented object's kernel, launched at every step with the fewest Python calls.

    Taichi's ``kernel(*args)`` checks its arguments, looks the compiled kernel up and builds
    a launch context at each call: about 0.2 ms here, as much as a small scene's whole step.
    Once the kernel has compiled (the first call goes through Taichi as usual), this keeps
    the compiled kernel and launches it directly with the arguments' values (``kinds``: "f"
    or "i" for a scalar, "a" for a C-contiguous numpy array, each). Taichi 1.7's program
    interface; where it is not there (another Taichi), every call goes through Taichi's own
    path, as before.
    """

    def __init__(self, bound_kernel, kinds: str = ""):
        self.bound, self.kinds = bound_kernel, kinds
        self._direct = None

    def __call__(self, *args) -> None:
        if self._direct is not None:
            self._direct(*args)
            return
        self.bound(*args)                   # compiles at the first call
        try:
            self._direct = self._bind(args)
        except (AttributeError, KeyError, TypeError):
            self._direct = self.bound       # no direct path in this Taichi

    def _bind(self, args):
        from taichi.lang import impl
        primal, owner = self.bound._primal, self.bound._kernel_owner
        key = primal.ensure_compiled(owner, *args)
        t_kernel = primal.compiled_kernels[key]
        prog = impl.get_runtime().prog
        compiled = prog.compile_kernel(prog.config(), prog.get_device_caps(), t_kernel)
        kinds = list(enumerate(self.kinds))

        def launch(*values):
            ctx = t_kernel.make_launch_context()
            for (k, kind), value in zip(kinds, values):
                if kind == "f":
                    ctx.set_arg_float((k,), float(value))
                elif kind == "i":
                    ctx.set_arg_int((k,), int(value))
                else:                   # as Taichi passes a numpy array
                    ctx.set_arg_external_array_with_shape((k,), int(value.ctypes.data),
                                                          value.nbytes, value.shape, 0)
            prog.launch_kernel(compiled, ctx)
        return launch


@ti.data_oriented
class FieldReader:
    """A small f64 field read back into a numpy array of its shape in one direct launch
    (``Launcher``): Taichi's ``to_numpy`` takes about 0.3 ms a call here, as long as a small
    scene's step, and a run reads its status and its series' sums often."""

    def __init__(self, field):
        self.field = field
        self._launch = Launcher(self._copy, "a")

    def read(self) -> np.ndarray:
        out = np.zeros(self.field.shape, dtype=np.float64)
        self._launch(out)
        ti.sync()         # as to_numpy does: a device backend copies back by then
        return out

    @ti.kernel
    def _copy(self, out: ti.types.ndarray(dtype=ti.f64)):
        ti.loop_config(serialize=True)       # a few numbers: no thread pool's round trip
        for I in ti.grouped(ti.ndrange(*self.field.shape)):
            out[I] = self.field[I]
