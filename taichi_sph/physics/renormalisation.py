"""The renormalisation matrix B_i of Marrone et al. (2010) and what is read from it.

    B_i = Σ_j V_j (x_j - x_i) ⊗ ∇_i W_ij

is the identity where particle i's kernel is full and evenly filled. Its smallest eigenvalue
λ_i tells how far from that the neighbourhood is: about 0.5 on a flat free surface, 0.93 one
layer below it, under 0.4 in spray. Particle shifting (physics/particle_shifting/sun2017.py) reads the free
surface from it; the renormalised continuity (physics/fluid.py) divides the velocity
gradient by it, so that the divergence of any linear velocity field comes out exact on any
arrangement of particles (Bonet & Lok 1999's correction, applied to the gradient of v).
"""

import taichi as ti


@ti.func
def renormalisation_term(volume_j, x_ij, grad_w):
    """One pair of B_i = Σ_j V_j (x_j - x_i) ⊗ ∇_i W_ij (x_ij = x_i - x_j)."""
    return -volume_j * x_ij.outer_product(grad_w)


@ti.func
def smallest_eigenvalue(b):
    """The smaller eigenvalue of B's symmetric part (2 × 2, closed form)."""
    mean = 0.5 * (b[0, 0] + b[1, 1])
    half_diff = 0.5 * (b[0, 0] - b[1, 1])
    off = 0.5 * (b[0, 1] + b[1, 0])
    return mean - ti.sqrt(half_diff * half_diff + off * off)


@ti.func
def renormalised_divergence(grad_v, b):
    """∇·v = tr(G B⁻¹), G = Σ_j V_j (v_j - v_i) ⊗ ∇_i W_ij: exact for a linear v = A x on
    any arrangement (then G = A B), where the plain sum tr(G) reads tr(A B)."""
    return (grad_v @ b.inverse()).trace()
