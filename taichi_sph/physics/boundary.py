"""Fixed ghost walls: Shepard-interpolated values (E30–E31) and Adami et al. (2012)."""

import taichi as ti


@ti.func
def shepard_weight(w_gj, volume_j):
    """E31's weight W_gj V_j; the sum over j normalises (Ŵ_gj = W_gj / Σ_k W_gk V_k)."""
    return w_gj * volume_j


@ti.func
def adami_hydrostatic_term(rho_j, x_gj, gravity, weight):
    """Adami et al. (2012) ghost pressure correction, one pair: ρ_j (g·(x_g - x_j)) Ŵ_gj.
    A ghost below the water gets the extra weight of the water column between them."""
    return rho_j * gravity.dot(x_gj) * weight


@ti.func
def free_slip_relative_velocity(v_i, toward_wall):
    """v_i - v_g for a free-slip wall at rest: the ghost moves with the water along the
    wall and not across it, so only the normal part (v_i·n) n is relative. A water
    particle sliding along the wall then leaves its density unchanged; with v_g = 0
    instead, sliding past the ghost lattice ripples the kernel sum by a few tenths of a
    percent, which c_f0² turns into ±10 kPa of pressure noise. The normal part is
    exactly what v_g = 0 gives, so approach and retreat stay consistent with the
    ghost geometry. ``toward_wall`` is any vector along n (the solver passes
    Σ_g V_g ∇_i W_ig); a zero vector gives zero."""
    out = v_i * 0.0
    norm2 = toward_wall.norm_sqr()
    if norm2 > 0.0:
        n = toward_wall / ti.sqrt(norm2)
        out = v_i.dot(n) * n
    return out
