"""Molteni & Colagrossi (2009)'s δ-SPH density diffusion, E12–E13 as the paper writes it."""
import taichi as ti

from .. import fluid


@ti.func
def pair(rho_i, rho_j, x_ij, r2, h, volume_j, grad_w, params):
    """E12–E13, one pair: ψ_ij·∇_i W_ij V_j with ψ_ij = 2 (ρ_j - ρ_i)(x_j - x_i) /
    (r² + 0.01 h²) (``params``: the water's constants, not read)."""
    return fluid.delta_sph_term(rho_i, rho_j, 0.0, x_ij, r2, h, volume_j, grad_w)
