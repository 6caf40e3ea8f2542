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
def free_slip_ghost_velocity(v_interpolated, toward_water, through_corner=False):
    """Free-slip ghost velocity for a wall at rest: the water velocity interpolated at
    the ghost, ṽ, with its normal part reversed, v_g = ṽ - 2 (ṽ·n) n. The tangential
    flow field carries on into the wall (no shear, and a sliding particle's density is
    left alone, where v_g = 0 would ripple it as it passes the ghost lattice), while
    the normal flow is mirrored (no penetration). ``toward_water`` is any vector along
    n; a zero vector leaves ṽ unchanged. A ghost mirrored through a corner
    (``through_corner``) is the image through both walls that meet there: both components
    are normal to one of them, so both are reversed, v_g = -ṽ."""
    out = v_interpolated
    norm2 = toward_water.norm_sqr()
    if through_corner:
        out = -v_interpolated
    elif norm2 > 0.0:
        n = toward_water / ti.sqrt(norm2)
        out = v_interpolated - 2.0 * v_interpolated.dot(n) * n
    return out


@ti.func
def repulsive_wall_acceleration(x_ig, r2, r0, strength):
    """A bounded repulsion of ghost g on particle i, per unit mass, x_ig = x_i - x_g:
    (D / r0) (1 - r/r0)² x_ig / r for r < r0, else 0, the soft-sphere form of dissipative
    particle dynamics (Groot & Warren 1997) squared so that it starts smoothly. With r0
    the lattice spacing a particle at its natural standoff from the face never feels it;
    one that has come closer is pushed back by at most D / r0, the energy it can give
    being at most D / 3 (Monaghan 1994's 12-4 form grows as (r0/r)^12 and throws a grain
    displaced by a fifth of a spacing: benchmarks/STABILITY.md)."""
    acc = x_ig * 0.0
    if r2 < r0 * r0 and r2 > 0.0:
        r = ti.sqrt(r2)
        gap = 1.0 - r / r0
        acc = strength / r0 * gap * gap / r * x_ig
    return acc
