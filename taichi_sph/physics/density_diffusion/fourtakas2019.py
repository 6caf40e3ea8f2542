"""Fourtakas et al. (2019)'s density diffusion: E12–E13 on the dynamic density ρ - ρ_H, so
that the hydrostatic gradient of a still tank diffuses nothing."""
import taichi as ti

from .. import fluid


@ti.func
def pair(rho_i, rho_j, x_ij, r2, h, volume_j, grad_w, params):
    """E12–E13, one pair, with ψ_ij = 2 [(ρ_j - ρ_i) - (ρ^H_j - ρ^H_i)](x_j - x_i) /
    (r² + 0.01 h²), ρ^H_j - ρ^H_i = ρ_0 g·(x_j - x_i) / c_f0² for the linear EOS
    (``params``: the water's ρ_0, c_f0 and g)."""
    rho_h_ji = fluid.hydrostatic_density_difference(x_ij, params.gravity, params.rho0,
                                                    params.c0)
    return fluid.delta_sph_term(rho_i, rho_j, rho_h_ji, x_ij, r2, h, volume_j, grad_w)
