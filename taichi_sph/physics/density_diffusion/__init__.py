"""The δ-SPH density diffusion's variants (numerics.density_diffusion), one module each,
registered in config/variants.py. Each has ``pair``: the term's share of pair ij, E12–E13's
ψ_ij·∇_i W_ij V_j, which the water's rates sum and multiply by δ h c_f0."""
