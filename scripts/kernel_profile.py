"""``taichi-sph run`` with Taichi's kernel profiler on: each kernel's (and each fused
kernel's loop's) count and time, printed when the run ends. Run it from any checkout,
an earlier commit's worktree included, to set the passes of two commits side by side:

    cd benchmarks/out/step_cost/base-cb6be81 && PYTHONPATH=$PWD \\
        ../../../../.venv/bin/python ../../../../scripts/kernel_profile.py \\
        run configs/dam_break.toml --set numerics.dx=0.015 --set run.end_time=0.3 \\
        --out /tmp/kp --overwrite --quiet

The arguments are ``taichi-sph``'s. The profiler times each loop apart, so the run is a
little slower than without it; compare its shares, not its particle-steps/s.
"""
import atexit
import sys

import taichi as ti

_init = ti.init


def _init_with_profiler(*args, **kwargs):
    kwargs["kernel_profiler"] = True
    return _init(*args, **kwargs)


def _report():
    ti.sync()
    ti.profiler.print_kernel_profiler_info("count")


if __name__ == "__main__":
    ti.init = _init_with_profiler      # whatever the package passes, the profiler is on
    atexit.register(_report)
    from taichi_sph.cli import main
    sys.argv = ["taichi-sph"] + sys.argv[1:]
    main()
