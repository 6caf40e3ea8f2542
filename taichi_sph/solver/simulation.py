"""The simulation: a scene's phases composed, and the order of their passes in one step.

One step (leap-frog, E32; ρ and v live at half steps, x at whole steps, and the passes see
ρ and v predicted at the whole step) is one kernel launch whose top-level loops are the
passes, in this order (Taichi runs a kernel's top-level loops one after the other, each in
parallel):

1. the ghosts from the water (E30–E31), the shear stress if on, the water's rates
   (E2–E13) and its renormalised wall continuity if on   (solver/water.py);
2. the ghosts from the soil and the soil's rates (E2, E14–E27)   (solver/soil.py);
3. the water's leap-frog, which chooses dt (E33), the inflows' buffers, the soil's
   leap-frog (the soil's own dt in a scene without water);
4. a gate's rise (solver/walls.py), each moving set re-sorted by cell (core/particles.py),
   the probes sampled if they are at every step (solver/probes.py).

Both phases' rates see the same state; in a coupled scene each sums the other phase too
(solver/coupling.py). The host launches steps in batches and reads back one status row per
batch (solver/timestep.py): a step whose gate is closed (a failure, the next output due)
does nothing. Only the passes of the plan are in the kernel (``ti.static``), so only they
compile; the constants a course would tweak are run-time parameters.
"""
import math

import numpy as np
import taichi as ti

from ..core.backend import FieldReader, Launcher
from ..core.grid import Grid
from ..core.kernels import SUPPORT
from ..core.neighbours import Neighbourhood
from .checks import NO_FAILURE, Checks, InstabilityError, instability
from .coupling import InterfaceSums
from .inflow import Inflows
from .plan import Plan
from .probes import PROBE_BLOCK, Probes
from .series import SeriesSums
from .soil import SoilPhase
from .timestep import STATUS, Clock
from .walls import GhostWalls
from .water import WaterPhase
from ..scene.build import Scene

__all__ = ["Simulation", "InstabilityError"]

# Cells of side 2h: a 3×3 block covers the support (measured as fast as cells of h).
CELLS_PER_SUPPORT = 1
MAX_BATCH = 1024       # steps launched before the status is read, at most
_COLUMN = {name: k for k, name in enumerate(STATUS)}


@ti.data_oriented
class Simulation:
    """Fields and kernels of one scene. ``ti.init`` must have been called."""

    def __init__(self, scene: Scene, plan: Plan, *, real=ti.f32, deterministic: bool = True,
                 probes_every_step: bool = False):
        cfg = scene.cfg
        self.scene, self.plan, self.real = scene, plan, real
        self.h, self.dx = scene.h, cfg.numerics.dx
        self.grid = Grid(*scene.grid_bounds(), SUPPORT * scene.h, CELLS_PER_SUPPORT)
        self.nbr = Neighbourhood(self.grid, plan.kernel, scene.h)
        self.lifted_walls = plan.lifted_walls        # a gate rises: its ghosts move
        self.has_water, self.has_soil, self.has_walls = (plan.has_water, plan.has_soil,
                                                         plan.has_walls)
        self.has_inflow, self.has_probes = plan.has_inflow, plan.has_probes
        self.moving_soil = plan.has_soil and not plan.rigid_skeleton
        self.params = ti.Struct.field({               # the water's and the run's constants
            "rho0": real, "c0": real, "alpha": real, "beta": real, "delta": real, "mu": real,
            "gravity": ti.types.vector(2, real), "cfl": real, "force_cfl": real,
            "dt_viscous": real}, shape=())

        self.walls = (GhostWalls(scene, plan, self.grid, real, deterministic)
                      if plan.has_walls else None)
        self.checks = Checks.for_scene(scene, real, self.walls)
        self.clock = Clock(real, self.checks, self.params, scene.h)
        parts = (self.nbr, self.params, self.clock, self.checks, self.walls, real,
                 deterministic)
        self.water = WaterPhase(scene, plan, *parts) if plan.has_water else None
        self.inflows = (Inflows(scene, self.water, self.clock, self.checks, real)
                        if plan.has_inflow else None)
        # the soil's fields and kernels, only in a scene with soil (solver/soil.py)
        self.soil = SoilPhase(scene, plan, *parts) if plan.has_soil else None
        if plan.coupled:
            interface = InterfaceSums(self.water, self.soil, self.nbr, real,
                                      plan.interface_stress == "water_pressure",
                                      plan.rigid_skeleton)
            self.water.soil, self.soil.water = self.soil, self.water
            self.water.interface = self.soil.interface = interface
        if self.walls is not None:
            self.walls.upload(scene, with_volume=self.soil is not None)
        self.probes = (Probes(cfg, scene, self.nbr, self.clock, self.water, self.soil, real)
                       if plan.has_probes else None)
        # probes_every_step: the probes are sampled after every step, in a launch of their
        # own (their device block read with read_probes when full: advance stops there);
        # else when the host says (sample_probes)
        self.probes_every_step = plan.has_probes and probes_every_step
        self.probe_names = self.probes.names if self.probes is not None else []
        self.series = SeriesSums.for_scene(cfg, plan, self.water, self.soil)  # series.csv's

        self._eos = {"rho0": 0.0, "c0": 0.0}        # for the outputs' pressure (E8)
        if plan.has_water:
            water = cfg.materials.water
            self.set_params(rho0=water.density, c0=plan.sound_speed.value,
                            alpha=water.artificial_alpha, beta=water.artificial_beta,
                            delta=cfg.numerics.delta, mu=water.dynamic_viscosity)
        self.set_params(gravity=cfg.numerics.gravity, cfl=cfg.numerics.cfl,
                        force_cfl=cfg.numerics.force_cfl, dt_viscous=plan.limits.viscous)
        self.gate_moved = False                      # since the ghosts were uploaded
        self.compiled_passes: list[str] = []         # what the step kernel holds, compiled
        # the step and the probes' sampling, launched without Taichi's per-call checks
        self._launch_step = Launcher(self._step, "fi")
        self._launch_sample = Launcher(self.probes.sample) if self.probes is not None else None
        self._status = FieldReader(self.clock.status)
        self.reset()

    def reset(self) -> None:
        """Put the particles back in the scene's initial state at t = 0 (the parameters set
        with :meth:`set_params` stay as they are)."""
        self.clock.reset()
        self.time, self.steps, self.particle_steps, self.last_dt = 0.0, 0, 0.0, 0.0
        self.probe_rows, self.last_probe_time, self.failed_at = 0, -math.inf, None
        if self.lifted_walls and self.gate_moved:     # the gate back where it started
            self.walls.upload(self.scene, with_volume=self.soil is not None)
        self.gate_moved = False
        if self.water is not None:
            self.water.upload(self.scene)
            if self.inflows is not None:
                self.inflows.reset()
            if self.walls is not None:           # ghost values at t = 0, for the outputs
                self._ghosts_now()
        if self.soil is not None:
            self.soil.upload(self.scene.soil)
        if self.probes is not None:
            self.probes.reset()

    def set_params(self, **values) -> None:
        """Set run-time constants (ρ_0, c_f0, α_Π, β_Π, δ, μ, g, C, C_f, viscous dt)."""
        for key, value in values.items():
            if key == "dt_viscous" and not math.isfinite(value):
                value = 1e30
            setattr(self.params[None], key, value)
            if key in ("rho0", "c0"):        # the host's copy, at the fields' precision
                self._eos[key] = float(np.float32(value)) if self.real == ti.f32 \
                    else float(value)

    # ----------------------------------------------------------- the step
    @ti.kernel
    def _step(self, limit: ti.f64, cap: ti.i32):
        """One step, every pass a loop at this kernel's top level, in the module's order;
        none runs where the clock's gate is closed (a failure, time ≥ ``limit``, steps ≥ ``cap``). Each pass is named as it compiles
        (``compiled_passes``: the plan's names)."""
        go = self.clock.open(limit, cap)
        self.clock.clear_maxima(go)
        if ti.static(self.has_water):
            if ti.static(self.has_walls):
                ti.static(self._compiles("walls_from_water"))
                self.water.ghosts_from_water(go)
            if ti.static(self.water.viscosity == "newtonian_stress"):
                ti.static(self._compiles("water_shear_stress"))
                self.water.shear_stress(go)
            ti.static(self._compiles("water_rates"))
            self.water.rates(go)
            if ti.static(self.water.renormalised_continuity):
                ti.static(self._compiles("renormalise_wall_continuity"))
                self.water.renormalise_wall_continuity(go)
        if ti.static(self.moving_soil):          # both phases' rates from the same state
            if ti.static(self.has_walls):
                ti.static(self._compiles("walls_from_soil"))
                self.soil.ghosts_from_soil(go)
            ti.static(self._compiles("soil_rates"))
            self.soil.rates(go)
        if ti.static(self.has_water):    # the one dt, then kick and drift
            ti.static(self._compiles("water_leapfrog"))
            self.water.leapfrog(go)
            if ti.static(self.has_inflow):
                ti.static(self._compiles("advance_inflows"))
                self.inflows.advance(go)
        if ti.static(self.moving_soil):
            ti.static(self._compiles("soil_leapfrog"))
            self.soil.leapfrog(go)
        self.clock.advance(go)
        if ti.static(self.lifted_walls):         # the gate to where it is at t_{n+1}
            ti.static(self._compiles("lift_walls"))
            self.walls.lift(self.clock.time[None], self.clock.dt[None], go)
            self.walls.particles.sort_by_cell(go)
        live = 0
        if ti.static(self.has_water):
            ti.static(self._compiles("water_sort"))
            self.water.particles.sort_by_cell(go)
            live += self.water.particles.count()
        if ti.static(self.has_soil):
            if ti.static(self.moving_soil):
                ti.static(self._compiles("soil_sort"))
                self.soil.particles.sort_by_cell(go)
            live += self.soil.particles.count()
        self.clock.close(go, live)

    @ti.kernel
    def _ghosts_now(self):
        self.water.ghosts_from_water(1)

    def _compiles(self, name: str) -> None:
        """Called as the step kernel compiles (ti.static): notes that pass ``name`` is in it."""
        self.compiled_passes.append(name)

    def step(self) -> float:
        """Advance one leap-frog step; returns its dt. Raises InstabilityError."""
        self.advance(max_steps=self.steps + 1)
        return self.last_dt

    def advance(self, until: float = math.inf, max_steps: int | None = None) -> None:
        """Step while the time is below ``until`` and the steps below ``max_steps``,
        launching steps in batches sized to reach the bound and reading the status once per
        batch (with probes at every step, each step followed by their sampling, and a batch
        no longer than the room left in their block). Raises InstabilityError at the
        failing step, with the state as that step left it."""
        cap = min(max_steps if max_steps is not None else 2**31 - 1, 2**31 - 1)
        batch = 1
        while True:
            if self.probes_every_step:
                if self.probes_full():
                    raise RuntimeError("the probes' device block is full: read_probes() "
                                       "before stepping on")
                batch = min(batch, PROBE_BLOCK - self.probe_rows)
            launch_step, launch_sample = self._launch_step, self._launch_sample
            for _ in range(batch):
                launch_step(until, cap)
                if self.probes_every_step:       # a launch of its own (solver/probes.py)
                    launch_sample()
            if self.probes_every_step:
                self.probe_rows += batch
            status = self._status.read()
            self.time = float(status[_COLUMN["time"]])
            self.steps = int(status[_COLUMN["steps"]])
            self.particle_steps = float(status[_COLUMN["particle_steps"]])
            self.last_dt = float(status[_COLUMN["dt"]])
            if self.lifted_walls:
                self.gate_moved = True
            failure = int(status[_COLUMN["failure"]])
            if failure != NO_FAILURE:
                self.failed_at = self.time
                raise instability(failure, self.steps, self.time, self._phase_sets())
            if self.time >= until or self.steps >= cap or self.probes_full():
                break
            ahead = (math.ceil((until - self.time) / self.last_dt) if math.isfinite(until)
                     else MAX_BATCH)
            batch = max(1, min(ahead, cap - self.steps, MAX_BATCH))

    def _phase_sets(self) -> dict:
        return {"water": self.water.particles if self.water is not None else None,
                "soil": self.soil.particles if self.soil is not None else None}

    # ----------------------------------------------------------- read-out
    def sample_probes(self) -> bool:
        """Record the probe readings at the current time on the device; True when the
        block is full and must be read with ``read_probes`` before the next sample."""
        self._launch_sample()
        self.probe_rows += 1
        return self.probes_full()

    def probes_full(self) -> bool:
        """True when the probes' device block is full (read it with ``read_probes``)."""
        return self.probes is not None and self.probe_rows >= PROBE_BLOCK

    def read_probes(self) -> tuple[np.ndarray, np.ndarray]:
        """The samples recorded since the last read: their times (s) and readings,
        (rows, probes) in Pa, in config order; a sensor of finite size reads the mean of
        its points. A sample taken after a step that did not run (its gate closed: the
        batch went past a stop) repeats the time before it and is left out, as is the
        sample of a step that failed."""
        rows, self.probe_rows = self.probe_rows, 0
        times, readings, self.last_probe_time = self.probes.read(rows, self.last_probe_time,
                                                                 self.failed_at)
        return times, readings

    def counters(self) -> dict[str, int]:
        """With inflows or outflow: the water injected and removed so far, and the soil
        removed (a scene with soil and an outflow)."""
        out = {}
        if self.water is not None and self.water.dynamic:
            out["injected"] = int(self.inflows.injected[None]) if self.inflows else 0
            out["removed_water"] = int(self.water.removed[None])
        if self.soil is not None and self.soil.outflow:
            out["removed_soil"] = int(self.soil.removed[None])
        return out

    def water_state(self) -> dict[str, np.ndarray]:
        """Water fields in the scene's particle order (WaterPhase.state)."""
        return self.water.state(self._eos["rho0"], self._eos["c0"])

    def soil_state(self) -> dict[str, np.ndarray]:
        """Soil fields in the scene's particle order, float64 (SoilPhase.state)."""
        return self.soil.state(self.scene.soil.x)

    def wall_state(self) -> dict[str, np.ndarray]:
        if self.walls is None:
            return {"x": np.zeros((0, 2)), "p": np.zeros(0)}
        return self.walls.state()
