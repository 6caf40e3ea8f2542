"""Starting Taichi on the backend a config or the command line asks for."""
import re

import taichi as ti


class BackendError(RuntimeError):
    """The backend a config asks for cannot be started here."""


_ARCHS = {"cpu": ti.cpu, "cuda": ti.cuda, "vulkan": ti.vulkan, "auto": ti.gpu}
_PRECISION = {"f32": ti.f32, "f64": ti.f64}


def init_taichi(arch: str = "cpu", precision: str = "f32", cpu_threads: int = 0,
                kernel_profiler: bool = False, quiet: bool = True) -> dict:
    """``ti.init`` for a backend name (cpu, cuda, vulkan, auto = any GPU, else the CPU).

    Returns what was started: the backend actually used, the precision, the
    Taichi version, and whether the neighbour sort runs deterministically (CPU).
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
    return {"arch": used.name, "precision": precision, "real": real,
            "taichi_version": ".".join(map(str, ti.__version__)),
            "deterministic": used in (ti.x64, ti.arm64)}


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
