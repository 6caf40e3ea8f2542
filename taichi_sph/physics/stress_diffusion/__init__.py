"""The soil's stress diffusion's variants (numerics.stress_diffusion), one module each,
registered in config/variants.py. Each has ``pair``: soil particle j's share of i's
diffusion sums (in-plane, zz), which the soil's rates multiply by 2 ζ h c_s0."""
