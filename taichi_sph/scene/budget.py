"""What a scene needs before any particle is made: how many particles, how much memory, how
many threads, estimated from the config alone and refused, naming the key, when the
machine cannot give it (``check`` and ``run`` both call ``check`` first).

The memory estimate is a baseline (the Python and Taichi runtimes) plus a cost per slot of
each kind of particle and per cell of the neighbour grid. The per-slot costs are the
Taichi fields the solver allocates (``solver/water.py``, ``solver/soil.py``, ``solver/walls.py``:
state fields twice, for the sort) at the run's precision, plus what the host holds of each
particle besides (the scene's float64 arrays, a frame's copy, its npz and VTK buffers).
``benchmarks/memory.py`` measures the peak resident memory of shipped cases against it
(``benchmarks/RESULTS_memory.md``).
"""
from __future__ import annotations

import os
from dataclasses import dataclass

from ..config.errors import ConfigError
from ..config.geometry import MAX_INDEX, check_counts, particle_counts  # noqa: F401 (re-exported)
from ..config.geometry import shown_counts as _shown
from ..config.geometry import sizing_key as _sizing_key
from ..config.schema import SceneConfig

MiB, GiB = 2.0 ** 20, 2.0 ** 30
BASELINE_BYTES = 150 * MiB          # Python, numpy and the Taichi runtime, no particle yet
F64_BASELINE_BYTES = 25 * MiB       # more, for the kernels compiled in f64
# Per slot: Taichi field values (4 bytes each in f32, 8 in f64) and host bytes besides.
FIELD_VALUES = {"water": 34, "soil": 58, "walls": 16}
HOST_BYTES = {"water": 424, "soil": 1568, "walls": 236}
# per cell, per kind with a cell list: count and start (8 B), the fixed walls' cells_near
# (4 B), rounded up
CELL_BYTES = 4 * 4
DEFAULT_SHARE = 0.8                 # of this machine's memory, with run.max_memory_GiB = 0


def estimate_bytes(cfg: SceneConfig, counts: dict[str, float]) -> float:
    """The peak resident memory a run of ``cfg`` is expected to need (module docstring)."""
    real = 8 if cfg.run.precision == "f64" else 4
    kinds = [k for k in ("water", "soil", "walls") if counts[k] > 0]
    per_slot = sum(counts[k] * (FIELD_VALUES[k] * real + HOST_BYTES[k]) for k in kinds)
    base = BASELINE_BYTES + (F64_BASELINE_BYTES if real == 8 else 0)
    return base + per_slot + counts["cells"] * CELL_BYTES * max(len(kinds), 1)


def machine_memory_bytes() -> float | None:
    """The memory this process may use: the machine's physical memory, or the container's
    limit (cgroup v2 ``memory.max``, v1 ``limit_in_bytes``) where that is smaller."""
    sizes = []
    try:
        sizes.append(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        pass
    for limit in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            text = open(limit, encoding="ascii").read().strip()
        except OSError:
            continue
        if text.isdigit() and int(text) < 2 ** 60:
            sizes.append(int(text))
    return float(min(sizes)) if sizes else None


def cores() -> int:
    """The CPU cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()


@dataclass(frozen=True)
class Need:
    counts: dict
    estimate_bytes: float
    limit_bytes: float | None
    limit_from: str

    def as_dict(self) -> dict:
        return {"counts": {k: int(v) for k, v in self.counts.items()},
                "estimate_MiB": self.estimate_bytes / MiB,
                "limit_MiB": None if self.limit_bytes is None else self.limit_bytes / MiB,
                "limit_from": self.limit_from}


def _limit(cfg: SceneConfig) -> tuple[float | None, str]:
    if cfg.run.max_memory_GiB > 0:
        return cfg.run.max_memory_GiB * GiB, f"run.max_memory_GiB = {cfg.run.max_memory_GiB:g}"
    machine = machine_memory_bytes()
    if machine is None:
        return None, "no limit: this machine's memory is unknown"
    return DEFAULT_SHARE * machine, (f"{DEFAULT_SHARE:.0%} of this machine's "
                                     f"{machine / GiB:.1f} GiB (run.max_memory_GiB = 0)")


def check(cfg: SceneConfig, source: str | None = None) -> Need:
    """What this machine must give the run, refused (ConfigError naming the key) where it
    cannot: run.cpu_threads above the cores present, an estimated memory above the limit
    (run.max_memory_GiB, or 80% of this machine's); the counts as check_counts."""
    n_cores = cores()
    if cfg.run.cpu_threads > n_cores:
        raise ConfigError("run.cpu_threads", cfg.run.cpu_threads,
                          f"0 (all cores) to {n_cores}, the cores this machine gives the run",
                          source)
    counts = check_counts(cfg, source)
    key, value = _sizing_key(cfg, counts)
    shown = _shown(counts)
    need = estimate_bytes(cfg, counts)
    limit, limit_from = _limit(cfg)
    if limit is not None and need > limit:
        raise ConfigError(key, value, f"a scene whose run fits in memory: {shown} need about "
                          f"{need / GiB:.3g} GiB, above {limit / GiB:.3g} GiB ({limit_from}); "
                          "a coarser spacing, or raise run.max_memory_GiB on a bigger machine",
                          source)
    return Need(counts, need, limit, limit_from)
