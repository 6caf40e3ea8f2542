"""Morris, Fox & Zhu (1997)'s laminar viscosity: ∇·(2μė) in a pairwise form."""
import taichi as ti

from .. import fluid


@ti.func
def pair(me: ti.template(), particles: ti.template(), j, rho_j, mass_j, v_ij, x_ij, r2, h,
         grad_w, params):
    """Morris et al. 1997's viscous acceleration of i from j (E10–E11's term as a pair:
    physics.fluid.morris_viscous_acceleration), with μ = ``params.mu``."""
    return fluid.morris_viscous_acceleration(params.mu, me.rho, rho_j, mass_j, v_ij, x_ij, r2,
                                             h, grad_w)
