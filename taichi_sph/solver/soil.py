"""The soil phase of a simulation: its fields and the passes of its step.

One step (leap-frog, E32, as the water's: ρ, v and σ live at half steps, x at whole
steps, and the passes see ρ, v and σ predicted at the whole step):

1. ``ghosts_from_soil``  ghost stress and velocity from the soil around them (E30–E31):
                         Shepard-interpolated stress with the geostatic increment, no slip;
2. ``rates``             dρ/dt, dv/dt and dσ/dt in one fused neighbour loop (E2, E3–E6,
                         E14–E22, E24–E27);
3. ``leapfrog``          dt (E33 with the P-wave speed, and the force limit), kick, drift,
                         the return mapping at the half step, plastic strain, checks;
then the soil is re-sorted by cell for the next step (``Simulation``), each a loop at the
step kernel's top level.

A scene without soil builds none of this (``Simulation`` creates a ``SoilPhase`` only when
the plan has soil), so nothing here compiles for water-only scenes.
"""
import math

import numpy as np
import taichi as ti

from ..config import variants
from ..core.particles import ParticleSet
from ..core.transfer import Constants
from ..physics import boundary, fluid
from ..physics import soil as model
from ..scene import derived

# With stress_diffusion_region = "interior", a particle takes the stress diffusion only where
# its kernel is whole: no ghost within 2h and Σ_j W_ij V_j (itself included) at least this,
# which a lattice reaches one row below a free surface (0.996 for the cubic spline at
# h = 1.2 Δx) and the surface row does not (0.78). There the sum E24 is one-sided.
FULL_SUPPORT = 0.95


@ti.data_oriented
class SoilPhase:
    """The soil particles of a scene, with its walls' share and its checks."""

    def __init__(self, scene, plan, nbr, run_params, clock, checks, walls, real,
                 deterministic: bool):
        cfg, k = scene.cfg, plan.soil
        self.nbr, self.run_params, self.clock, self.checks, self.real = (nbr, run_params, clock,
                                                                         checks, real)
        self.walls = walls                   # GhostWalls, or None
        self.water = None                    # the WaterPhase of a coupled scene (Simulation)
        self.interface = None                # its InterfaceSums (solver/coupling.py)
        self.h, self.dx, self.dim = scene.h, cfg.numerics.dx, scene.dim
        # 2D is plane strain: σ in plane and σ_zz beside it; 3D holds the whole tensor
        self.plane = self.dim == 2
        self.has_walls, self.has_water = plan.has_walls, plan.has_water
        self.coupled = plan.coupled
        # numerics.stress_diffusion: its term's module (config/variants.py), None when off
        self.stress_term = variants.term_module(variants.STRESS_DIFFUSION, plan.stress_diffusion)
        self.diffusion = self.stress_term is not None
        # numerics.stress_diffusion_region = "interior": the term only where the kernel is
        # whole (no ghost within 2h, Shepard sum at least FULL_SUPPORT)
        self.interior_only = plan.stress_diffusion_region == "interior"
        # numerics.soil_wall_repulsion: D / c_s0² of the walls' push on soil (0: none)
        self.repulsion = cfg.numerics.soil_wall_repulsion if plan.has_walls else 0.0
        self.repulsion_r0 = cfg.numerics.dx
        # numerics.soil_density_diffusion: δ of E12's term among soil particles (0: none)
        self.density_delta = cfg.numerics.soil_density_diffusion
        soil = cfg.materials.soil
        self.friction_angle, self.cohesion = soil.friction_angle, soil.cohesion
        self.drucker_prager_fit = soil.drucker_prager_fit
        self.params = ti.Struct.field({
            "rho0": real, "shear_modulus": real, "bulk_modulus": real, "alpha_phi": real,
            "k_c": real, "sin_psi": real, "k0": real, "sound_speed": real,
            "p_wave_speed": real, "alpha": real, "beta": real, "zeta": real,
            # the seepage force's (E28), read in coupled scenes only
            "gamma_water": real, "porosity": real, "permeability": real}, shape=())
        self._constants = Constants(self.params)      # set from the host in one launch
        self.set_params(rho0=k.density, shear_modulus=k.shear_modulus,
                        bulk_modulus=k.bulk_modulus, alpha_phi=k.alpha_phi, k_c=k.k_c,
                        sin_psi=k.sin_psi, k0=k.k0, sound_speed=k.sound_speed,
                        p_wave_speed=k.p_wave_speed, alpha=soil.artificial_alpha,
                        beta=soil.artificial_beta, zeta=cfg.numerics.zeta)
        if plan.coupled:
            self.set_params(gamma_water=cfg.materials.water.density
                            * math.hypot(*cfg.numerics.gravity),
                            porosity=soil.porosity, permeability=soil.permeability)

        self._add_fields(scene, plan, deterministic)
        d = self.dim
        vec, mat = ti.types.vector(d, real), ti.types.matrix(d, d, real)
        # what a pair body reads of particle i, and what it sums
        self.Me = ti.types.struct(x=vec, v=vec, rho=real, sigma=mat, sigma_zz=real)
        self.Rates = ti.types.struct(acc=vec, drho=real, grad_v=mat, diffusion=mat,
                                     diffusion_zz=real, density_diffusion=real, shepard=real,
                                     whole_kernel=ti.i32)
        self.GhostSums = ti.types.struct(weight=real, sigma=mat, sigma_zz=real, velocity=vec)

    def _add_fields(self, scene, plan, deterministic) -> None:
        """The soil's fields (and the ghosts' share of them), allocated by need."""
        real = self.real
        # domain.outflow: soil thrown out of the domain is removed too (a jet's spray)
        self.outflow = plan.has_outflow
        self.particles = ParticleSet("soil", scene.soil.count, self.nbr.grid, deterministic,
                                     count=scene.soil.count if self.outflow else None)
        if self.outflow:
            self.removed = ti.field(ti.i32, shape=())
        sp, d = self.particles, self.dim
        sp.add("x", real, (d,), state=True)            # x^n
        sp.add("v", real, (d,), state=True)            # v^n, predicted
        sp.add("rho", real, state=True)                # ρ^n, predicted
        sp.add("sigma", real, (d, d), state=True)      # σ^n (2D: in plane), predicted
        if self.plane:
            sp.add("sigma_zz", real, state=True)       # 2D: σ_zz^n, out of plane
        sp.add("v_half", real, (d,), state=True)       # the leap-frog's own half-step values
        sp.add("rho_half", real, state=True)
        sp.add("sigma_half", real, (d, d), state=True)
        if self.plane:
            sp.add("sigma_zz_half", real, state=True)
        sp.add("plastic_strain", real, state=True)     # accumulated equivalent plastic shear
        sp.add("mass", real, state=True)
        sp.add("dv", real, (d,))
        sp.add("drho", real)
        sp.add("dsigma", real, (d, d))
        if self.plane:
            sp.add("dsigma_zz", real)
        sp.add("plastic_rate", real)                   # λ̇/sqrt(3) of E20

        if plan.has_walls:
            g = self.walls.particles
            g.add("soil_sigma", real, (d, d))
            if self.plane:
                g.add("soil_sigma_zz", real)
            g.add("soil_v", real, (d,))
            g.add("volume", real, state=True)

    def set_params(self, **values) -> None:
        """Set the soil's run-time constants (G, K, α_φ, k_c, ψ, K0, speeds, α_Π, β_Π, ζ)."""
        self._constants.set(**values)

    def set_strength(self, friction_angle: float | None = None,
                     cohesion: float | None = None) -> None:
        """Set φ (degrees) and c (Pa) at run time; α_φ and k_c (E15–E16) follow. K0, which
        made the initial state and is the stress diffusion's reference, stays."""
        if friction_angle is not None:
            self.friction_angle = float(friction_angle)
        if cohesion is not None:
            self.cohesion = float(cohesion)
        alpha_phi, k_c = derived.drucker_prager_constants(self.friction_angle, self.cohesion,
                                                          self.drucker_prager_fit)
        self.set_params(alpha_phi=alpha_phi, k_c=k_c)

    def initial_values(self, soil) -> list[tuple]:
        """The scene's initial soil (``scene.build.SoilArrays``), at rest at time 0 (to be
        sorted by cell): (field, array) pairs for a ``FieldTransfer``."""
        plane = dict(sigma_zz=soil.sigma_zz, sigma_zz_half=soil.sigma_zz) if self.plane else {}
        pairs = self.particles.initial_values(
            x=soil.x, v=soil.v, rho=soil.rho, sigma=soil.sigma, v_half=soil.v,
            rho_half=soil.rho, sigma_half=soil.sigma, plastic_strain=np.zeros(soil.count),
            mass=soil.mass, **plane,
            **({"kind": np.zeros(soil.count, np.int32)} if self.outflow else {}))
        return (pairs + ([(self.removed, np.array(0))] if self.outflow else [])
                + self._constants.initial_values())

    # ----------------------------------------------------------- the walls (E30–E31)
    @ti.func
    def ghosts_from_soil(self, go):
        """E30–E31 for the soil: each ghost's stress is the Shepard average of the soil
        around its sampling point (its mirror point across the wall with ``ghost_sampling
        = "mirror_point"``, else itself), each neighbour's stress carried down to the ghost
        by the geostatic increment σ_geo(x_g) - σ_geo(x_j) (physics.soil, as Adami et al.
        2012 carry water pressure), σ_g = Σ [σ_j + Δσ_geo] W_sj V_j / Σ W_sj V_j; its
        velocity is no-slip for a wall at rest, v_g = -ṽ (the interpolated soil velocity
        reversed, so that the velocity across the face averages to zero), plus what a
        moving gate that advances on the soil pushes (GhostWalls.advancing_velocity)."""
        walls = self.walls.particles
        for g in range(walls.count() * go):
            xg = walls.x[g]
            xs = xg
            if ti.static(self.walls.mirrors):
                xs = walls.x_mirror[g]
            sums = self.GhostSums(weight=0.0, sigma=ti.Matrix.zero(self.real, self.dim, self.dim),
                                  sigma_zz=0.0, velocity=ti.Vector.zero(self.real, self.dim))
            me = self._at(xg)
            self.nbr.for_each_in_support(xs, self.particles, self._ghost_sample, me, sums)
            sigma = ti.Matrix.zero(self.real, self.dim, self.dim)
            sigma_zz = 0.0
            v = ti.Vector.zero(self.real, self.dim)
            if sums.weight > 0.0:
                sigma = sums.sigma / sums.weight
                sigma_zz = sums.sigma_zz / sums.weight
                v = -sums.velocity / sums.weight
                if ti.static(self.walls.lifted):         # a gate that advances pushes
                    v += 2.0 * self.walls.advancing_velocity(g)
            walls.soil_sigma[g] = sigma
            if ti.static(self.plane):
                walls.soil_sigma_zz[g] = sigma_zz
            walls.soil_v[g] = v

    @ti.func
    def _at(self, x):
        """A Me at x with nothing else (for the ghosts' sums)."""
        return self.Me(x=x, v=ti.Vector.zero(self.real, self.dim), rho=0.0,
                       sigma=ti.Matrix.zero(self.real, self.dim, self.dim), sigma_zz=0.0)

    @ti.func
    def _ghost_sample(self, me: ti.template(), j, x_sj, r2, sums: ti.template()):
        """Soil particle j's share of the Shepard sums of a ghost at me.x (E30–E31)."""
        prm = self.params[None]
        sp = self.particles
        rho_j = sp.rho[j]
        wt = boundary.shepard_weight(self.nbr.kernel(ti.sqrt(r2)), sp.mass[j] / rho_j)
        extra, extra_zz = model.geostatic_ghost_increment(me.x - sp.x[j],
                                                          self.run_params[None].gravity,
                                                          rho_j, prm.k0)
        sums.weight += wt
        sums.sigma += (sp.sigma[j] + extra) * wt
        if ti.static(self.plane):
            sums.sigma_zz += (sp.sigma_zz[j] + extra_zz) * wt
        sums.velocity += sp.v[j] * wt

    # ----------------------------------------------------------- the rates
    @ti.func
    def rates(self, go):
        """dρ/dt, dv/dt and dσ/dt of each soil particle in one loop over its neighbours:
        continuity and momentum (E2) with the full stress, Monaghan's artificial viscosity
        (E3–E6) with the soil's sound speed c_s0 and its own α_Π, β_Π, the SPH velocity
        gradient that gives the strain rate and spin (E21–E22), and, among soil particles
        only, the stress diffusion (E24–E26: 2 ζ h c_s0 Σ_j Γ_ij [(x_j - x_i)·∇_i W_ij /
        (r² + 0.01 h²)] V_j, Γ_ij the stress difference less the geostatic one; with
        ``stress_diffusion_region = "interior"`` only where the kernel is whole)
        (``_soil_pair``). The ghosts (no slip, with their interpolated stress) enter the
        continuity, momentum, viscosity and velocity gradient, and push soil that has come
        closer to the face than its standoff (``soil_wall_repulsion``, a bounded soft-sphere force)
        (``_ghost_pair``). Then the Drucker–Prager stress rate with the Jaumann terms
        (E14–E20, physics.soil.stress_rate) plus the diffusion."""
        sp = self.particles
        for i in range(sp.count() * go):
            prm = self.params[None]
            rho_i = sp.rho[i]
            me = self.Me(x=sp.x[i], v=sp.v[i], rho=rho_i, sigma=sp.sigma[i],
                         sigma_zz=self._zz("sigma_zz", i))
            sums = self.Rates(acc=self.run_params[None].gravity, drho=0.0,
                              grad_v=ti.Matrix.zero(self.real, self.dim, self.dim),
                              diffusion=ti.Matrix.zero(self.real, self.dim, self.dim), diffusion_zz=0.0,
                              density_diffusion=0.0,
                              # Σ_j W_ij V_j, i included
                              shepard=self.nbr.kernel(0.0) * sp.mass[i] / rho_i,
                              whole_kernel=1)
            self.nbr.for_each_neighbour(me.x, sp, self._soil_pair, me, sums)
            if ti.static(self.has_walls):
                if self.walls.near(me.x):
                    self.nbr.for_each_neighbour(me.x, self.walls.particles, self._ghost_pair,
                                                me, sums)
            drho, acc = sums.drho, sums.acc
            if ti.static(self.coupled):
                drho_water, acc_water = self.interface.sums(self.water.particles, me.x, me.v,
                                                            me.rho, me.sigma)
                drho += drho_water
                acc += acc_water
            if ti.static(self.density_delta > 0.0):
                drho += self.density_delta * self.h * prm.sound_speed * sums.density_diffusion
            strain_rate, spin = model.strain_rate_and_spin(sums.grad_v)
            rate, rate_zz, lam = model.stress_rate(
                me.sigma, me.sigma_zz, strain_rate, spin, prm.shear_modulus, prm.bulk_modulus,
                prm.alpha_phi, prm.k_c, prm.sin_psi)
            if ti.static(self.diffusion):
                apply = True
                if ti.static(self.interior_only):
                    apply = sums.whole_kernel != 0 and sums.shepard >= FULL_SUPPORT
                if apply:
                    scale = 2.0 * prm.zeta * self.h * prm.sound_speed
                    rate += scale * sums.diffusion
                    rate_zz += scale * sums.diffusion_zz
            sp.dv[i] = acc
            sp.drho[i] = drho
            sp.dsigma[i] = rate
            if ti.static(self.plane):
                sp.dsigma_zz[i] = rate_zz
            sp.plastic_rate[i] = model.plastic_shear_rate(lam)
            ti.atomic_max(self.clock.max_speed2[None], me.v.norm_sqr())  # the next dt (E33)
            ti.atomic_max(self.clock.max_accel2[None], acc.norm_sqr())

    @ti.func
    def _soil_pair(self, me: ti.template(), j, x_ij, r2, sums: ti.template()):
        """Soil particle j's share of i's rates: E2 with the full stress, E3–E6, E21's
        velocity gradient, E12 among the soil if on, E24–E26's stress diffusion."""
        prm = self.params[None]
        gravity = self.run_params[None].gravity
        sp = self.particles
        grad_w = self.nbr.grad_w(x_ij, ti.sqrt(r2))
        rho_j, mass_j = sp.rho[j], sp.mass[j]
        volume_j = mass_j / rho_j
        v_ij = me.v - sp.v[j]
        sums.drho += fluid.continuity_term(me.rho, volume_j, v_ij, grad_w)
        sums.acc += model.stress_acceleration(me.sigma, sp.sigma[j], me.rho, rho_j, mass_j,
                                              grad_w)
        pi_ij = fluid.monaghan_pi(v_ij, x_ij, r2, self.h, prm.sound_speed,
                                  0.5 * (me.rho + rho_j), prm.alpha, prm.beta)
        sums.acc -= mass_j * pi_ij * grad_w
        sums.grad_v += fluid.velocity_gradient_term(volume_j, -v_ij, grad_w)
        if ti.static(self.density_delta > 0.0):
            sums.density_diffusion += fluid.delta_sph_term(me.rho, rho_j, 0.0, x_ij, r2, self.h,
                                                           volume_j, grad_w)
        if ti.static(self.diffusion and self.interior_only):
            sums.shepard += self.nbr.kernel(ti.sqrt(r2)) * volume_j
        if ti.static(self.diffusion):          # the stress diffusion's variant
            d, d_zz = self.stress_term.pair(me, sp, j, x_ij, r2, self.h, volume_j, grad_w,
                                            prm, gravity)
            sums.diffusion += d
            sums.diffusion_zz += d_zz

    @ti.func
    def _ghost_pair(self, me: ti.template(), g, x_ig, r2, sums: ti.template()):
        """Ghost g's share of i's rates, with its interpolated stress and no-slip velocity,
        and the wall's bounded repulsion if on."""
        prm = self.params[None]
        walls = self.walls.particles
        grad_w = self.nbr.grad_w(x_ig, ti.sqrt(r2))
        volume_g = walls.volume[g]
        mass_g = prm.rho0 * volume_g
        v_ig = me.v - walls.soil_v[g]
        sums.drho += fluid.continuity_term(me.rho, volume_g, v_ig, grad_w)
        sums.acc += model.stress_acceleration(me.sigma, walls.soil_sigma[g], me.rho, prm.rho0,
                                              mass_g, grad_w)
        pi_ig = fluid.monaghan_pi(v_ig, x_ig, r2, self.h, prm.sound_speed,
                                  0.5 * (me.rho + prm.rho0), prm.alpha, prm.beta)
        sums.acc -= mass_g * pi_ig * grad_w
        sums.grad_v += fluid.velocity_gradient_term(volume_g, -v_ig, grad_w)
        sums.whole_kernel = 0
        if ti.static(self.repulsion > 0.0):
            sums.acc += boundary.repulsive_wall_acceleration(
                x_ig, r2, self.repulsion_r0, self.repulsion * prm.sound_speed * prm.sound_speed)

    # ----------------------------------------------------------- the leap-frog
    @ti.func
    def leapfrog(self, go):
        """E32 leap-frog with a variable step, as the water's (v, ρ and σ kicked by
        ½(dt_{n-1} + dt_n) times their rates, x drifted by dt_n v^{n+1/2}), with Bui et al.
        2008's return mapping (tension cracking, stress scaling; physics.soil) applied to
        the half-step stress, and to the whole-step stress predicted from it that the next
        step's passes see. The accumulated plastic strain grows by E20's λ̇/sqrt(3) over
        the kick and by what the return mapping removes. dt_n = min(C h / (c_p + max|v|)
        (E33 with the P-wave speed c_p ≥ c_s0), C_f sqrt(h / max|a|)); in a coupled scene
        the water's leap-frog chose it for both. Then the checks."""
        prm = self.params[None]
        dt, kick = self.clock.dt[None], self.clock.kick[None]
        if ti.static(not self.has_water):
            dt = self.clock.acoustic_and_force_step(prm.p_wave_speed)
            kick = self.clock.begin(dt, go)
        sp = self.particles
        for i in range(sp.count() * go):
            a, drho = sp.dv[i], sp.drho[i]
            dsigma, dsigma_zz = sp.dsigma[i], self._zz("dsigma_zz", i)
            v_half = sp.v_half[i] + kick * a
            rho_half = sp.rho_half[i] + kick * drho
            sigma_half, sigma_zz_half, removed = model.return_mapping(
                sp.sigma_half[i] + kick * dsigma,
                self._zz("sigma_zz_half", i) + kick * dsigma_zz,
                prm.alpha_phi, prm.k_c, prm.shear_modulus)
            x = sp.x[i] + dt * v_half
            sigma, sigma_zz, _ = model.return_mapping(
                sigma_half + 0.5 * dt * dsigma, sigma_zz_half + 0.5 * dt * dsigma_zz,
                prm.alpha_phi, prm.k_c, prm.shear_modulus)
            v = v_half + 0.5 * dt * a
            sp.x[i] = x
            sp.v_half[i] = v_half
            sp.rho_half[i] = rho_half
            sp.sigma_half[i] = sigma_half
            sp.v[i] = v
            sp.rho[i] = rho_half + 0.5 * dt * drho
            sp.sigma[i] = sigma
            if ti.static(self.plane):
                sp.sigma_zz_half[i] = sigma_zz_half
                sp.sigma_zz[i] = sigma_zz
            sp.plastic_strain[i] += kick * sp.plastic_rate[i] + removed
            finite = self._finite(sigma, sigma_zz)
            code = self.checks.failure_code(x, v, sp.rho[i], prm.p_wave_speed, finite)
            if ti.static(self.outflow):
                if self.checks.left(code):       # out of the domain or the tank: removed
                    sp.kind[i] = ParticleSet.DEAD
                    ti.atomic_add(self.removed[None], 1)
                    code = 0
            if code != 0:
                self.checks.report(sp.id[i], 1, code)

    @ti.func
    def _zz(self, name: ti.template(), i):
        """Soil particle i's value of the field ``name`` (σ_zz, its half step or its rate)
        in 2D, plane strain; 0 in 3D, where σ holds σ_zz and the field is not made."""
        # a return in each branch, not a local set to 0 and then to the field: with the
        # latter the 2D step's compiled code, and its last bits, came out otherwise
        if ti.static(self.plane):
            return ti.static(getattr(self.particles, name))[i]
        else:
            return ti.cast(0.0, self.real)

    @ti.func
    def _finite(self, sigma, sigma_zz):
        """Every component of the stress finite (2D: σ_xx, σ_yy, σ_xy and σ_zz)."""
        ok = True
        if ti.static(self.plane):
            ok = self.checks.finite(sigma[0, 0]) and self.checks.finite(sigma[1, 1]) \
                and self.checks.finite(sigma[0, 1]) and self.checks.finite(sigma_zz)
        else:
            for a, b in ti.static(ti.ndrange(3, 3)):
                if ti.static(b >= a):
                    ok = ok and self.checks.finite(sigma[a, b])
        return ok

    # ----------------------------------------------------------- read-out
    def state(self, initial_x: np.ndarray) -> dict[str, np.ndarray]:
        """Soil fields in the scene's particle order, float64, with the derived outputs:
        mean stress I1/3, sqrt(J2), displacement from ``initial_x``, and ``erodible`` (the
        paper's figure 9: displaced by more than the initial spacing Δx)."""
        names = ("sigma_zz",) if self.plane else ()
        s = self.particles.gather("x", "v", "rho", "mass", "sigma", "plastic_strain", "id",
                                  *names)
        ids = s.pop("id")                    # the live particles' rows of ``initial_x``
        s = {k: v.astype(np.float64) for k, v in s.items()}
        initial_x = initial_x[ids]
        mean, j2 = stress_invariants(s["sigma"], s.get("sigma_zz"))
        s["mean_stress"] = mean
        s["sqrt_j2"] = np.sqrt(np.maximum(j2, 0.0))
        s["displacement"] = s["x"] - initial_x
        # the paper's erodible state (figure 9): moved more than the initial spacing
        s["erodible"] = np.linalg.norm(s["displacement"], axis=1) > self.dx
        return s


def stress_invariants(sigma: np.ndarray, sigma_zz: np.ndarray | None):
    """(I1/3, J2) of stresses (N, d, d), numpy: in 2D with σ_zz beside the in-plane part
    (plane strain), in 3D of the whole tensor (``sigma_zz`` None)."""
    if sigma_zz is None:
        mean = np.trace(sigma, axis1=1, axis2=2) / 3.0
        dev = sigma - mean[:, None, None] * np.eye(sigma.shape[1])
        return mean, 0.5 * np.sum(dev * dev, axis=(1, 2))
    mean = (sigma[:, 0, 0] + sigma[:, 1, 1] + sigma_zz) / 3.0
    dev_xx, dev_yy, dev_zz = sigma[:, 0, 0] - mean, sigma[:, 1, 1] - mean, sigma_zz - mean
    return mean, 0.5 * (dev_xx ** 2 + dev_yy ** 2 + dev_zz ** 2) + sigma[:, 0, 1] ** 2
