"""A test-only variant of numerics.density_diffusion (tests/physics/test_variants.py): twice
Molteni & Colagrossi's term, so that with δ/2 it must give what molteni2009 gives with δ."""
import taichi as ti

from taichi_sph.physics import fluid


@ti.func
def pair(rho_i, rho_j, x_ij, r2, h, volume_j, grad_w, params):
    """2 ψ_ij·∇_i W_ij V_j (E12–E13 doubled)."""
    return 2.0 * fluid.delta_sph_term(rho_i, rho_j, 0.0, x_ij, r2, h, volume_j, grad_w)
