"""Whether a wall holds water in tension (numerics.wall_tension): one module a variant,
registered in config/variants.py. Each has ``HOLDS`` (whether it reads the ghosts' normal
and depth behind the face, which the walls then keep) and ``held``: whether a water–ghost
pair keeps its pressures as they are, tension included; a pair that is not held takes the
ghost's pressure ≥ 0 (and, with mirror ghosts, the particle's), so the wall only pushes
(solver/water.py, ``wall_pair_acceleration``)."""
