"""The water phase: its fields and the passes of its step (δ-SPH, E2–E13, E30–E33).

The passes, each a loop at the step kernel's top level (``Simulation``):

1. ``ghosts_from_water``  the ghosts' p, ρ (and v) from the water around them (E30–E31);
2. ``shear_stress``       τ = 2μė from the SPH velocity gradient (E10–E11, E21), if on;
3. ``rates``              dρ/dt and dv/dt in one fused neighbour loop (E2–E8, E12–E13);
4. ``renormalise_wall_continuity``  the continuity of water at the walls, if on;
5. ``leapfrog``           dt from E33 and the force/viscous limits, kick, drift (plus the
                          particle shift, if on), checks.

Each pair term is a ``_..._pair`` body that ``Neighbourhood.for_each_neighbour`` visits;
the physics is in ``physics/`` (fluid, boundary, shifting, renormalisation).
"""
import numpy as np
import taichi as ti

from ..config import variants
from ..core.kernels import GRADIENT_PEAK
from ..core.particles import ParticleSet
from ..physics import boundary, fluid, renormalisation
from ..scene.build import BUFFER

HOLD_OFF_FACE = 0.4    # Δx: how far off a wall's face its tension may hold a particle


@ti.data_oriented
class WaterPhase:
    """The water particles of a scene, with the options of ``numerics`` frozen in."""

    def __init__(self, scene, plan, nbr, params, clock, checks, walls, real, deterministic):
        self.nbr, self.params, self.clock, self.checks, self.real = nbr, params, clock, checks, real
        self.walls = walls                   # GhostWalls, or None
        self.soil = None                     # the SoilPhase of a coupled scene (Simulation)
        self.interface = None                # its InterfaceSums (solver/coupling.py)
        self.h, self.dx, self.dim = scene.h, scene.cfg.numerics.dx, scene.dim
        self.has_walls, self.coupled = plan.has_walls, plan.coupled
        self.rigid_skeleton = plan.rigid_skeleton
        self.has_inflow, self.has_outflow = plan.has_inflow, plan.has_outflow
        self.dynamic = plan.has_inflow or plan.has_outflow   # slots freed and reused
        # the wall model's choices are the walls' (GhostWalls); these act on the water
        model = plan.walls                    # the plan's WallModel, None without walls
        self.wall_viscosity = model is not None and model.viscosity
        # with wall_tension = "hold_off_face", particles at least this far off the face keep
        # their tension in the wall pair (the natural standoff is Δx/2)
        self.hold_distance = HOLD_OFF_FACE * self.dx
        # dummy walls: a pair not held keeps the particle's negative pressure (it pulls)
        self.pull_by_tension = scene.cfg.numerics.wall_pulls_by_tension
        # The water–ghost pair's gradient: with "capped", |dW/dr| never falls below its
        # peak as r shrinks (r is floored at where it peaks); 0 keeps the kernel's own.
        self.wall_gradient_r_min = (GRADIENT_PEAK[plan.kernel] * scene.h
                                    if model is not None and model.gradient == "capped"
                                    else 0.0)
        # numerics.density_diffusion: its term's module (config/variants.py), None when off
        self.diffusion = variants.term_module(variants.DENSITY_DIFFUSION, plan.density_diffusion)
        self.use_diffusion = self.diffusion is not None
        self.wall_diffusion = model is not None and model.density_diffusion
        self.viscosity = plan.laminar_viscosity
        # its term's module (config/variants.py), None without viscosity
        self.viscous = variants.term_module(variants.LAMINAR_VISCOSITY, self.viscosity)
        self.has_viscosity = self.viscous is not None
        # numerics.particle_shifting: its term's module (config/variants.py), None when off
        self.shifter = variants.term_module(variants.PARTICLE_SHIFTING, plan.particle_shifting)
        self.shifting = self.shifter is not None
        # the largest shift in one step, m
        self.max_shift = self.shifter.MAX_SHIFT * self.dx if self.shifting else 0.0
        # compiled in: as run-time parameters they cost 50% of the step at H/Δx = 80
        self.shift_a = float(scene.cfg.numerics.shifting_coefficient)
        self.shift_r = float(scene.cfg.numerics.shifting_anti_clustering)
        # numerics.wall_continuity: water with ghosts in its kernel takes tr(G B⁻¹).
        self.renormalised_continuity = model is not None and model.continuity == "renormalised"
        self._add_fields(scene, deterministic)
        vec, mat = ti.types.vector(self.dim, real), ti.types.matrix(self.dim, self.dim, real)
        # what a pair body reads of particle i, and what it sums
        self.Me = ti.types.struct(x=vec, v=vec, rho=real, p=real, tau=mat)
        self.Rates = ti.types.struct(acc=vec, drho=real, diffusion=real, grad_c=vec,
                                     gradient_sum=vec, b=mat, ghost=ti.i32)
        self.GhostSums = ti.types.struct(weight=real, pressure=real, velocity=vec,
                                         toward_water=vec)
        self.Gradients = ti.types.struct(grad_v=mat, b=mat)

    def _add_fields(self, scene, deterministic) -> None:
        if self.dynamic:                   # inflows add water, the outflow frees its slots
            self.particles = ParticleSet("water", scene.water_capacity, self.nbr.grid,
                                         deterministic, count=scene.water.count)
            self.removed = ti.field(ti.i32, shape=())     # left through the outflow
        else:
            self.particles = ParticleSet("water", scene.water.count, self.nbr.grid,
                                         deterministic)
        wp = self.particles
        wp.add("x", self.real, (self.dim,), state=True)          # x^n
        wp.add("v", self.real, (self.dim,), state=True)          # v^n, predicted (what the passes see)
        wp.add("rho", self.real, state=True)              # ρ^n, predicted
        wp.add("v_half", self.real, (self.dim,), state=True)     # v^{n-1/2}, leap-frog's own
        wp.add("rho_half", self.real, state=True)         # ρ^{n-1/2}
        wp.add("mass", self.real, state=True)
        wp.add("dv", self.real, (self.dim,))
        wp.add("drho", self.real)
        if self.viscosity == "newtonian_stress":
            wp.add("tau", self.real, (self.dim, self.dim))
        if self.shifting:
            wp.add("shift", self.real, (self.dim,))                  # its direction, from rates
        if self.renormalised_continuity:                      # from rates, for its own pass
            wp.add("wall_adjacent", ti.i32)                   # 1: ghosts in the kernel
            wp.add("drho_plain", self.real)                   # the continuity sum as written
        if self.has_walls:
            g = self.walls.particles
            g.add("p", self.real)
            g.add("rho", self.real)
            g.add("v", self.real, (self.dim,))

    def initial_values(self, scene) -> list[tuple]:
        """The scene's initial water, at rest at time 0 (in the order of the scene's arrays,
        to be sorted by cell): (field, array) pairs for a ``FieldTransfer``."""
        w = scene.water
        arrays = dict(x=w.x, v=w.v, rho=w.rho, v_half=w.v, rho_half=w.rho, mass=w.mass)
        if self.dynamic:
            arrays["kind"] = scene.water_kind.astype(np.int32)
        pairs = self.particles.initial_values(**arrays)
        return pairs + ([(self.removed, np.array(0))] if self.dynamic else [])

    # ----------------------------------------------------------- the walls (E30–E31)
    @ti.func
    def ghosts_from_water(self, go):
        """E30–E31: each ghost's pressure by Shepard interpolation of the water around its
        sampling point s, with the Adami et al. (2012) hydrostatic term,
        p_g = Σ [p_j + ρ_j g·(x_g - x_j)] W_sj V_j / Σ W_sj V_j, and ρ_g from the EOS (E8).

        - ``water_wall = "adami2012"`` (the default): dummy particles. s is the ghost
          itself (above a free surface p_g < 0, which only a held pair sees:
          ``wall_pair_acceleration``), and v_g is the wall's own velocity (0, or a gate's
          as it advances: ``GhostWalls.advancing_velocity``), which the continuity sees;
          free slip, since no viscous term acts along the wall.
        - ``"mirror_ghosts"``: s is the ghost's mirror point x_m across the wall
          (``ghost_sampling = "mirror_point"``: Marrone et al. 2011's fixed ghost points) or
          the ghost (``"ghost_position"``), and v_g the interpolated water velocity ṽ with
          its normal part mirrored, v_g = ṽ - 2 (ṽ·n) n, n towards the water (x_m - x_g, the
          wall's own normal, with mirror points or ``wall_normal = "geometric"``; else
          Σ_j V_j ∇_g W_gj), so the water sees the tangential flow continue into the wall
          and the normal flow reflected; with the wall's own normal, a ghost mirrored
          through a corner takes v_g = -ṽ, the image through both walls."""
        walls = self.walls.particles
        for g in range(walls.count() * go):
            prm = self.params[None]
            xg = walls.x[g]
            xs = xg
            if ti.static(self.walls.mirror_sampling):
                xs = walls.x_mirror[g]
            sums = self.GhostSums(weight=0.0, pressure=0.0,
                                  velocity=ti.Vector.zero(self.real, self.dim), toward_water=xs - xg)
            if ti.static(self.walls.geometric_normal):
                sums.toward_water = walls.normal[g]
            me = self.Me(x=xg, v=ti.Vector.zero(self.real, self.dim), rho=0.0, p=0.0,
                         tau=ti.Matrix.zero(self.real, self.dim, self.dim))
            self.nbr.for_each_in_support(xs, self.particles, self._ghost_sample, me, sums)
            p = 0.0
            v = ti.Vector.zero(self.real, self.dim)
            if ti.static(self.walls.dummy):
                if sums.weight > 0.0:
                    p = sums.pressure / sums.weight
                if ti.static(self.walls.lifted):
                    v = self.walls.advancing_velocity(g)
            elif sums.weight > 0.0:
                through_corner = False
                if ti.static(self.walls.corners):
                    through_corner = walls.corner[g] != 0
                p = sums.pressure / sums.weight
                v = boundary.free_slip_ghost_velocity(sums.velocity / sums.weight,
                                                      sums.toward_water, through_corner)
                if ti.static(self.walls.lifted):     # a gate that advances pushes
                    v += 2.0 * self.walls.advancing_velocity(g)
            walls.p[g] = p
            walls.rho[g] = prm.rho0 + p / (prm.c0 * prm.c0)
            walls.v[g] = v

    @ti.func
    def _ghost_sample(self, me: ti.template(), j, x_sj, r2, sums: ti.template()):
        """Water particle j's share of the Shepard sums of a ghost at me.x (E30–E31)."""
        prm = self.params[None]
        wp = self.particles
        rho_j = wp.rho[j]
        volume_j = wp.mass[j] / rho_j
        r = ti.sqrt(r2)
        wt = boundary.shepard_weight(self.nbr.kernel(r), volume_j)
        sums.weight += wt
        sums.pressure += fluid.linear_eos_pressure(rho_j, prm.rho0, prm.c0) * wt
        sums.pressure += boundary.adami_hydrostatic_term(rho_j, me.x - wp.x[j], prm.gravity,
                                                         wt)
        if ti.static(not self.walls.dummy):
            sums.velocity += wp.v[j] * wt
        if ti.static(not self.walls.mirror_sampling and not self.walls.geometric_normal
                     and not self.walls.dummy):
            if r2 > 0.0:
                sums.toward_water += volume_j * self.nbr.grad_w(x_sj, r)

    # ----------------------------------------------------------- the rates (E2–E13)
    @ti.func
    def shear_stress(self, go):
        """E21 velocity gradient over the water (free slip: walls left out), then
        τ = 2 μ ė (E10–E11)."""
        wp = self.particles
        for i in range(wp.count() * go):
            me = self._me(i)
            sums = self.Gradients(grad_v=ti.Matrix.zero(self.real, self.dim, self.dim),
                                  b=ti.Matrix.zero(self.real, self.dim, self.dim))
            self.nbr.for_each_neighbour(me.x, wp, self._velocity_gradient_pair, me, sums)
            wp.tau[i] = fluid.newtonian_shear_stress(sums.grad_v, self.params[None].mu)

    @ti.func
    def _velocity_gradient_pair(self, me: ti.template(), j, x_ij, r2, sums: ti.template()):
        """E21's share of water particle j."""
        wp = self.particles
        grad_w = self.nbr.grad_w(x_ij, ti.sqrt(r2))
        volume_j = wp.mass[j] / wp.rho[j]
        sums.grad_v += fluid.velocity_gradient_term(volume_j, wp.v[j] - me.v, grad_w)

    @ti.func
    def _me(self, i):
        """What the pair bodies read of water particle i."""
        prm = self.params[None]
        wp = self.particles
        rho_i = wp.rho[i]
        tau_i = ti.Matrix.zero(self.real, self.dim, self.dim)
        if ti.static(self.viscosity == "newtonian_stress"):
            tau_i = wp.tau[i]
        return self.Me(x=wp.x[i], v=wp.v[i], rho=rho_i,
                       p=fluid.linear_eos_pressure(rho_i, prm.rho0, prm.c0), tau=tau_i)

    @ti.func
    def rates(self, go):
        """dρ/dt and dv/dt of each water particle in one loop over its neighbours:
        continuity and momentum (E2) with the linear EOS (E8), Monaghan's artificial
        viscosity (E3–E6), δ-SPH diffusion (E12–E13) among water only, laminar
        viscosity (E10–E11 or Morris 1997) (``_water_pair``), and the ghost walls, free
        slip: pressure and continuity with the ghost's velocity from ``ghosts_from_water``
        (``_ghost_pair``). With ``particle_shifting = "sun2017"`` the same loop sums the
        shift's direction over water and ghosts (physics/particle_shifting/), which the leap-frog
        applies. With ``wall_continuity = "renormalised"`` it marks the water with ghosts in
        its kernel and keeps that water's continuity sum apart, for
        ``renormalise_wall_continuity``. In a coupled scene, the soil around
        (solver/coupling.py)."""
        wp = self.particles
        for i in range(wp.count() * go):
            prm = self.params[None]
            me = self._me(i)
            sums = self.Rates(acc=prm.gravity, drho=0.0, diffusion=0.0,
                              grad_c=ti.Vector.zero(self.real, self.dim),
                              gradient_sum=ti.Vector.zero(self.real, self.dim),
                              b=ti.Matrix.zero(self.real, self.dim, self.dim), ghost=0)
            self.nbr.for_each_neighbour(me.x, wp, self._water_pair, me, sums)
            if ti.static(self.has_walls):
                if self.walls.near(me.x):
                    self.nbr.for_each_neighbour(me.x, self.walls.particles, self._ghost_pair,
                                                me, sums)
            drho, acc = sums.drho, sums.acc
            if ti.static(self.coupled):
                drho_soil, acc_soil = self.interface.sums(self.soil.particles, me.x, me.v,
                                                          me.rho,
                                                          -me.p * ti.Matrix.identity(self.real, self.dim))
                drho += drho_soil
                acc += acc_soil
            if ti.static(self.renormalised_continuity):
                wp.wall_adjacent[i] = sums.ghost
                wp.drho_plain[i] = drho
            if ti.static(self.use_diffusion):
                drho += prm.delta * self.h * prm.c0 * sums.diffusion
            wp.dv[i] = acc
            wp.drho[i] = drho
            if ti.static(self.shifting):
                wp.shift[i] = self.shifter.direction(sums, self.h)
            ti.atomic_max(self.clock.max_speed2[None], me.v.norm_sqr())  # the next dt (E33)
            ti.atomic_max(self.clock.max_accel2[None], acc.norm_sqr())

    @ti.func
    def _water_pair(self, me: ti.template(), j, x_ij, r2, sums: ti.template()):
        """Water particle j's share of i's rates: E2's continuity and pressure, E3–E6, E12–E13,
        the laminar viscosity, and the shift's sums."""
        prm = self.params[None]
        wp = self.particles
        r = ti.sqrt(r2)
        grad_w = self.nbr.grad_w(x_ij, r)
        rho_j, mass_j = wp.rho[j], wp.mass[j]
        volume_j = mass_j / rho_j
        v_ij = me.v - wp.v[j]
        p_j = fluid.linear_eos_pressure(rho_j, prm.rho0, prm.c0)
        sums.drho += fluid.continuity_term(me.rho, volume_j, v_ij, grad_w)
        sums.acc += fluid.pressure_acceleration(me.p, p_j, me.rho, rho_j, mass_j, grad_w)
        pi_ij = fluid.monaghan_pi(v_ij, x_ij, r2, self.h, prm.c0, 0.5 * (me.rho + rho_j),
                                  prm.alpha, prm.beta)
        sums.acc -= mass_j * pi_ij * grad_w
        if ti.static(self.use_diffusion):
            sums.diffusion += self._density_diffusion(me.rho, rho_j, x_ij, r2, volume_j, grad_w)
        if ti.static(self.has_viscosity):            # the laminar viscosity's variant
            sums.acc += self.viscous.pair(me, wp, j, rho_j, mass_j, v_ij, x_ij, r2, self.h,
                                          grad_w, prm)
        if ti.static(self.shifting):
            self.shifter.pair(sums, self.nbr.kernel(r), self.nbr.kernel(self.dx), volume_j,
                              x_ij, grad_w, self.shift_r)

    @ti.func
    def _ghost_pair(self, me: ti.template(), g, x_ig, r2, sums: ti.template()):
        """Ghost g's share of i's rates: continuity with the ghost's velocity, the wall's
        force (``wall_pair_acceleration``), the δ-SPH term with ghosts if on, the shift's
        sums with the kernel's own gradient."""
        walls = self.walls.particles
        r = ti.sqrt(r2)
        grad_w = self.wall_grad_w(x_ig, r)
        rho_g, mass_g = walls.rho[g], walls.mass[g]
        v_ig = me.v - walls.v[g]
        sums.drho += fluid.continuity_term(me.rho, mass_g / rho_g, v_ig, grad_w)
        sums.acc += self.wall_pair_acceleration(me.p, me.rho, x_ig, v_ig, r2, g, grad_w)
        if ti.static(self.wall_diffusion):
            sums.diffusion += self._density_diffusion(me.rho, rho_g, x_ig, r2, mass_g / rho_g,
                                                      grad_w)
        if ti.static(self.renormalised_continuity):
            sums.ghost = 1
        if ti.static(self.shifting):      # the kernel's own gradient
            self.shifter.pair(sums, self.nbr.kernel(r), self.nbr.kernel(self.dx), mass_g / rho_g,
                              x_ig, self.nbr.grad_w(x_ig, r), self.shift_r)

    @ti.func
    def _density_diffusion(self, rho_i, rho_j, x_ij, r2, volume_j, grad_w):
        """The δ-SPH term's share of pair ij (E12–E13), as the variant
        ``numerics.density_diffusion`` names computes it (physics/density_diffusion/)."""
        prm = self.params[None]
        return self.diffusion.pair(rho_i, rho_j, x_ij, r2, self.h, volume_j, grad_w, prm)

    @ti.func
    def wall_grad_w(self, x_ig, r):
        """∇W of a water–ghost pair: the kernel's own, or with ``wall_gradient = "capped"``
        |dW/dr| held at its peak for r inside it."""
        return x_ig * (self.nbr.dw(ti.max(r, self.wall_gradient_r_min), self.h) / r)

    @ti.func
    def wall_pair_acceleration(self, p_i, rho_i, x_ig, v_ig, r2, g, grad_w):
        """What ghost g does to the momentum of a water particle at x_i = x_g + x_ig
        (E2 with σ = -p I). The wall never pulls: the ghost's pressure is taken ≥ 0, and
        with mirror ghosts (or ``wall_pulls_by_tension = false``) the particle's too,
        except, with ``wall_tension = "hold_off_face"`` (the default), for a particle at
        least 0.4 Δx off the face that moves away from the ghost: that pair keeps both as
        they are, so the wall holds the
        water as it separates, the dummy's extrapolated tension included (a still tank's
        surface row by a side wall, pushed off it by its own pressure against the dry
        dummies above, is held where it is: without, the tank at H/Δx = 10 starts with
        speeds of 1.3% of sqrt(gH), 0.3% with). E3–E6 acts with
        ``wall_artificial_viscosity``. One place for the wall's force on the water, which
        ``rates`` steps and a ``wall_force`` probe reads."""
        prm = self.params[None]
        walls = self.walls.particles
        rho_g, mass_g = walls.rho[g], walls.mass[g]
        p_pair_i, p_pair_g = p_i, walls.p[g]
        held = self.walls.tension.held(walls, g, x_ig, v_ig, self.hold_distance)
        if not held:
            p_pair_g = ti.max(p_pair_g, 0.0)
            if ti.static(not self.walls.dummy or not self.pull_by_tension):
                p_pair_i = ti.max(p_pair_i, 0.0)
        acc = fluid.pressure_acceleration(p_pair_i, p_pair_g, rho_i, rho_g, mass_g, grad_w)
        if ti.static(self.wall_viscosity):
            v_pair = v_ig            # mirror ghosts: the tangential parts cancel already
            if ti.static(self.walls.dummy):   # dummies: the velocity relative to the wall,
                n_g = walls.normal[g]         # its normal part only (the wall stays free-slip)
                v_pair = v_ig.dot(n_g) * n_g
            pi_ig = fluid.monaghan_pi(v_pair, x_ig, r2, self.h, prm.c0, 0.5 * (rho_i + rho_g),
                                      prm.alpha, prm.beta)
            acc -= mass_g * pi_ig * grad_w
        return acc

    @ti.func
    def renormalise_wall_continuity(self, go):
        """``wall_continuity = "renormalised"``: for water with ghosts in its kernel,
        E2's continuity with the divergence renormalised, -ρ_i tr(G B_i⁻¹)
        (fluid.renormalised_continuity; G and B over water and ghosts with the kernel's
        own gradient), in place of the sum as written, where B_i's smallest eigenvalue is
        at least LAMBDA_RENORMALISED_CONTINUITY. A loop of its own over the water at the
        walls: summed in the rates' loop by every particle, G and B cost 75% of the step
        at H/Δx = 80."""
        wp = self.particles
        for i in range(wp.count() * go):
            if wp.wall_adjacent[i] != 0:
                me = self._me(i)
                sums = self.Gradients(grad_v=ti.Matrix.zero(self.real, self.dim, self.dim),
                                      b=ti.Matrix.zero(self.real, self.dim, self.dim))
                self.nbr.for_each_neighbour(me.x, wp, self._renormalisation_pair, me, sums)
                self.nbr.for_each_neighbour(me.x, self.walls.particles,
                                            self._renormalisation_ghost_pair, me, sums)
                if (renormalisation.smallest_eigenvalue(sums.b)
                        >= fluid.LAMBDA_RENORMALISED_CONTINUITY):
                    wp.drho[i] += (fluid.renormalised_continuity(me.rho, sums.grad_v, sums.b)
                                   - wp.drho_plain[i])

    @ti.func
    def _renormalisation_pair(self, me: ti.template(), j, x_ij, r2, sums: ti.template()):
        """G += V_j (v_j - v_i) ⊗ ∇_i W_ij and B_i += V_j (x_j - x_i) ⊗ ∇_i W_ij, water j."""
        self._add_renormalisation(self.particles, me, j, x_ij, r2, sums)

    @ti.func
    def _renormalisation_ghost_pair(self, me: ti.template(), g, x_ig, r2, sums: ti.template()):
        """The same sums over ghost g."""
        self._add_renormalisation(self.walls.particles, me, g, x_ig, r2, sums)

    @ti.func
    def _add_renormalisation(self, others: ti.template(), me: ti.template(), j, x_ij, r2,
                             sums: ti.template()):
        """G and B_i's shares of particle j of ``others``."""
        grad_w = self.nbr.grad_w(x_ij, ti.sqrt(r2))
        volume_j = others.mass[j] / others.rho[j]
        sums.grad_v += fluid.velocity_gradient_term(volume_j, others.v[j] - me.v, grad_w)
        sums.b += renormalisation.renormalisation_term(volume_j, x_ij, grad_w)

    # ----------------------------------------------------------- the leap-frog (E32–E33)
    @ti.func
    def leapfrog(self, go):
        """E32 leap-frog with a variable step: v^{n+1/2} = v^{n-1/2} + ½(dt_{n-1} + dt_n) a^n,
        the same for ρ, x^{n+1} = x^n + dt_n v^{n+1/2}; then the values at t_{n+1} that
        the next step's passes see are predicted, v^{n+1} = v^{n+1/2} + ½ dt_n a^n (and ρ),
        as in Bui et al. (2008). (Evaluating the rates with the half-step values
        themselves would advance the acoustic pair (ρ, v) by forward Euler, which grows.)
        dt_n = min(C h / (c_f0 + max|v|) (E33), C_f sqrt(h / max|a|), the viscous limit),
        the faster of both phases' sound speeds in a coupled scene. With particle shifting
        on, x^{n+1} also takes δr = A h U_max dt_n Σ[...] (Sun et al. 2017;
        physics/particle_shifting/), at most MAX_SHIFT Δx. Then the stability checks."""
        prm = self.params[None]
        c_fastest = prm.c0
        if ti.static(self.coupled and not self.rigid_skeleton):
            # one dt for both phases: the faster sound speed (a rigid skeleton has none)
            c_fastest = ti.max(prm.c0, self.soil.params[None].p_wave_speed)
        dt = ti.min(self.clock.acoustic_and_force_step(c_fastest), prm.dt_viscous)
        kick = self.clock.begin(dt, go)
        shift_scale = self.shift_a * ti.sqrt(self.clock.max_speed2[None]) * dt
        max_shift = self.max_shift
        wp = self.particles
        for i in range(wp.count() * go):
            buffered = False
            if ti.static(self.has_inflow):       # inflow buffers move in Inflows.advance
                buffered = wp.kind[i] >= BUFFER
            if not buffered:
                a, drho = wp.dv[i], wp.drho[i]
                v_half = wp.v_half[i] + kick * a
                rho_half = wp.rho_half[i] + kick * drho
                x = wp.x[i] + dt * v_half
                if ti.static(self.shifting):
                    x += self.shifter.displacement(wp.shift[i], shift_scale, max_shift)
                v = v_half + 0.5 * dt * a
                wp.x[i] = x
                wp.v_half[i] = v_half
                wp.rho_half[i] = rho_half
                wp.v[i] = v
                wp.rho[i] = rho_half + 0.5 * dt * drho
                code = self.checks.failure_code(x, v, wp.rho[i], prm.c0, True)
                if ti.static(self.has_outflow):
                    if self.checks.left(code):   # left the domain or the tank: slot freed
                        wp.kind[i] = ParticleSet.DEAD
                        ti.atomic_add(self.removed[None], 1)
                        code = 0
                if code != 0:
                    self.checks.report(wp.id[i], 0, code)

    # ----------------------------------------------------------- read-out
    def state(self, rho0: float, c0: float) -> dict[str, np.ndarray]:
        """Water fields in the scene's particle order, float64, with the pressure (E8, from
        ρ_0 and c_f0 as the fields hold them); with inflows or outflow, the live particles by
        id, with their ``kind`` (scene.build.FLUID or BUFFER + inflow)."""
        names = ("x", "v", "rho", "mass") + (("kind",) if self.dynamic else ())
        s = self.particles.gather(*names)
        s = {k: v.astype(np.int32 if k == "kind" else np.float64) for k, v in s.items()}
        s["p"] = c0 ** 2 * (s["rho"] - rho0)
        return s
