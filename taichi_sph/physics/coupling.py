"""Water–soil coupling: what a pair of particles of different phases exchange.

Both phases share E2's momentum (the pair's stress sum, with σ = -p I for the water, comes
from ``soil.stress_acceleration``); on top of it the seepage force of Darcy's law (E28),
applied to pairs of different phases only, as the paper does after Fourtakas & Rogers 2016
(E29). Notation as MODEL.md; f is a force per unit volume.
"""
import taichi as ti


@ti.func
def seepage_force(v_water, v_soil, gamma_water, porosity, permeability):
    """E28: f = γ_f n (v_f - v_s) / k, the drag per unit volume the water exerts on the soil
    (γ_f = ρ_f |g|, n the porosity, k the permeability in m/s)."""
    return gamma_water * porosity / permeability * (v_water - v_soil)


@ti.func
def seepage_acceleration(force, mass_j, rho_i, rho_j, w_ij):
    """E29, one pair: m_j f_ij W_ij / (ρ_i ρ_j). The soil particle adds it and the water
    particle subtracts it (with the other's m_j): m_i times one plus m_j times the other is
    zero, so the pair's momentum is exchanged, never made."""
    return mass_j * w_ij / (rho_i * rho_j) * force
