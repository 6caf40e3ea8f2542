"""The Taichi simulation: fields of the scene's particle sets and the passes of its plan.

One step (leap-frog, E32; ρ and v live at half steps, x at whole steps, and the
passes see ρ and v predicted at the whole step):

1. ``walls_from_water``  ghost p, ρ from the water around them (E30–E31, Adami 2012);
2. ``water_shear_stress`` τ = 2μė from the SPH velocity gradient (E10–E11, E21), if on;
3. ``water_rates``       dρ/dt and dv/dt in one fused neighbour loop (E2–E8, E12–E13);
4. ``water_leapfrog``    dt from E33 and the force/viscous limits, kick, drift (plus the
                         particle shift, if on), checks;
5. ``lift_walls``        a lifted gate's ghosts to where it stands at t_{n+1}, re-sorted
                         (scenes with a ``walls[].lift_speed`` only);
6. ``water_sort``        re-sort the water by cell for the next step.

With soil, ``SoilPhase`` (solver/soil.py) adds its passes between 3 and 4 and after 4; a
rigid porous skeleton (``materials.soil.skeleton``) adds none, its drag on the water being
part of ``water_rates``.

Only the passes of the plan are ever called, so only they compile. The constants a
course would tweak live in a parameter struct read at run time; the choices that
change the code (kernel, diffusion variant, which terms) are frozen ``ti.static``.
"""

import math
import numpy as np
import taichi as ti

from ..core.grid import Grid
from ..core.kernels import GRADIENT_PEAK, KERNELS, SUPPORT
from ..core.particles import ParticleSet
from ..physics import boundary, coupling, fluid, renormalisation, shifting
from ..scene.build import BUFFER, FLUID, Scene, wall_face
from .plan import Plan
from .soil import SoilPhase

# Codes of the stability checks (the first that applies to a particle is reported; of
# several failing particles, the lowest id).
FAILURES = {1: "a non-finite position, velocity, density or stress (NaN/inf)",
            2: "a particle faster than the sound speed (c_f0 for water, the P-wave speed "
               "for soil)",
            3: "a particle outside the domain",
            4: "a particle through a wall (past its first ghost layer)",
            5: "no free particle slot for an inflow's next particle: raise run.max_particles "
               "(or let water leave through domain.outflow)"}
_NO_FAILURE = 2**31 - 1
PHASE_NAMES = ("water", "soil")   # a failure's key: (id · 2 + phase) · 8 + code
# Cells of side 2h: a 3×3 block covers the support (measured as fast as cells of h).
CELLS_PER_SUPPORT = 1
PROBE_BLOCK = 256      # probe samples kept on the device between reads
PROBE_MODES = {"shepard": 0, "linear": 1, "wall_force": 2,    # how a probe point reads
               "soil_vertical_stress": 3}
PROBE_FIT_MIN_DET = 1e-3  # a linear probe fits a plane only where det M ≥ this · M_00³
HOLD_OFF_FACE = 0.4    # Δx: how far off a wall's face its tension may hold a particle


class InstabilityError(RuntimeError):
    """The run went unstable: says at which step and time, which particle, and why."""

    def __init__(self, step: int, time: float, particle: int, reason: str, position, velocity,
                 phase: str = "water"):
        self.step, self.time, self.particle, self.reason = step, time, particle, reason
        self.position, self.velocity, self.phase = position, velocity, phase
        super().__init__(
            f"unstable at step {step}, t = {time:.6g} s: {phase} particle {particle} "
            f"({reason}) at x = ({position[0]:.5g}, {position[1]:.5g}) m, "
            f"v = ({velocity[0]:.4g}, {velocity[1]:.4g}) m/s")


@ti.data_oriented
class Simulation:
    """Fields and kernels of one scene. ``ti.init`` must have been called."""

    def __init__(self, scene: Scene, plan: Plan, *, real=ti.f32, deterministic: bool = True):
        cfg = scene.cfg
        self.scene, self.plan, self.real = scene, plan, real
        self.h = scene.h
        self.support2 = (SUPPORT * scene.h) ** 2
        # Pairs closer than this are skipped: ∇W = x_ij W'/r is 0/0 at r = 0.
        self.min_r2 = (1e-6 * scene.h) ** 2
        self.w, self.dw = KERNELS[cfg.numerics.kernel]
        grid_lo, grid_hi = list(cfg.domain.min), list(cfg.domain.max)
        for k, (_, lo, hi) in enumerate(scene.solid_boxes):   # ghosts may reach past the
            rise = scene.wall_lifts[k][1]                      # domain, a gate above it
            grid_lo = [min(grid_lo[a], lo[a]) for a in range(2)]
            grid_hi = [max(grid_hi[0], hi[0]), max(grid_hi[1], hi[1] + rise)]
        self.grid = Grid(grid_lo, grid_hi, SUPPORT * scene.h, CELLS_PER_SUPPORT)
        self.domain_lo, self.domain_hi = tuple(cfg.domain.min), tuple(cfg.domain.max)
        # A particle is "inside a wall" once it is past the first ghost layer, half a
        # spacing behind the face: a centre on the face itself is still a fluid particle.
        m = 0.5 * cfg.numerics.dx
        self.solid_boxes = [((lo[0] + m, lo[1] + m), (hi[0] - m, hi[1] - m))
                            for _, lo, hi in scene.solid_boxes]
        self.has_walls = plan.has_walls
        # numerics.water_wall: "adami2012" (dummy particles, the default) or "mirror_ghosts"
        # (whose options are the ghost_sampling and wall_* keys)
        self.dummy_walls = cfg.numerics.water_wall == "adami2012"
        self.wall_viscosity = cfg.numerics.wall_viscosity()
        # mirror points, for the soil's ghosts and for the water's mirror ghosts
        self.ghost_mirrors = cfg.numerics.ghost_sampling == "mirror_point"
        self.mirror_sampling = self.ghost_mirrors and not self.dummy_walls
        self.geometric_normal = (cfg.numerics.wall_normal == "geometric"
                                 and not self.mirror_sampling and not self.dummy_walls)
        # wall_tension = "hold_off_face" (the default): particles at least this far off
        # the face keep their tension in the wall pair (the natural standoff is Δx/2).
        self.hold_tension = cfg.numerics.wall_tension == "hold_off_face"
        self.hold_distance = HOLD_OFF_FACE * cfg.numerics.dx
        self.lifted_walls = plan.lifted_walls        # a gate rises: its ghosts move
        self.has_inflow, self.has_outflow = plan.has_inflow, plan.has_outflow
        self.dynamic_water = plan.has_inflow or plan.has_outflow   # slots freed and reused
        self.gate_moved = False                      # since the ghosts were uploaded
        # the wall's own normal: for the geometric normal, the held tension, a moving gate
        self.ghost_normals = self.geometric_normal or self.hold_tension or self.lifted_walls
        # Where the velocity is mirrored about the wall's own normal, a corner ghost takes
        # the reflection through both walls instead (scene.mirror.wall_images).
        self.corner_images = self.geometric_normal or self.mirror_sampling
        # The water–ghost pair's gradient: with "capped", |dW/dr| never falls below its
        # peak as r shrinks (r is floored at where it peaks); 0 keeps the kernel's own.
        self.wall_gradient_r_min = (GRADIENT_PEAK[cfg.numerics.kernel] * scene.h
                                    if cfg.numerics.wall_gradient == "capped" else 0.0)
        self.use_diffusion = plan.density_diffusion != "none"
        self.use_fourtakas = plan.density_diffusion == "fourtakas2019"
        self.wall_diffusion = self.use_diffusion and cfg.numerics.wall_density_diffusion
        self.viscosity = plan.laminar_viscosity
        self.shifting = cfg.numerics.particle_shifting == "sun2017"
        # compiled in: as run-time parameters they cost 50% of the step at H/Δx = 80
        self.shift_a = float(cfg.numerics.shifting_coefficient)
        self.shift_r = float(cfg.numerics.shifting_anti_clustering)
        self.dx = cfg.numerics.dx
        # numerics.wall_continuity: water with ghosts in its kernel takes tr(G B⁻¹).
        self.renormalised_continuity = (plan.has_walls
                                        and cfg.numerics.wall_continuity == "renormalised")

        water = cfg.materials.water
        self.has_water = plan.has_water
        self.coupled = plan.coupled          # water and soil: shared momentum and seepage
        self.rigid_skeleton = plan.rigid_skeleton    # the soil fixed, porous: seepage only
        # numerics.interface_stress = "water_pressure": a water–soil pair carries the water's
        # pressure, continued hydrostatically to the soil particle
        self.interface_water_pressure = cfg.numerics.interface_stress == "water_pressure"
        self.params = ti.Struct.field({
            "rho0": real, "c0": real, "alpha": real, "beta": real, "delta": real, "mu": real,
            "gravity": ti.types.vector(2, real), "cfl": real, "force_cfl": real,
            "dt_viscous": real}, shape=())
        self.dt = ti.field(real, shape=())
        self.dt_prev = ti.field(real, shape=())
        self.kick = ti.field(real, shape=())        # ½(dt_prev + dt), for the soil's leap-frog
        self.max_speed2 = ti.field(real, shape=())
        self.max_accel2 = ti.field(real, shape=())
        self.failure = ti.field(ti.i32, shape=())

        self.water = None
        if plan.has_water:
            self._add_water_fields(scene, real, deterministic)

        self.walls = None
        if plan.has_walls:
            self._add_wall_fields(scene, real, deterministic)
        # the soil's fields and kernels, only in a scene with soil (solver/soil.py)
        self.soil = SoilPhase(self, scene, plan, real, deterministic) if plan.has_soil else None
        if plan.has_walls:
            self._upload_walls(scene)
        self._add_probes(cfg, scene, plan, real)

        if plan.has_water:
            self.set_params(rho0=water.density, c0=plan.sound_speed.value,
                            alpha=water.artificial_alpha, beta=water.artificial_beta,
                            delta=cfg.numerics.delta, mu=water.dynamic_viscosity)
        self.set_params(gravity=cfg.numerics.gravity, cfl=cfg.numerics.cfl,
                        force_cfl=cfg.numerics.force_cfl, dt_viscous=plan.limits.viscous)
        self.reset()
        self._step_launches = self._bind_step()

    def _add_water_fields(self, scene, real, deterministic) -> None:
        if self.dynamic_water:             # inflows add water, the outflow frees its slots
            self.water = ParticleSet("water", scene.water_capacity, self.grid, deterministic,
                                     count=scene.water.count)
            self.injected = ti.field(ti.i32, shape=())    # freed from a buffer, in all
            self.removed = ti.field(ti.i32, shape=())     # left through the outflow
            k = max(len(scene.inflows), 1)
            self.inflow_exit = ti.Vector.field(2, real, shape=k)
            self.inflow_velocity = ti.Vector.field(2, real, shape=k)
            self.inflow_back = ti.Vector.field(2, real, shape=k)   # one buffer length back
            for i, f in enumerate(scene.inflows):
                self.inflow_exit[i] = f.exit
                self.inflow_velocity[i] = (f.speed * f.direction[0], f.speed * f.direction[1])
                self.inflow_back[i] = (-f.length * f.direction[0], -f.length * f.direction[1])
        else:
            self.water = ParticleSet("water", scene.water.count, self.grid, deterministic)
        wp = self.water
        wp.add("x", real, (2,), state=True)          # x^n
        wp.add("v", real, (2,), state=True)          # v^n, predicted (what the passes see)
        wp.add("rho", real, state=True)              # ρ^n, predicted
        wp.add("v_half", real, (2,), state=True)     # v^{n-1/2}, leap-frog's own
        wp.add("rho_half", real, state=True)         # ρ^{n-1/2}
        wp.add("mass", real, state=True)
        wp.add("dv", real, (2,))
        wp.add("drho", real)
        if self.viscosity == "newtonian_stress":
            wp.add("tau", real, (2, 2))
        if self.shifting:
            wp.add("shift", real, (2,))                  # its direction, from water_rates
        if self.renormalised_continuity:                 # from water_rates, for its own pass
            wp.add("wall_adjacent", ti.i32)              # 1: ghosts in the kernel
            wp.add("drho_plain", real)                   # the continuity sum as written

    def _add_wall_fields(self, scene, real, deterministic) -> None:
        self.walls = ParticleSet("walls", scene.wall_x.shape[0], self.grid, deterministic)
        self.walls.add("x", real, (2,), state=True)
        self.walls.add("mass", real, state=True)
        if self.ghost_mirrors:
            self.walls.add("x_mirror", real, (2,), state=True)
        if self.ghost_normals:
            self.walls.add("normal", real, (2,), state=True)
        if self.hold_tension:
            self.walls.add("depth", real, state=True)     # ghost's distance behind the face
        if self.corner_images:
            self.walls.add("corner", ti.i32, state=True)  # 1: mirrored through a corner
        if self.lifted_walls:
            # each ghost's box (scene.solid_boxes); per box its lift so far, this step's
            # rise, and the velocity that rise gives the ghost images (lift_walls)
            self.walls.add("box", ti.i32, state=True)
            n_boxes = len(scene.solid_boxes)
            self.box_lift = ti.field(real, shape=n_boxes)
            self.box_rise = ti.field(real, shape=n_boxes)
            self.box_velocity = ti.Vector.field(2, real, shape=n_boxes)
            self.box_speed = ti.field(real, shape=n_boxes)
            self.box_height = ti.field(real, shape=n_boxes)
            lifts = np.array(scene.wall_lifts, dtype=np.float64).reshape(n_boxes, 2)
            self.box_speed.from_numpy(lifts[:, 0].astype(_np(real)))
            self.box_height.from_numpy(lifts[:, 1].astype(_np(real)))
        self.walls.add("p", real)
        self.walls.add("rho", real)
        self.walls.add("v", real, (2,))

    def _upload_walls(self, scene) -> None:
        """The ghosts' fixed arrays (every phase has added its fields by now), in cell order."""
        density = (scene.cfg.materials.water or scene.cfg.materials.soil).density
        ghost_arrays = dict(x=scene.wall_x, mass=density * scene.wall_volume)
        if self.soil is not None:
            ghost_arrays["volume"] = scene.wall_volume
        if self.ghost_mirrors:
            ghost_arrays["x_mirror"] = scene.wall_mirror
        if self.ghost_normals:
            ghost_arrays["normal"] = scene.wall_normals
        if self.hold_tension:
            ghost_arrays["depth"] = scene.wall_depths
        if self.corner_images:
            ghost_arrays["corner"] = scene.wall_corners.astype(np.int32)
        if self.lifted_walls:
            ghost_arrays["box"] = scene.wall_box.astype(np.int32)
        self.walls.upload(**ghost_arrays)
        self.walls.sort()

    def _add_probes(self, cfg, scene, plan, real) -> None:
        self.probe_names = [p.name for p in cfg.probes]
        # which readers _sample_probes compiles: those of the phases the scene has
        self.probe_water, self.probe_soil = self.water is not None, self.soil is not None
        self.probe_rows = 0
        if plan.has_probes:
            # Every point every probe samples; a sensor of finite size owns several, whose
            # mean is its reading (``read_probes``).
            points = [p.points() for p in cfg.probes]
            self.probe_counts = np.array([len(q) for q in points])
            self.probe_owner = np.repeat(np.arange(len(points)), self.probe_counts)
            self.probe_x = ti.Vector.field(2, real, shape=len(self.probe_owner))
            self.probe_mode = ti.field(ti.i32, shape=len(self.probe_owner))
            self.probe_mode.from_numpy(np.repeat(
                np.array([PROBE_MODES[p.quantity if p.quantity != "pressure"
                                      else p.interpolation] for p in cfg.probes],
                         dtype=np.int32), self.probe_counts))
            # A wall_force probe's face (one point each, its centre): the direction along
            # it, the normal into the wall, and where its ghosts' band starts and ends
            # along it (scene.build.wall_face).
            faces = [wall_face(p, cfg, scene.wall_x) if p.quantity == "wall_force"
                     else ((0.0, 0.0), (0.0, 0.0), 0.0, 1.0) for p in cfg.probes]
            faces = [f for f, n in zip(faces, self.probe_counts) for _ in range(n)]
            self.probe_face = ti.Vector.field(6, real, shape=len(self.probe_owner))
            self.probe_face.from_numpy(np.array([[*t, *n, lo, hi] for t, n, lo, hi in faces],
                                                dtype=_np(real)))
            # Samples stay on the device until read in blocks: one read per step would
            # cost more than the sampling itself.
            self.probe_p = ti.field(real, shape=(PROBE_BLOCK, len(self.probe_owner)))
            self.probe_x.from_numpy(np.array([x for q in points for x in q], dtype=_np(real)))

    def reset(self) -> None:
        """Put the particles back in the scene's initial state at t = 0 (the parameters set
        with :meth:`set_params` stay as they are)."""
        self.time, self.steps = 0.0, 0
        self.dt_prev[None] = 0.0
        if self.lifted_walls and self.gate_moved:     # the gate back where it started
            self._upload_walls(self.scene)
            self.box_lift.fill(0.0)
            self.box_velocity.fill(0.0)
        self.gate_moved = False
        if self.water is not None:
            w = self.scene.water
            arrays = dict(x=w.x, v=w.v, rho=w.rho, v_half=w.v, rho_half=w.rho, mass=w.mass)
            if self.dynamic_water:
                arrays["kind"] = self.scene.water_kind.astype(np.int32)
                self.injected[None] = 0
                self.removed[None] = 0
            self.water.upload(**arrays)
            self.water.sort()
            if self.walls is not None:           # ghost values at t = 0, for the outputs
                self.walls_from_water(self.walls.n)
        if self.soil is not None:
            self.soil.upload(self.scene.soil)

    # ----------------------------------------------------------- parameters
    def set_params(self, **values) -> None:
        """Set run-time constants (ρ_0, c_f0, α_Π, β_Π, δ, μ, g, C, C_f, viscous dt)."""
        for key, value in values.items():
            if key == "dt_viscous" and not math.isfinite(value):
                value = 1e30
            setattr(self.params[None], key, value)

    # ----------------------------------------------------------- the step
    def _bind_step(self) -> tuple:
        """The step's kernel launches, in order, bound once: (kernel, particle count) for
        the passes up to the rates and for the kick and drift, then each moving set's
        sort, and the fields dt and failure. A count is a number, or for a dynamic set
        (inflows, outflow) a call that reads its live count at each step. Each attribute
        read of a data-oriented object is a Python call (Taichi's __getattribute__):
        looking every kernel and count up anew at each step cost 0.1 ms a launch here."""
        water, walls, soil = self.water, self.walls, self.soil
        moving_soil = soil is not None and not self.rigid_skeleton

        def count(particles):
            return (lambda: particles.n) if particles.dynamic else particles.n

        rates, moves, sorts = [], [], []
        if water is not None:
            n = count(water)
            if walls is not None:
                rates.append((self.walls_from_water, walls.n))
            if self.viscosity == "newtonian_stress":
                rates.append((self.water_shear_stress, n))
            rates.append((self.water_rates, n))
            if self.renormalised_continuity:
                rates.append((self.renormalise_wall_continuity, n))
            moves.append((self.water_leapfrog, n))         # the one dt, then kick and drift
            if self.has_inflow:
                moves.append((self.advance_inflows, n))
            sorts.append(water.bound_sort())
        if moving_soil:                          # both phases' rates from the same state
            rates += soil.rate_launches(count)
            moves += soil.move_launches(count)
            sorts.append(soil.particles.bound_sort())
        return rates + moves, sorts, self.dt, self.failure, self.lifted_walls

    def step(self) -> float:
        """Advance one leap-frog step; returns its dt. Raises InstabilityError."""
        launches, sorts, dt_field, failure_field, lifted_walls = self._step_launches
        for kernel, n in launches:
            kernel(n() if callable(n) else n)
        dt = float(dt_field[None])
        self.time += dt
        self.steps += 1
        failure = int(failure_field[None])
        if failure != _NO_FAILURE:
            self._raise_instability(failure)
        if lifted_walls:                         # the gate to where it is at t_{n+1}
            self.lift_walls(self.walls.n, self.time)
            self.walls.sort()
            self.gate_moved = True
        for sort in sorts:
            sort()
        return dt

    def _raise_instability(self, key: int):
        rest, code = divmod(key, 8)
        particle, phase = divmod(rest, 2)
        particles = self.water if phase == 0 else self.soil.particles
        used = int(particles.total[None]) if particles.dynamic else particles.n
        ids, x, v = (f.to_numpy()[:used] for f in (particles.id, particles.x, particles.v))
        row = int(np.flatnonzero(ids == particle)[0])
        raise InstabilityError(self.steps, self.time, particle, FAILURES[code],
                               x[row], v[row], PHASE_NAMES[phase])

    @ti.func
    def failure_key(self, particle_id, phase, code):
        """What a failing particle writes (the smallest key wins): (id · 2 + phase) · 8 +
        code, phase 0 for water and 1 for soil."""
        return (particle_id * 2 + phase) * 8 + code

    @ti.func
    def _failure_code(self, x, v, rho, speed_limit, finite_stress):
        """The stability check of one particle after its drift (FAILURES: 0 when it passes):
        non-finite values, faster than ``speed_limit``, outside the domain, inside a wall."""
        code = 0
        speed2 = v.norm_sqr()
        if not (self._finite(speed2) and self._finite(x[0]) and self._finite(x[1])
                and self._finite(rho) and finite_stress):
            code = 1
        elif speed2 > speed_limit * speed_limit:
            code = 2
        elif not (self.domain_lo[0] <= x[0] <= self.domain_hi[0]
                  and self.domain_lo[1] <= x[1] <= self.domain_hi[1]):
            code = 3
        else:
            for k in ti.static(range(len(self.solid_boxes))):
                lo, hi = ti.static(self.solid_boxes[k])
                lift = 0.0
                if ti.static(self.lifted_walls):
                    lift = self.box_lift[k]
                if lo[0] < x[0] < hi[0] and lo[1] + lift < x[1] < hi[1] + lift:
                    code = 4
        return code

    @ti.kernel
    def lift_walls(self, n_walls: ti.i32, time: ti.f64):
        """A gate (``walls[].lift_speed``): each lifted box stands at min(U t, its lift
        height) above where it started; its ghosts and their mirror points rise by this
        step's share, and its velocity (0, rise/dt) is what ``advancing_wall_velocity``
        reads. A box that has stopped rises no more."""
        dt = self.dt[None]
        for b in range(self.box_lift.shape[0]):
            lift = ti.cast(ti.min(self.box_speed[b] * time, self.box_height[b]), self.real)
            rise = ti.max(lift - self.box_lift[b], 0.0)
            self.box_rise[b] = rise
            self.box_lift[b] = lift
            self.box_velocity[b] = ti.Vector([0.0, rise / dt], self.real)
        for g in range(n_walls):
            up = ti.Vector([0.0, self.box_rise[self.walls.box[g]]], self.real)
            self.walls.x[g] += up
            if ti.static(self.ghost_mirrors):
                self.walls.x_mirror[g] += up

    @ti.func
    def advancing_wall_velocity(self, g):
        """The part of ghost g's wall velocity that advances on the particles,
        max(u·n, 0) n, with u the velocity of its box (lift_walls; 0 for a fixed wall) and n
        the wall's normal towards the particles. A wall that advances pushes: a dummy
        particle moves with it, a mirror image takes 2 u_n - ṽ_n (no penetration of a
        moving wall). One that recedes, as a lifted gate's bottom does, is a wall at rest
        where it now stands and never sucks the water or the soil after it (the image about
        u would recede at 2u, and its continuity pull water into the gap as a jet faster
        than the head drives: a column released by a gate lifted at 4 m/s then ran 20%
        ahead of one whose gate was removed). The tangential motion of a gate changes
        nothing at a free-slip wall, and the gate touches the bed with its bottom face
        only."""
        advance = ti.Vector.zero(self.real, 2)
        if ti.static(self.lifted_walls):
            u, n = self.box_velocity[self.walls.box[g]], self.walls.normal[g]
            advance = ti.max(u.dot(n), 0.0) * n
        return advance

    # ----------------------------------------------------------- kernels
    @ti.func
    def _grad_w(self, x_ij, r):
        return x_ij * (self.dw(r, self.h) / r)

    @ti.kernel
    def walls_from_water(self, n_walls: ti.i32):
        """E30–E31: each ghost's pressure by Shepard interpolation of the water around its
        sampling point s, with the Adami et al. (2012) hydrostatic term,
        p_g = Σ [p_j + ρ_j g·(x_g - x_j)] W_sj V_j / Σ W_sj V_j, and ρ_g from the EOS (E8).

        - ``water_wall = "adami2012"`` (the default): dummy particles. s is the ghost
          itself (above a free surface p_g < 0, which only a held pair sees:
          ``_wall_pair_acceleration``), and v_g is the wall's own velocity (0, or a gate's
          as it advances: ``advancing_wall_velocity``), which the continuity sees; free
          slip, since no viscous term acts with the wall.
        - ``"mirror_ghosts"``: s is the ghost's mirror point x_m across the wall
          (``ghost_sampling = "mirror_point"``: Marrone et al. 2011's fixed ghost points) or
          the ghost (``"ghost_position"``), and v_g the interpolated water velocity ṽ with
          its normal part mirrored, v_g = ṽ - 2 (ṽ·n) n, n towards the water (x_m - x_g, the
          wall's own normal, with mirror points or ``wall_normal = "geometric"``; else
          Σ_j V_j ∇_g W_gj), so the water sees the tangential flow continue into the wall
          and the normal flow reflected; with the wall's own normal, a ghost mirrored
          through a corner takes v_g = -ṽ, the image through both walls."""
        for g in range(n_walls):
            prm = self.params[None]
            xg = self.walls.x[g]
            xs = xg
            if ti.static(self.mirror_sampling):
                xs = self.walls.x_mirror[g]
            cx, cy = self.grid.cell_coords(xs)
            weight_sum, pressure_sum = 0.0, 0.0
            velocity_sum = ti.Vector.zero(self.real, 2)
            toward_water = xs - xg
            if ti.static(self.geometric_normal):
                toward_water = self.walls.normal[g]
            for dy in range(-self.grid.reach, self.grid.reach + 1):
                begin, end = self.water.cells.row_range(cx, cy, dy)
                for j in range(begin, end):
                    x_sj = xs - self.water.x[j]
                    r2 = x_sj.norm_sqr()
                    if r2 < self.support2:
                        rho_j = self.water.rho[j]
                        volume_j = self.water.mass[j] / rho_j
                        r = ti.sqrt(r2)
                        wt = boundary.shepard_weight(self.w(r, self.h), volume_j)
                        weight_sum += wt
                        pressure_sum += fluid.linear_eos_pressure(rho_j, prm.rho0, prm.c0) * wt
                        pressure_sum += boundary.adami_hydrostatic_term(
                            rho_j, xg - self.water.x[j], prm.gravity, wt)
                        if ti.static(not self.dummy_walls):
                            velocity_sum += self.water.v[j] * wt
                        if ti.static(not self.mirror_sampling and not self.geometric_normal
                                     and not self.dummy_walls):
                            if r2 > 0.0:
                                toward_water += volume_j * self._grad_w(x_sj, r)
            p = 0.0
            v = ti.Vector.zero(self.real, 2)
            if ti.static(self.dummy_walls):
                if weight_sum > 0.0:
                    p = pressure_sum / weight_sum
                if ti.static(self.lifted_walls):
                    v = self.advancing_wall_velocity(g)
            elif weight_sum > 0.0:
                through_corner = False
                if ti.static(self.corner_images):
                    through_corner = self.walls.corner[g] != 0
                p = pressure_sum / weight_sum
                v = boundary.free_slip_ghost_velocity(velocity_sum / weight_sum, toward_water,
                                                      through_corner)
                if ti.static(self.lifted_walls):     # a gate that advances pushes
                    v += 2.0 * self.advancing_wall_velocity(g)
            self.walls.p[g] = p
            self.walls.rho[g] = prm.rho0 + p / (prm.c0 * prm.c0)
            self.walls.v[g] = v

    @ti.kernel
    def water_shear_stress(self, n: ti.i32):
        """E21 velocity gradient over the water (free slip: walls left out), then
        τ = 2 μ ė (E10–E11)."""
        for i in range(n):
            xi, vi = self.water.x[i], self.water.v[i]
            cx, cy = self.grid.cell_coords(xi)
            grad_v = ti.Matrix.zero(self.real, 2, 2)
            for dy in range(-self.grid.reach, self.grid.reach + 1):
                begin, end = self.water.cells.row_range(cx, cy, dy)
                for j in range(begin, end):
                    x_ij = xi - self.water.x[j]
                    r2 = x_ij.norm_sqr()
                    if self.min_r2 < r2 < self.support2:      # j = i has r2 = 0
                        grad_w = self._grad_w(x_ij, ti.sqrt(r2))
                        volume_j = self.water.mass[j] / self.water.rho[j]
                        grad_v += fluid.velocity_gradient_term(volume_j, self.water.v[j] - vi,
                                                               grad_w)
            self.water.tau[i] = fluid.newtonian_shear_stress(grad_v, self.params[None].mu)

    @ti.kernel
    def water_rates(self, n: ti.i32):
        """dρ/dt and dv/dt of each water particle in one loop over its neighbours:
        continuity and momentum (E2) with the linear EOS (E8), Monaghan's artificial
        viscosity (E3–E6), δ-SPH diffusion (E12–E13) among water only, laminar
        viscosity (E10–E11 or Morris 1997), and the ghost walls, free slip (no laminar
        stress): pressure and continuity with the ghost's velocity from
        ``walls_from_water`` (``_wall_pair_acceleration``). With ``wall_gradient =
        "capped"`` the pair's |dW/dr| is held at the peak for r inside it. With
        ``particle_shifting = "sun2017"`` the same loop sums the shift's direction over water
        and ghosts (physics/shifting.py), which the leap-frog applies. With ``wall_continuity
        = "renormalised"`` it marks the water with ghosts in its kernel and keeps that
        water's continuity sum apart, for ``renormalise_wall_continuity``."""
        self.max_speed2[None] = 0.0
        self.max_accel2[None] = 0.0
        for i in range(n):
            prm = self.params[None]
            xi, vi, rho_i = self.water.x[i], self.water.v[i], self.water.rho[i]
            p_i = fluid.linear_eos_pressure(rho_i, prm.rho0, prm.c0)
            tau_i = ti.Matrix.zero(self.real, 2, 2)
            if ti.static(self.viscosity == "newtonian_stress"):
                tau_i = self.water.tau[i]
            cx, cy = self.grid.cell_coords(xi)
            acc = prm.gravity
            drho, diffusion = 0.0, 0.0
            # Particle shifting (if on): Σ [1 + R (W/W(Δx))^n] ∇W V, B_i and Σ ∇W V.
            grad_c = ti.Vector.zero(self.real, 2)
            kernel_gradient_sum = ti.Vector.zero(self.real, 2)
            b_i = ti.Matrix.zero(self.real, 2, 2)            # B_i (renormalisation.py)
            w_dx = self.w(self.dx, self.h)
            ghost_in_kernel = False        # for the renormalised wall continuity
            for dy in range(-self.grid.reach, self.grid.reach + 1):
                begin, end = self.water.cells.row_range(cx, cy, dy)
                for j in range(begin, end):
                    x_ij = xi - self.water.x[j]
                    r2 = x_ij.norm_sqr()
                    if self.min_r2 < r2 < self.support2:      # j = i has r2 = 0
                        r = ti.sqrt(r2)
                        grad_w = self._grad_w(x_ij, r)
                        rho_j, mass_j = self.water.rho[j], self.water.mass[j]
                        volume_j = mass_j / rho_j
                        v_ij = vi - self.water.v[j]
                        p_j = fluid.linear_eos_pressure(rho_j, prm.rho0, prm.c0)
                        drho += fluid.continuity_term(rho_i, volume_j, v_ij, grad_w)
                        acc += fluid.pressure_acceleration(p_i, p_j, rho_i, rho_j, mass_j, grad_w)
                        pi_ij = fluid.monaghan_pi(v_ij, x_ij, r2, self.h, prm.c0,
                                                  0.5 * (rho_i + rho_j), prm.alpha, prm.beta)
                        acc -= mass_j * pi_ij * grad_w
                        if ti.static(self.use_diffusion):
                            rho_h_ji = 0.0
                            if ti.static(self.use_fourtakas):
                                rho_h_ji = fluid.hydrostatic_density_difference(
                                    x_ij, prm.gravity, prm.rho0, prm.c0)
                            diffusion += fluid.delta_sph_term(rho_i, rho_j, rho_h_ji, x_ij, r2,
                                                              self.h, volume_j, grad_w)
                        if ti.static(self.viscosity == "newtonian_stress"):
                            acc += fluid.stress_acceleration(tau_i, self.water.tau[j], rho_i,
                                                             rho_j, mass_j, grad_w)
                        if ti.static(self.viscosity == "morris1997"):
                            acc += fluid.morris_viscous_acceleration(
                                prm.mu, rho_i, rho_j, mass_j, v_ij, x_ij, r2, self.h, grad_w)
                        if ti.static(self.shifting):
                            grad_c += shifting.concentration_gradient_term(
                                self.w(r, self.h), w_dx, volume_j, grad_w, self.shift_r)
                            kernel_gradient_sum += volume_j * grad_w
                            b_i += renormalisation.renormalisation_term(volume_j, x_ij, grad_w)
            if ti.static(self.has_walls):
                for dy in range(-self.grid.reach, self.grid.reach + 1):
                    begin, end = self.walls.cells.row_range(cx, cy, dy)
                    for g in range(begin, end):
                        x_ig = xi - self.walls.x[g]
                        r2 = x_ig.norm_sqr()
                        if self.min_r2 < r2 < self.support2:
                            r = ti.sqrt(r2)
                            grad_w = self._wall_grad_w(x_ig, r)
                            rho_g, mass_g = self.walls.rho[g], self.walls.mass[g]
                            v_ig = vi - self.walls.v[g]
                            drho += fluid.continuity_term(rho_i, mass_g / rho_g, v_ig, grad_w)
                            acc += self._wall_pair_acceleration(p_i, rho_i, x_ig, v_ig, r2, g,
                                                                grad_w)
                            if ti.static(self.wall_diffusion):
                                rho_h_gi = 0.0
                                if ti.static(self.use_fourtakas):
                                    rho_h_gi = fluid.hydrostatic_density_difference(
                                        x_ig, prm.gravity, prm.rho0, prm.c0)
                                diffusion += fluid.delta_sph_term(
                                    rho_i, rho_g, rho_h_gi, x_ig, r2, self.h, mass_g / rho_g,
                                    grad_w)
                            if ti.static(self.renormalised_continuity):
                                ghost_in_kernel = True
                            if ti.static(self.shifting):      # the kernel's own gradient
                                grad_w_ig = self._grad_w(x_ig, r)
                                volume_g = mass_g / rho_g
                                grad_c += shifting.concentration_gradient_term(
                                    self.w(r, self.h), w_dx, volume_g, grad_w_ig, self.shift_r)
                                kernel_gradient_sum += volume_g * grad_w_ig
                                b_i += renormalisation.renormalisation_term(volume_g, x_ig,
                                                                            grad_w_ig)
            if ti.static(self.coupled):
                drho_soil, acc_soil = self._interface_sums(
                    self.soil.particles, xi, vi, rho_i,
                    -p_i * ti.Matrix.identity(self.real, 2), cx, cy)
                drho += drho_soil
                acc += acc_soil
            if ti.static(self.renormalised_continuity):
                self.water.wall_adjacent[i] = ti.cast(ghost_in_kernel, ti.i32)
                self.water.drho_plain[i] = drho
            if ti.static(self.use_diffusion):
                drho += prm.delta * self.h * prm.c0 * diffusion
            self.water.dv[i] = acc
            self.water.drho[i] = drho
            if ti.static(self.shifting):
                self.water.shift[i] = shifting.shift_direction(grad_c, b_i, kernel_gradient_sum,
                                                               self.h)
            ti.atomic_max(self.max_speed2[None], vi.norm_sqr())    # for the next dt (E33)
            ti.atomic_max(self.max_accel2[None], acc.norm_sqr())

    @ti.func
    def _interface_sums(self, others: ti.template(), xi, vi, rho_i, sigma_i, cx, cy):
        """What the particles of the other phase (``others``: the soil around a water
        particle, or the water around a soil one) do to particle i in a coupled scene:
        physics.coupling.interface_pair summed over them, with the water's α_Π and β_Π and
        the mean of both sound speeds; the water's σ_j = -p_j I from its EOS (E8). With
        ``numerics.interface_stress = "water_pressure"`` (the default) the pair's soil side
        carries the water's stress continued to it (coupling.water_stress_continued) in
        place of the soil's own, the same on both sides of the pair, so what one gains the
        other loses; with "both", each side's own stress (E2 as written). Returns
        (dρ_i/dt, dv_i/dt) shares. The other phase does not enter i's strain rate or its
        diffusion: each phase keeps its own. With a rigid porous skeleton
        (``materials.soil.skeleton``) only the water calls it, and takes the seepage drag
        alone (coupling.porous_skeleton_pair), a soil particle at its own position included:
        the drag weighs with W, not its gradient."""
        prm, sprm = self.params[None], self.soil.params[None]
        c_mean = 0.5 * (prm.c0 + sprm.sound_speed)
        drho = 0.0
        acc = ti.Vector.zero(self.real, 2)
        for dy in range(-self.grid.reach, self.grid.reach + 1):
            begin, end = others.cells.row_range(cx, cy, dy)
            for j in range(begin, end):
                x_ij = xi - others.x[j]
                r2 = x_ij.norm_sqr()
                if ti.static(self.rigid_skeleton):          # water through fixed pores
                    if r2 < self.support2:
                        acc += coupling.porous_skeleton_pair(
                            rho_i, others.rho[j], others.mass[j], vi - others.v[j],
                            self.w(ti.sqrt(r2), self.h), sprm.gamma_water, sprm.porosity,
                            sprm.permeability)
                elif self.min_r2 < r2 < self.support2:
                    r = ti.sqrt(r2)
                    rho_j = others.rho[j]
                    sigma_j = ti.Matrix.zero(self.real, 2, 2)
                    sigma_pair_i = sigma_i       # what i's side of the pair carries
                    if ti.static(others.name == "soil"):
                        sigma_j = others.sigma[j]
                        if ti.static(self.interface_water_pressure):   # i water, j soil
                            sigma_j = coupling.water_stress_continued(sigma_i, rho_i,
                                                                      prm.gravity, -x_ij)
                    else:
                        sigma_j = -fluid.linear_eos_pressure(rho_j, prm.rho0, prm.c0) \
                            * ti.Matrix.identity(self.real, 2)
                        if ti.static(self.interface_water_pressure):   # i soil, j water
                            sigma_pair_i = coupling.water_stress_continued(sigma_j, rho_j,
                                                                           prm.gravity, x_ij)
                    d, a = coupling.interface_pair(
                        sigma_pair_i, sigma_j, rho_i, rho_j, others.mass[j], x_ij, vi - others.v[j],
                        r2, self.h, self._grad_w(x_ij, r), self.w(r, self.h), c_mean,
                        prm.alpha, prm.beta, sprm.gamma_water, sprm.porosity,
                        sprm.permeability)
                    drho += d
                    acc += a
        return drho, acc

    @ti.func
    def _wall_grad_w(self, x_ig, r):
        """∇W of a water–ghost pair: the kernel's own, or with ``wall_gradient = "capped"``
        |dW/dr| held at its peak for r inside it."""
        return x_ig * (self.dw(ti.max(r, self.wall_gradient_r_min), self.h) / r)

    @ti.func
    def _wall_pair_acceleration(self, p_i, rho_i, x_ig, v_ig, r2, g, grad_w):
        """What ghost g does to the momentum of a water particle at x_i = x_g + x_ig
        (E2 with σ = -p I). The wall never pulls: the ghost's pressure is taken ≥ 0, and
        with mirror ghosts the particle's too, except, with ``wall_tension =
        "hold_off_face"`` (the default), for a particle at least 0.4 Δx off the face that
        moves away from the ghost: that pair keeps both as they are, so the wall holds the
        water as it separates, the dummy's extrapolated tension included (a still tank's
        surface row by a side wall, pushed off it by its own pressure against the dry
        dummies above, is held where it is: without, the tank at H/Δx = 10 starts with
        speeds of 1.3% of sqrt(gH), 0.3% with). E3–E6 acts with mirror ghosts'
        ``wall_artificial_viscosity``. One place for the wall's force on the water, which
        ``water_rates`` steps and a ``wall_force`` probe reads."""
        prm = self.params[None]
        rho_g, mass_g = self.walls.rho[g], self.walls.mass[g]
        p_pair_i, p_pair_g = p_i, self.walls.p[g]
        held = False
        if ti.static(self.hold_tension):
            # Held: off the face and leaving this ghost (v_ig·x_ig > 0), so the pull only
            # slows that pair's separation and never draws a particle in. A wall that only
            # pushes lets its continuity term stretch water it does not hold; holding
            # tension any closer, or for approaching particles too, draws water through
            # the floor after the impact (benchmarks/WALL_STUDY.md).
            off_face = x_ig.dot(self.walls.normal[g]) - self.walls.depth[g]
            held = off_face >= self.hold_distance and v_ig.dot(x_ig) > 0.0
        if not held:
            p_pair_g = ti.max(p_pair_g, 0.0)
            if ti.static(not self.dummy_walls):
                p_pair_i = ti.max(p_pair_i, 0.0)
        acc = fluid.pressure_acceleration(p_pair_i, p_pair_g, rho_i, rho_g, mass_g, grad_w)
        if ti.static(self.wall_viscosity):
            v_pair = v_ig            # mirror ghosts: the tangential parts cancel already
            if ti.static(self.dummy_walls):   # dummies: the velocity relative to the wall,
                n_g = self.walls.normal[g]    # its normal part only (the wall stays free-slip)
                v_pair = v_ig.dot(n_g) * n_g
            pi_ig = fluid.monaghan_pi(v_pair, x_ig, r2, self.h, prm.c0, 0.5 * (rho_i + rho_g),
                                      prm.alpha, prm.beta)
            acc -= mass_g * pi_ig * grad_w
        return acc

    @ti.kernel
    def renormalise_wall_continuity(self, n: ti.i32):
        """``wall_continuity = "renormalised"``: for water with ghosts in its kernel,
        E2's continuity with the divergence renormalised, -ρ_i tr(G B_i⁻¹)
        (fluid.renormalised_continuity; G and B over water and ghosts with the kernel's
        own gradient), in place of the sum as written, where B_i's smallest eigenvalue is
        at least LAMBDA_RENORMALISED_CONTINUITY. A pass of its own over the water at the
        walls: summed in water_rates' loop by every particle, G and B cost 75% of the
        step at H/Δx = 80."""
        for i in range(n):
            if self.water.wall_adjacent[i] != 0:
                xi, vi = self.water.x[i], self.water.v[i]
                cx, cy = self.grid.cell_coords(xi)
                grad_v = ti.Matrix.zero(self.real, 2, 2)
                b_i = ti.Matrix.zero(self.real, 2, 2)
                for dy in range(-self.grid.reach, self.grid.reach + 1):
                    for others in ti.static((self.water, self.walls)):
                        grad_v, b_i = self._add_renormalisation_sums(others, xi, vi, cx, cy, dy,
                                                                     grad_v, b_i)
                if (renormalisation.smallest_eigenvalue(b_i)
                        >= fluid.LAMBDA_RENORMALISED_CONTINUITY):
                    self.water.drho[i] += (fluid.renormalised_continuity(
                        self.water.rho[i], grad_v, b_i) - self.water.drho_plain[i])

    @ti.func
    def _add_renormalisation_sums(self, others: ti.template(), xi, vi, cx, cy, dy, grad_v, b_i):
        """G += Σ_j V_j (v_j - v_i) ⊗ ∇_i W_ij and B_i += Σ_j V_j (x_j - x_i) ⊗ ∇_i W_ij over
        one row of cells of ``others`` (the water or the ghosts)."""
        begin, end = others.cells.row_range(cx, cy, dy)
        for j in range(begin, end):
            x_ij = xi - others.x[j]
            r2 = x_ij.norm_sqr()
            if self.min_r2 < r2 < self.support2:
                grad_w = self._grad_w(x_ij, ti.sqrt(r2))
                volume_j = others.mass[j] / others.rho[j]
                grad_v += fluid.velocity_gradient_term(volume_j, others.v[j] - vi, grad_w)
                b_i += renormalisation.renormalisation_term(volume_j, x_ij, grad_w)
        return grad_v, b_i

    @ti.func
    def _finite(self, value):
        """True unless value is NaN or ±inf; checks the exponent bits, which fast-math
        cannot optimise away as it can ``x != x``."""
        ok = True
        if ti.static(self.real == ti.f64):
            ok = (ti.bit_cast(ti.cast(value, ti.f64), ti.u64) & ti.u64(0x7FF0000000000000)) \
                != ti.u64(0x7FF0000000000000)
        else:
            ok = (ti.bit_cast(ti.cast(value, ti.f32), ti.u32) & ti.u32(0x7F800000)) \
                != ti.u32(0x7F800000)
        return ok

    @ti.func
    def _acoustic_and_force_step(self, sound_speed):
        """E33's dt for the fastest signal: min(C h / (c + max|v|), C_f sqrt(h / max|a|)),
        with max|v| and max|a| from this step's rates (every phase's, in a coupled scene)."""
        prm = self.params[None]
        dt = prm.cfl * self.h / (sound_speed + ti.sqrt(self.max_speed2[None]))
        amax = ti.sqrt(self.max_accel2[None])
        if amax > 0.0:
            dt = ti.min(dt, prm.force_cfl * ti.sqrt(self.h / amax))
        return dt

    @ti.func
    def _begin_leapfrog(self, dt):
        """The step's bookkeeping, done by whichever leap-frog chooses dt: record dt (and as
        the next step's dt_prev), clear the failure record, and return the kick
        ½(dt_prev + dt), kept for a second phase's leap-frog too."""
        kick = 0.5 * (self.dt_prev[None] + dt)
        self.kick[None] = kick
        self.dt[None] = dt
        self.dt_prev[None] = dt
        self.failure[None] = _NO_FAILURE
        return kick

    @ti.kernel
    def water_leapfrog(self, n: ti.i32):
        """E32 leap-frog with a variable step: v^{n+1/2} = v^{n-1/2} + ½(dt_{n-1} + dt_n) a^n,
        the same for ρ, x^{n+1} = x^n + dt_n v^{n+1/2}; then the values at t_{n+1} that
        the next step's passes see are predicted, v^{n+1} = v^{n+1/2} + ½ dt_n a^n (and ρ),
        as in Bui et al. (2008). (Evaluating the rates with the half-step values
        themselves would advance the acoustic pair (ρ, v) by forward Euler, which grows.)
        dt_n = min(C h / (c_f0 + max|v|) (E33), C_f sqrt(h / max|a|), the viscous limit).
        With particle shifting on, x^{n+1} also takes δr = A h U_max dt_n Σ[...] (Sun et al.
        2017; physics/shifting.py), at most MAX_SHIFT Δx. Then the stability checks."""
        prm = self.params[None]
        c_fastest = prm.c0
        if ti.static(self.coupled and not self.rigid_skeleton):
            # one dt for both phases: the faster sound speed (a rigid skeleton has none)
            c_fastest = ti.max(prm.c0, self.soil.params[None].p_wave_speed)
        dt = ti.min(self._acoustic_and_force_step(c_fastest), prm.dt_viscous)
        kick = self._begin_leapfrog(dt)
        shift_scale = self.shift_a * ti.sqrt(self.max_speed2[None]) * dt
        max_shift = shifting.MAX_SHIFT * self.dx
        for i in range(n):
            buffered = False
            if ti.static(self.has_inflow):       # inflow buffers move in advance_inflows
                buffered = self.water.kind[i] >= BUFFER
            if not buffered:
                a, drho = self.water.dv[i], self.water.drho[i]
                v_half = self.water.v_half[i] + kick * a
                rho_half = self.water.rho_half[i] + kick * drho
                x = self.water.x[i] + dt * v_half
                if ti.static(self.shifting):
                    x += shifting.limited_shift(self.water.shift[i], shift_scale, max_shift)
                v = v_half + 0.5 * dt * a
                self.water.x[i] = x
                self.water.v_half[i] = v_half
                self.water.rho_half[i] = rho_half
                self.water.v[i] = v
                self.water.rho[i] = rho_half + 0.5 * dt * drho
                code = self._failure_code(x, v, self.water.rho[i], prm.c0, True)
                if ti.static(self.has_outflow):
                    if code == 3:                # left the domain: removed, its slot freed
                        self.water.kind[i] = ParticleSet.DEAD
                        ti.atomic_add(self.removed[None], 1)
                        code = 0
                if code != 0:
                    ti.atomic_min(self.failure[None],
                                  self.failure_key(self.water.id[i], 0, code))

    @ti.kernel
    def advance_inflows(self, n: ti.i32):
        """The inflows' buffers over the step water_leapfrog chose (launched only in scenes
        with [[inflows]]): each buffer particle moves with its jet (``_advance_buffer``)."""
        dt = self.dt[None]
        for i in range(n):
            k = self.water.kind[i] - BUFFER
            if k >= 0:
                self._advance_buffer(i, k, dt)

    @ti.func
    def _advance_buffer(self, i, k, dt):
        """A particle of inflow k's buffer: it moves at the jet's velocity u, at ρ_0 (a free
        jet: no pressure). Once past the exit it is water, free from the next step on, and a
        new buffer particle takes a free slot one buffer length behind it, so the lattice
        keeps coming: a layer of the jet enters every Δx/|u|. With no slot left the run
        stops (FAILURES[5])."""
        u, rho0 = self.inflow_velocity[k], self.params[None].rho0
        x = self.water.x[i] + dt * u
        self.water.x[i] = x
        self.water.v[i] = u
        self.water.v_half[i] = u
        self.water.rho[i] = rho0
        self.water.rho_half[i] = rho0
        if (x - self.inflow_exit[k]).dot(u) >= 0.0:
            self.water.kind[i] = FLUID
            ti.atomic_add(self.injected[None], 1)
            slot = ti.atomic_add(self.water.total[None], 1)
            if slot < self.water.capacity:
                self.water.x[slot] = x + self.inflow_back[k]
                self.water.v[slot] = u
                self.water.v_half[slot] = u
                self.water.rho[slot] = rho0
                self.water.rho_half[slot] = rho0
                self.water.mass[slot] = self.water.mass[i]
                self.water.kind[slot] = BUFFER + k
                self.water.id[slot] = ti.atomic_add(self.water.next_id[None], 1)
            else:
                ti.atomic_min(self.failure[None], self.failure_key(self.water.id[i], 0, 5))

    @ti.kernel
    def _sample_probes(self, n_probes: ti.i32, row: ti.i32):
        """Each probe point's reading (every point of a sensor of finite size): the water
        pressure around it (``_interpolated_pressure``), for a ``wall_force`` face the
        wall's force on the water per unit length (``_wall_force_reading``), or the soil's
        vertical stress around it (``_soil_vertical_stress``)."""
        for k in range(n_probes):
            p = 0.0
            mode = self.probe_mode[k]
            if mode == PROBE_MODES["wall_force"]:
                if ti.static(self.has_walls and self.probe_water):
                    p = self._wall_force_reading(k)
            elif mode == PROBE_MODES["soil_vertical_stress"]:
                if ti.static(self.probe_soil):
                    p = self._soil_vertical_stress(k)
            else:
                if ti.static(self.probe_water):
                    p = self._interpolated_pressure(k)
            self.probe_p[row, k] = p

    @ti.func
    def _soil_vertical_stress(self, k):
        """The soil's vertical stress σ_yy at probe point k (Pa, compression negative): the
        Shepard average Σ σ_yy,j W_kj V_j / Σ W_kj V_j over the soil within 2h, 0 where
        there is none."""
        xk = self.probe_x[k]
        cx, cy = self.grid.cell_coords(xk)
        soil = self.soil.particles
        weights, weighted = 0.0, 0.0
        for dy in range(-self.grid.reach, self.grid.reach + 1):
            begin, end = soil.cells.row_range(cx, cy, dy)
            for j in range(begin, end):
                r2 = (soil.x[j] - xk).norm_sqr()
                if r2 < self.support2:
                    wt = self.w(ti.sqrt(r2), self.h) * soil.mass[j] / soil.rho[j]
                    weights += wt
                    weighted += wt * soil.sigma[j][1, 1]
        sigma_yy = 0.0
        if weights > 0.0:
            sigma_yy = weighted / weights
        return sigma_yy

    @ti.func
    def _interpolated_pressure(self, k):
        """The water pressure at probe point k from the water within 2h: the Shepard
        average Σ p_j W_kj V_j / Σ W_kj V_j, or, for a probe with ``interpolation =
        "linear"``, the constant term of the first-order moving-least-squares fit of p
        around the point (weights W_kj V_j, moment matrix M = Σ e_j e_jᵀ W_kj V_j with
        e_j = (1, (x_j - x_k)/h)), which reproduces a linear field; where M is near singular
        (det M < PROBE_FIT_MIN_DET · M_00³: too little water around the point to fit a
        plane) that point reads the Shepard average. The Shepard sums are the fit's first
        row: Σ W V = M_00 and Σ p W V = (Σ p e W V)_0."""
        prm = self.params[None]
        xk = self.probe_x[k]
        cx, cy = self.grid.cell_coords(xk)
        moments = ti.Matrix.zero(self.real, 3, 3)
        weighted = ti.Vector.zero(self.real, 3)
        for dy in range(-self.grid.reach, self.grid.reach + 1):
            begin, end = self.water.cells.row_range(cx, cy, dy)
            for j in range(begin, end):
                x_jk = self.water.x[j] - xk
                r2 = x_jk.norm_sqr()
                if r2 < self.support2:
                    rho_j = self.water.rho[j]
                    wt = self.w(ti.sqrt(r2), self.h) * self.water.mass[j] / rho_j
                    p_j = fluid.linear_eos_pressure(rho_j, prm.rho0, prm.c0)
                    e = ti.Vector([1.0, x_jk[0] / self.h, x_jk[1] / self.h], self.real)
                    moments += wt * e.outer_product(e)
                    weighted += wt * p_j * e
        p = 0.0
        if moments[0, 0] > 0.0:
            p = weighted[0] / moments[0, 0]
            if self.probe_mode[k] == PROBE_MODES["linear"]:
                if moments.determinant() > PROBE_FIT_MIN_DET * moments[0, 0] ** 3:
                    p = (moments.inverse() @ weighted)[0]
        return p

    @ti.func
    def _wall_force_reading(self, k):
        """A ``wall_force`` probe: the force the ghosts behind its face exert on the water
        (``_wall_pair_acceleration``, the momentum equation's own wall term, summed over
        every water particle near them), its component out of the wall, per unit length of
        face: -F·n / L. The ghosts are those behind the face within its band along it, L
        the band's length (their rows times Δx; scene.build.wall_face)."""
        prm = self.params[None]
        xk, face = self.probe_x[k], self.probe_face[k]
        along, into_wall = ti.Vector([face[0], face[1]]), ti.Vector([face[2], face[3]])
        force = ti.Vector.zero(self.real, 2)
        for g in range(self.walls.n):
            xg = self.walls.x[g]
            s_along = (xg - xk).dot(along)
            if face[4] < s_along < face[5] and (xg - xk).dot(into_wall) > 0.0:
                cx, cy = self.grid.cell_coords(xg)
                for dy in range(-self.grid.reach, self.grid.reach + 1):
                    begin, end = self.water.cells.row_range(cx, cy, dy)
                    for j in range(begin, end):
                        x_jg = self.water.x[j] - xg
                        r2 = x_jg.norm_sqr()
                        if self.min_r2 < r2 < self.support2:
                            rho_j = self.water.rho[j]
                            p_j = fluid.linear_eos_pressure(rho_j, prm.rho0, prm.c0)
                            grad_w = self._wall_grad_w(x_jg, ti.sqrt(r2))
                            force += self.water.mass[j] * self._wall_pair_acceleration(
                                p_j, rho_j, x_jg, self.water.v[j] - self.walls.v[g], r2, g,
                                grad_w)
        return -force.dot(into_wall) / (face[5] - face[4])

    # ----------------------------------------------------------- read-out
    def sample_probes(self) -> bool:
        """Record the probe pressures at the current time on the device; True when the
        block is full and must be read with ``read_probes`` before the next sample."""
        self._sample_probes(len(self.probe_owner), self.probe_rows)
        self.probe_rows += 1
        return self.probe_rows == PROBE_BLOCK

    def read_probes(self) -> np.ndarray:
        """The samples recorded since the last read, (rows, probes) in Pa, in config order;
        a sensor of finite size reads the mean of its points."""
        points = self.probe_p.to_numpy()[: self.probe_rows].astype(np.float64)
        self.probe_rows = 0
        sums = np.zeros((points.shape[0], len(self.probe_names)))
        np.add.at(sums.T, self.probe_owner, points.T)
        return sums / self.probe_counts

    def soil_state(self) -> dict[str, np.ndarray]:
        """Soil fields in the scene's particle order, float64 (SoilPhase.state)."""
        return self.soil.state(self.scene.soil.x)

    def water_state(self) -> dict[str, np.ndarray]:
        """Water fields in the scene's particle order, float64, with the pressure (E8);
        with inflows or outflow, the live particles by id, with their ``kind``
        (scene.build.FLUID or BUFFER + inflow)."""
        names = ("x", "v", "rho", "mass") + (("kind",) if self.dynamic_water else ())
        s = self.water.gather(*names)
        s = {k: v.astype(np.int32 if k == "kind" else np.float64) for k, v in s.items()}
        prm = self.params[None]
        s["p"] = prm.c0 ** 2 * (s["rho"] - prm.rho0)
        return s

    def wall_state(self) -> dict[str, np.ndarray]:
        if self.walls is None:
            return {"x": np.zeros((0, 2)), "p": np.zeros(0)}
        return {k: v.astype(np.float64) for k, v in self.walls.gather("x", "p", "rho").items()}


def _np(real):
    return np.float64 if real == ti.f64 else np.float32
