"""The simulation: a scene's phases composed, and the order of their passes in one step.

One step (leap-frog, E32; ρ and v live at half steps, x at whole steps, and the passes see
ρ and v predicted at the whole step) is one kernel launch (three with water on moving
soil: 1, 2 and 3–4 below, which compile faster apart) whose top-level loops are the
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
compile; the constants a course would tweak are run-time parameters. The same kernel
sorts the moving sets and fills the ghosts at reset (its modes): fewer kernels to compile.
"""
import math

import numpy as np
import taichi as ti

from ..core.backend import FieldReader, Launcher, close_field_tree
from ..core.deferral import held_stops
from ..core.grid import Grid
from ..core.kernels import SUPPORT
from ..core.neighbours import Neighbourhood
from ..core.transfer import Constants, FieldTransfer
from .checks import NO_FAILURE, Checks, InstabilityError, instability
from .coupling import InterfaceSums
from .inflow import Inflows
from .plan import Plan
from .probes import PROBE_BLOCK, Probes
from .readout import STATUS_COLUMN, ReadOut
from .series import SeriesSums
from .soil import SoilPhase
from .timestep import Clock
from .walls import GhostWalls
from .water import WaterPhase
from ..config.geometry import CELLS_PER_SUPPORT
from ..scene.build import Scene

__all__ = ["Simulation", "InstabilityError"]

MAX_BATCH = 1024       # steps launched before the status is read, at most
# what a launch of the step kernel does: a step, or a pass of the initial state (reset)
STEP, SORT, GHOSTS = 0, 1, 2
# the step's parts: one kernel holds them all, or (with soil) each its own (``_step``)
WATER_RATES, SOIL_RATES, ADVANCE = 1, 2, 4


def _step_parts(plan: Plan) -> list[int]:
    """The step's kernels, each a set of its parts: all in one, but with water on moving
    soil each phase's rates and the advance in kernels of their own. Taichi's compile time
    grows faster than a kernel: the erodible dam break's step compiles in 8 s as three
    kernels and in 11 s as one, and a launch costs ~0.05 ms."""
    if plan.has_water and plan.has_soil and not plan.rigid_skeleton:
        return [WATER_RATES, SOIL_RATES, ADVANCE]
    return [WATER_RATES | SOIL_RATES | ADVANCE]


@ti.data_oriented
class Simulation(ReadOut):
    """Fields and kernels of one scene. ``ti.init`` must have been called."""

    def __init__(self, scene: Scene, plan: Plan, *, real=ti.f32, deterministic: bool = True,
                 probes_every_step: bool = False):
        cfg = scene.cfg
        self.scene, self.plan, self.real = scene, plan, real
        self.h, self.dx = scene.h, cfg.numerics.dx
        self.grid = Grid(*scene.grid_bounds(), SUPPORT * scene.h, CELLS_PER_SUPPORT[scene.dim])
        self.nbr = Neighbourhood(self.grid, plan.kernel, scene.h)
        self.lifted_walls = plan.lifted_walls        # a gate rises: its ghosts move
        self.has_water, self.has_soil, self.has_walls = (plan.has_water, plan.has_soil,
                                                         plan.has_walls)
        self.has_inflow, self.has_probes = plan.has_inflow, plan.has_probes
        self.moving_soil = plan.has_soil and not plan.rigid_skeleton
        self.params = ti.Struct.field({               # the water's and the run's constants
            "rho0": real, "c0": real, "alpha": real, "beta": real, "delta": real, "mu": real,
            "gravity": ti.types.vector(scene.dim, real), "cfl": real, "force_cfl": real,
            "dt_viscous": real}, shape=())
        self._constants = Constants(self.params)      # set from the host in one launch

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
        close_field_tree()        # the solver's fields apart from the outputs' (for Vulkan)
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
        self._walls_placed = False                   # the ghosts' arrays on the device
        self._transfer = FieldTransfer()             # every initial array, in one launch
        self.compiled_passes: list[str] = []         # what the step kernel holds, compiled
        # the step and the probes' sampling, launched without Taichi's per-call checks
        self._step_parts = _step_parts(plan)
        self._launch_steps = [Launcher(self._step, "fii") for _ in self._step_parts]
        self._launch_sample = Launcher(self.probes.sample) if self.probes is not None else None
        self._status = FieldReader(self.clock.status)
        self.reset()

    def reset(self) -> None:
        """Put the particles back in the scene's initial state at t = 0 (the parameters set
        with :meth:`set_params` stay as they are)."""
        self.time, self.steps, self.particle_steps, self.last_dt = 0.0, 0, 0.0, 0.0
        self.probe_rows, self.last_probe_time, self.failed_at = 0, -math.inf, None
        writes = self.clock.initial_values()
        # the ghosts' arrays at the start, and a gate back where it started
        place_walls = self.walls is not None and (not self._walls_placed or self.gate_moved)
        if place_walls:
            writes += self.walls.initial_values(self.scene, with_volume=self.soil is not None)
        if self.water is not None:
            writes += self.water.initial_values(self.scene)
            if self.inflows is not None:
                writes += self.inflows.initial_values()
        if self.soil is not None:
            writes += self.soil.initial_values(self.scene.soil)
        if self.probes is not None:
            writes += self.probes.initial_values()
        self._transfer.write(writes + self._constants.initial_values())
        # each set in cell order (the fixed ones by kernels of their own: in the step their
        # sorts' empty loops would cost ~0.1 ms a step), then the ghosts' values at t = 0
        if place_walls:
            self.walls.particles.sort()
            if self.walls.cells_near is not None:
                self.walls.mark_cells_near()
        if self.soil is not None and not self.moving_soil:
            self.soil.particles.sort()
        self._launch_step(0.0, 0, SORT)
        if self.water is not None and self.walls is not None:
            self._launch_step(0.0, 0, GHOSTS)
        self._walls_placed, self.gate_moved = self.walls is not None, False

    def set_params(self, **values) -> None:
        """Set run-time constants (ρ_0, c_f0, α_Π, β_Π, δ, μ, g, C, C_f, viscous dt)."""
        if not math.isfinite(values.get("dt_viscous", 0.0)):
            values["dt_viscous"] = 1e30
        self._constants.set(**values)
        for key, value in values.items():
            if key in ("rho0", "c0"):        # the host's copy, at the fields' precision
                self._eos[key] = float(np.float32(value)) if self.real == ti.f32 \
                    else float(value)

    # ----------------------------------------------------------- the step
    @ti.kernel
    def _step(self, limit: ti.f64, cap: ti.i32, mode: ti.i32, parts: ti.template()):
        """One step (``mode`` STEP), every pass a loop at this kernel's top level, in the
        module's order; none runs where the clock's gate is closed (a failure, time ≥
        ``limit``, steps ≥ ``cap``). ``parts``: which of the step's parts (WATER_RATES,
        SOIL_RATES, ADVANCE) this kernel holds. Each pass is named as it compiles
        (``compiled_passes``: the plan's names). The other modes run only the initial
        state's sorts of the moving sets (SORT) or its ghosts (GHOSTS)."""
        go = self.clock.gate(limit, cap, ti.select(mode == STEP, 1, 0),
                             ti.static(bool(parts & WATER_RATES)))
        ghosts = ti.max(go, ti.select(mode == GHOSTS, 1, 0))    # the reset's passes' gates
        placing = ti.select(mode == SORT, 1, 0)
        if ti.static(self.has_water and parts & WATER_RATES):
            if ti.static(self.has_walls):
                ti.static(self._compiles("walls_from_water"))
                self.water.ghosts_from_water(ghosts)
            if ti.static(self.water.viscosity == "newtonian_stress"):
                ti.static(self._compiles("water_shear_stress"))
                self.water.shear_stress(go)
            ti.static(self._compiles("water_rates"))
            self.water.rates(go)
            if ti.static(self.water.renormalised_continuity):
                ti.static(self._compiles("renormalise_wall_continuity"))
                self.water.renormalise_wall_continuity(go)
        if ti.static(self.moving_soil and parts & SOIL_RATES):   # from the same state
            if ti.static(self.has_walls):
                ti.static(self._compiles("walls_from_soil"))
                self.soil.ghosts_from_soil(go)
            ti.static(self._compiles("soil_rates"))
            self.soil.rates(go)
        if ti.static(parts & ADVANCE):
            self._advance(go, placing)

    @ti.func
    def _advance(self, go, placing):
        """The step's last part: the one dt, kick and drift (E32–E33), the clock, a gate's
        rise, each moving set re-sorted by cell (at reset too), the status row."""
        if ti.static(self.has_water):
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
            self.water.particles.sort_by_cell(ti.max(go, placing))
            live += self.water.particles.count()
        if ti.static(self.has_soil):
            if ti.static(self.moving_soil):
                ti.static(self._compiles("soil_sort"))
                self.soil.particles.sort_by_cell(ti.max(go, placing))
            live += self.soil.particles.count()
        self.clock.close(go, live)

    def _launch_step(self, limit: float, cap: int, mode: int) -> None:
        """One launch of each of the step's kernels (``_step_parts``)."""
        for launch, parts in zip(self._launch_steps, self._step_parts):
            launch(limit, cap, mode, parts)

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
        with held_stops() as stops:        # a stop ends the stepping between two steps
            while not stops:
                if self.probes_every_step:
                    if self.probes_full():
                        raise RuntimeError("the probes' device block is full: "
                                           "read_probes() before stepping on")
                    batch = min(batch, PROBE_BLOCK - self.probe_rows)
                launch_step, launch_sample = self._launch_step, self._launch_sample
                done = 0
                for _ in range(batch):
                    launch_step(until, cap, STEP)
                    if self.probes_every_step:   # a launch of its own (solver/probes.py)
                        launch_sample()
                    done += 1
                    if stops:
                        break
                if self.probes_every_step:
                    self.probe_rows += done
                status = self.sync()
                if int(status[STATUS_COLUMN["failure"]]) != NO_FAILURE:
                    self.failed_at = self.time
                    raise instability(int(status[STATUS_COLUMN["failure"]]), self.steps,
                                      self.time, self._phase_sets())
                if self.time >= until or self.steps >= cap or self.probes_full():
                    break
                ahead = (math.ceil((until - self.time) / self.last_dt)
                         if math.isfinite(until) else MAX_BATCH)
                batch = max(1, min(ahead, cap - self.steps, MAX_BATCH))

    def _phase_sets(self) -> dict:
        return {"water": self.water.particles if self.water is not None else None,
                "soil": self.soil.particles if self.soil is not None else None}
