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

import math
import os
from dataclasses import dataclass

from ..config.loader import ConfigError, inflow_layers, wall_boxes
from ..config.schema import SceneConfig
from . import derived
from .build import layers_entered
from .lattice import lattice_counts

MiB, GiB = 2.0 ** 20, 2.0 ** 30
BASELINE_BYTES = 150 * MiB          # Python, numpy and the Taichi runtime, no particle yet
F64_BASELINE_BYTES = 25 * MiB       # more, for the kernels compiled in f64
# Per slot: Taichi field values (4 bytes each in f32, 8 in f64) and host bytes besides.
FIELD_VALUES = {"water": 34, "soil": 58, "walls": 16}
HOST_BYTES = {"water": 424, "soil": 1568, "walls": 236}
CELL_BYTES = 4 * 4                  # count and start, per particle kind with a cell list
MAX_INDEX = 2 ** 31 - 1             # the solver's fields are indexed by 32-bit integers
DEFAULT_SHARE = 0.8                 # of this machine's memory, with run.max_memory_GiB = 0


def lattice_count(lo, hi, dx: float) -> float:
    """How many points scene.lattice.fill_box puts in [lo, hi] at spacing dx, as a float
    (inf where it would overflow), without making them."""
    return math.prod(lattice_counts([hi[a] - lo[a] for a in range(2)], dx))


def particle_counts(cfg: SceneConfig) -> dict[str, float]:
    """Slots of each kind the run allocates (water: bodies, inflow buffers and all they
    inject by the end, or run.max_particles; soil; wall ghosts) and the grid's cells."""
    dx = cfg.numerics.dx
    water = sum(lattice_count(b.min, b.max, dx) for b in cfg.bodies if b.phase == "water")
    soil = sum(lattice_count(b.min, b.max, dx) for b in cfg.bodies if b.phase == "soil")
    for f in cfg.inflows:                 # the buffer, and all it lets in by the end
        across = lattice_counts((f.width,), dx)[0]
        water += across * (inflow_layers(cfg, f) + layers_entered(f.speed, cfg.run.end_time, dx))
    if cfg.run.max_particles:
        water = max(water, float(cfg.run.max_particles))
    walls = sum(lattice_count(lo, hi, dx) for _, lo, hi in wall_boxes(cfg))
    support = 2.0 * derived.smoothing_length(cfg)
    lo, hi = list(cfg.domain.min), list(cfg.domain.max)
    for _, b_lo, b_hi in wall_boxes(cfg):
        lo = [min(lo[a], b_lo[a]) for a in range(2)]
        hi = [max(hi[a], b_hi[a]) for a in range(2)]
    cells = 1.0
    for a in range(2):
        per_axis = (hi[a] - lo[a]) / support
        cells *= max(1.0, math.ceil(per_axis)) if math.isfinite(per_axis) else math.inf
    return {"water": water, "soil": soil, "walls": walls, "cells": cells}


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


def _sizing_key(cfg: SceneConfig, counts: dict[str, float]) -> tuple[str, object]:
    """The key a user would change to make the scene smaller."""
    if cfg.run.max_particles and counts["water"] == cfg.run.max_particles:
        return "run.max_particles", cfg.run.max_particles
    return "numerics.dx", cfg.numerics.dx


def _shown(counts: dict[str, float]) -> str:
    return ", ".join(f"{k} {v:.3g}" for k, v in counts.items())


def check_counts(cfg: SceneConfig, source: str | None = None) -> dict[str, float]:
    """The scene's counts, refused (ConfigError naming the key that sets them) when one is
    not finite or passes the solver's 32-bit indices: the same on every machine, so the
    config loader asks it (config.loader.check_meaning)."""
    counts = particle_counts(cfg)
    worst = max(counts.values())
    if not math.isfinite(worst) or worst > MAX_INDEX:
        key, value = _sizing_key(cfg, counts)
        raise ConfigError(key, value, f"a scene of at most {MAX_INDEX} particles of a kind and "
                          f"as many cells (the solver's 32-bit indices); this one has "
                          f"{_shown(counts)}", source)
    return counts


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
