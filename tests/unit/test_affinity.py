"""run.pin_threads: Taichi's CPU workers found and bound one to a core, and only when they
are as many as the cores this process may use (core/affinity.py)."""
import json
import os
import subprocess
import sys
import textwrap

import pytest

from conftest import REPO

# In a process of its own, so that this one's threads keep their cores.
SCRIPT = textwrap.dedent("""
    import json, os
    import taichi as ti
    from taichi_sph.core.affinity import find_workers
    from taichi_sph.core.backend import init_taichi

    def bound():
        return sorted(t for t in map(int, os.listdir("/proc/self/task"))
                      if len(os.sched_getaffinity(t)) == 1)

    out = {}
    started = init_taichi("cpu", "f32", 0, pin_threads=True)
    threads = ti.lang.impl.current_cfg().cpu_max_num_threads
    out["pinned"] = started["pinned_cores"]
    out["bound"] = bound()
    out["bound_cores"] = [sorted(os.sched_getaffinity(t)) for t in out["bound"]]
    out["working"] = find_workers(threads)        # who runs a loop once they are bound
    ti.reset()
    out["one_thread"] = init_taichi("cpu", "f32", 1, pin_threads=True)["pinned_cores"]
    out["one_thread_bound"] = bound()
    ti.reset()
    out["off"] = init_taichi("cpu", "f32", 0, pin_threads=False)["pinned_cores"]
    out["off_bound"] = bound()
    ti.reset()
    os.environ["TAICHI_SPH_PIN_THREADS"] = "0"
    out["env_off"] = init_taichi("cpu", "f32", 0, pin_threads=True)["pinned_cores"]
    out["env_off_bound"] = bound()
    print(json.dumps(out))
""")


@pytest.mark.skipif(not sys.platform.startswith("linux") or len(os.sched_getaffinity(0)) < 2
                    or len(os.sched_getaffinity(0)) != os.cpu_count(),
                    reason="needs Linux and every core of the machine to this process")
def test_workers_pinned_one_to_a_core_and_only_when_they_match_the_cores():
    env = {k: v for k, v in os.environ.items() if k != "TAICHI_SPH_PIN_THREADS"}
    proc = subprocess.run([sys.executable, "-c", SCRIPT], cwd=REPO, capture_output=True,
                          text=True, timeout=300, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    cores = sorted(os.sched_getaffinity(0))
    assert out["pinned"] == cores
    # one worker a core, each core once, and they are the threads that run the loops
    assert sorted(c for [c] in out["bound_cores"]) == cores
    assert out["working"] == out["bound"]
    # one worker on two or more cores, or pinning off (by the key or the environment): every
    # thread left to the system
    assert out["one_thread"] == [] and out["one_thread_bound"] == []
    assert out["off"] == [] and out["off_bound"] == []
    assert out["env_off"] == [] and out["env_off_bound"] == []     # TAICHI_SPH_PIN_THREADS=0
