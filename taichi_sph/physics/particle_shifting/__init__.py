"""Particle shifting's variants (numerics.particle_shifting), one module each, registered in
config/variants.py. Each has ``pair`` (one neighbour's share, water or ghost, of the sums
the water's rates keep for it: ``grad_c``, ``gradient_sum`` and ``b``), ``direction`` (the
shift's direction from them, kept per particle) and ``displacement`` (the leap-frog's
δr from that direction, ``scale`` = A U_max dt, at most ``MAX_SHIFT`` Δx)."""
