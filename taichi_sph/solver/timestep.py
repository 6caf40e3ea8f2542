"""The step's clock on the device: dt (E33), the leap-frog's kick, the time, and the gate.

The step is one kernel launch (``Simulation``); the host launches several before it reads
anything back. Each step opens with a gate: it runs only while no failure is recorded, the
time is below the host's bound (when the next output is due) and the step count below its
cap, so launches past a stop are empty and the state stays that of the stop. After each
step the clock writes a status row (time, steps, failure, ...) that the host reads in one
transfer, at most once per batch of steps.
"""
import numpy as np
import taichi as ti

from .checks import NO_FAILURE

# the status row the host reads: its columns
STATUS = ("time", "steps", "failure", "particle_steps", "dt")


@ti.data_oriented
class Clock:
    """dt, dt_prev, the kick ½(dt_prev + dt), max|v|² and max|a|² of the step's rates, the
    time (f64: the sum of each dt, as the host would add them) and the step count."""

    def __init__(self, real, checks, params, h: float):
        self.real, self.checks, self.params, self.h = real, checks, params, h
        self.dt = ti.field(real, shape=())
        self.dt_prev = ti.field(real, shape=())
        self.kick = ti.field(real, shape=())        # ½(dt_prev + dt), for a second phase
        self.max_speed2 = ti.field(real, shape=())
        self.max_accel2 = ti.field(real, shape=())
        self.time = ti.field(ti.f64, shape=())
        self.steps = ti.field(ti.i32, shape=())
        self.particle_steps = ti.field(ti.f64, shape=())   # Σ live particles after each step
        # 1: this step runs. Nothing reads it back, but the store is needed: without it
        # Taichi 1.7.4's Vulkan backend (lavapipe here) got the gate wrong, and the run
        # stopped with a failure key of code 0 (tests/physics/test_backends.py)
        self.go = ti.field(ti.i32, shape=())
        self.status = ti.field(ti.f64, shape=len(STATUS))

    def initial_values(self) -> list[tuple]:
        """Time 0, no step, no failure: (field, value) pairs for a ``FieldTransfer``."""
        zero = np.array(0)
        return [(self.dt_prev, zero), (self.time, zero), (self.steps, zero),
                (self.particle_steps, zero), (self.checks.failure, np.array(NO_FAILURE))]

    @ti.func
    def open(self, limit, cap, stepping):
        """The gate of this step (``go``): a step asked for (``stepping``), no failure yet,
        time below the host's ``limit`` and steps below its ``cap``. Returns it; while it is
        0 every loop of the step runs over no particle."""
        go = 0
        if (stepping != 0 and self.checks.failure[None] == NO_FAILURE
                and self.time[None] < limit and self.steps[None] < cap):
            go = 1
        self.go[None] = go
        return go

    @ti.func
    def gate(self, limit, cap, stepping, opens: ti.template()):
        """The step's gate: opened (``open``, the maxima cleared) by the first of the step's
        kernels (``opens``), read by the others."""
        if ti.static(opens):
            go = self.open(limit, cap, stepping)
            self.clear_maxima(go)
            return go
        else:
            return self.go[None]

    @ti.func
    def clear_maxima(self, go):
        """Before the first rates of a step: max|v|² and max|a|² start from 0."""
        if go != 0:
            self.max_speed2[None] = 0.0
            self.max_accel2[None] = 0.0

    @ti.func
    def acoustic_and_force_step(self, sound_speed):
        """E33's dt for the fastest signal: min(C h / (c + max|v|), C_f sqrt(h / max|a|)),
        with max|v| and max|a| from this step's rates (every phase's, in a coupled scene)."""
        prm = self.params[None]
        dt = prm.cfl * self.h / (sound_speed + ti.sqrt(self.max_speed2[None]))
        amax = ti.sqrt(self.max_accel2[None])
        if amax > 0.0:
            dt = ti.min(dt, prm.force_cfl * ti.sqrt(self.h / amax))
        return dt

    @ti.func
    def begin(self, dt, go):
        """The step's bookkeeping, done by whichever leap-frog chooses dt: record dt (and
        as the next step's dt_prev) and return the kick ½(dt_prev + dt), kept for a second
        phase's leap-frog too (nothing is written where ``go`` is 0)."""
        kick = 0.5 * (self.dt_prev[None] + dt)
        if go != 0:
            self.kick[None] = kick
            self.dt[None] = dt
            self.dt_prev[None] = dt
        return kick

    @ti.func
    def advance(self, go):
        """t_{n+1} = t_n + dt_n (in f64) and one step more, where the step ran."""
        if go != 0:
            self.time[None] += ti.cast(self.dt[None], ti.f64)
            self.steps[None] += 1

    @ti.func
    def close(self, go, live):
        """After the step: its live particles added to the particle-steps, and the status row."""
        if go != 0:
            self.particle_steps[None] += ti.cast(live, ti.f64)
        self.status[0] = self.time[None]
        self.status[1] = ti.cast(self.steps[None], ti.f64)
        self.status[2] = ti.cast(self.checks.failure[None], ti.f64)
        self.status[3] = self.particle_steps[None]
        self.status[4] = ti.cast(self.dt[None], ti.f64)
