"""The laminar viscosity as E10–E11 write it: the divergence of τ = 2μė, the shear stress
from an SPH velocity gradient that a pass of its own (WaterPhase.shear_stress) computes
into each particle's ``tau`` before the rates."""
import taichi as ti

from .. import fluid


@ti.func
def pair(me: ti.template(), particles: ti.template(), j, rho_j, mass_j, v_ij, x_ij, r2, h,
         grad_w, params):
    """E10–E11, one pair: m_j (τ_i/ρ_i² + τ_j/ρ_j²)·∇_i W_ij (physics.fluid.stress_acceleration)."""
    return fluid.stress_acceleration(me.tau, particles.tau[j], me.rho, rho_j, mass_j, grad_w)
