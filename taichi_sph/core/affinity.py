"""Taichi's CPU worker threads, one to a core (``run.pin_threads``).

Taichi's cpu backend splits each parallel loop into one fixed share per worker thread
(a static split, no work stealing), so a loop lasts as long as its slowest share. Left
to the operating system, the workers of a step's many short loops wake on whichever core
is free and move between cores, each move costing its share a refill of the core's
caches: on this project's 2-core machine that was 35-56% of the 2D dam break's step
(benchmarks/RESULTS_step.md). Bound one to a core, as OpenMP's ``OMP_PROC_BIND`` binds an
SPH code's threads, they stay where their data is.

Taichi does not name its workers, so they are found by what they do: the threads other
than the caller's that run while a parallel loop does. Linux only (``/proc``,
``sched_setaffinity``); elsewhere, or when the workers are not as many as the cores this
process may use (a sweep's one-thread runs side by side, a run under ``taskset``), nothing
is pinned and the operating system places them as before.
"""

import os
import sys
import threading

import taichi as ti

_SHARE = 4096          # loop iterations a worker's share of the probe loop: ~0.1-1 ms
_TRIES = 8             # probe loops at most until every worker has been seen running


@ti.kernel
def _probe(n: ti.i32) -> ti.f32:
    """A parallel loop long enough that every worker wakes for its share."""
    total = 0.0
    for i in range(n):
        v = ti.cast(i, ti.f32) * 1e-6
        for _ in range(64):
            v = ti.sin(v) + 1e-3
        total += v
    return total


def _run_times() -> dict[int, int]:
    """Time on a CPU so far, ns, of each thread of this process (its schedstat)."""
    times = {}
    for tid in os.listdir("/proc/self/task"):
        try:
            with open(f"/proc/self/task/{tid}/schedstat") as f:
                times[int(tid)] = int(f.read().split()[0])
        except (OSError, ValueError, IndexError):
            pass                                  # a thread that ended meanwhile
    return times


def find_workers(num_threads: int) -> list[int]:
    """The thread ids of Taichi's CPU workers (up to ``num_threads``): the threads, the
    caller's left out, that ran during a probe loop split in ``num_threads`` shares."""
    caller = threading.get_native_id()
    _probe(num_threads * _SHARE)                  # compiles; the workers start
    seen: set[int] = set()
    for _ in range(_TRIES):
        before = _run_times()
        _probe(num_threads * _SHARE)
        after = _run_times()
        seen |= {t for t, ns in after.items() if t != caller and ns > before.get(t, ns)}
        if len(seen) >= num_threads:
            break
    return sorted(seen)


def pin_workers(num_threads: int) -> list[int]:
    """Bind each of Taichi's ``num_threads`` CPU workers to a core of its own, when they are
    as many as the cores this process may use; returns those cores in the workers' order
    (empty: none pinned, the operating system places them)."""
    if not sys.platform.startswith("linux") or num_threads < 2:
        return []
    cores = sorted(os.sched_getaffinity(0))
    if len(cores) != num_threads:
        return []
    workers = find_workers(num_threads)
    if len(workers) != num_threads:               # another thread ran too: not sure which
        return []
    try:
        for tid, core in zip(workers, cores):
            os.sched_setaffinity(tid, {core})
    except OSError:                               # not allowed here: leave them all free
        for tid in workers:
            try:
                os.sched_setaffinity(tid, set(cores))
            except OSError:
                pass
        return []
    return cores
