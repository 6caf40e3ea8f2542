"""Particle shifting (the PST of Sun et al. 2017's δ+-SPH, which the paper names as its
next step): each step, water particles move a little down the gradient of their own
concentration, so that they stay evenly spread; velocity and density are left as they are.

    δr_i = -A h U_max dt Σ_j [1 + R (W_ij / W(Δx))^n] ∇_i W_ij V_j,

with A = 4, R = 0.2 and n = 4 (``numerics.shifting_coefficient`` and
``numerics.shifting_anti_clustering`` set A and R, compiled into the kernels). Sun et al.
write the factor as CFL·Ma·(2h)², which is 4 h U_max dt for dt = CFL h / c0 and
Ma = U_max / c0. The sum runs over water and ghosts, so that a wall counts as full and the
water next to it is spread as evenly as inside. Shifting moves particles without work: with
R = 0.2 the dam break's energy rises by up to 3e-5 E0 between samples early in the
collapse; with R = 0 it never rises (benchmarks/RESULTS_water.md).

Near a free surface the sum would push particles out of the water, so only the tangential
part of δr is kept there. The surface is found from the renormalisation matrix
B_i of Marrone et al. (2010) (physics/renormalisation.py): its smallest eigenvalue λ_i is 1
inside the water, about 0.5 on a flat surface and 0.93 one layer below it. The outward
normal is -B_i⁻¹ Σ_j ∇_i W_ij V_j. Spray, with λ_i below LAMBDA_SPLASH, does not shift.

(Sun et al. also project the particles within a kernel's reach of the surface. Judging that
needs each neighbour's surface flag from the last step, and reading it in the fused
neighbour loop cost 40–65% of the step at H/Δx = 80. A threshold of 0.95 on the particle's
own λ takes in the first two layers below a flat surface, and it left the dam break's energy
record as it was.)
"""

import taichi as ti

from ..renormalisation import renormalisation_term, smallest_eigenvalue

ANTI_CLUSTERING_N = 4        # n of Sun et al. 2017 (A and R come from the config)
LAMBDA_INTERIOR = 0.95       # smallest eigenvalue of B_i at or above which it is inside
LAMBDA_SPLASH = 0.4          # below it, spray or a thin splash: no shift
MAX_SHIFT = 0.05             # Δx: the largest shift in one step (a guard; rarely reached)


@ti.func
def concentration_gradient_term(w_ij, w_dx, volume_j, grad_w, anti_clustering):
    """One pair of Σ_j [1 + R (W_ij / W(Δx))^n] ∇_i W_ij V_j, R = ``anti_clustering``."""
    q = w_ij / w_dx
    return volume_j * (1.0 + anti_clustering * q ** ANTI_CLUSTERING_N) * grad_w


@ti.func
def pair(sums: ti.template(), w_ij, w_dx, volume_j, x_ij, grad_w, anti_clustering):
    """Neighbour j's share of the shift's sums (``sums``: the water's rates): the
    concentration gradient ``grad_c``, Σ_j ∇_i W_ij V_j (``gradient_sum``) and Marrone's
    B_i (``b``), with W_ij = ``w_ij`` and W(Δx) = ``w_dx``."""
    sums.grad_c += concentration_gradient_term(w_ij, w_dx, volume_j, grad_w, anti_clustering)
    sums.gradient_sum += volume_j * grad_w
    sums.b += renormalisation_term(volume_j, x_ij, grad_w)


@ti.func
def direction(sums: ti.template(), h):
    """The shift's direction from the rates' sums (``shift_direction``)."""
    return shift_direction(sums.grad_c, sums.b, sums.gradient_sum, h)


@ti.func
def shift_direction(grad_c, b, kernel_gradient_sum, h):
    """-h Σ_j [...] ∇_i W_ij V_j, the dimensionless direction of δr_i. Near a free surface
    (λ_i below LAMBDA_INTERIOR) its part along the outward normal is removed. Spray (λ_i
    below LAMBDA_SPLASH) does not shift at all."""
    out = -h * grad_c
    lam = smallest_eigenvalue(b)
    if lam < LAMBDA_SPLASH:
        out *= 0.0
    elif lam < LAMBDA_INTERIOR:
        normal = -(b.inverse() @ kernel_gradient_sum)
        norm2 = normal.norm_sqr()
        if norm2 > 0.0:
            normal /= ti.sqrt(norm2)
            out -= out.dot(normal) * normal
    return out


@ti.func
def displacement(shift, scale, max_shift):
    """δr_i = scale · ``shift`` (the direction), its length capped at max_shift."""
    ds = scale * shift
    size = ds.norm()
    if size > max_shift:
        ds *= max_shift / size
    return ds
