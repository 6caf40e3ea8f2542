"""taichi-sph: δ-SPH for fluid–soil interaction in Taichi (water solver, scene loader).

The package imports taichi only when a simulation starts, so configs can be read
and checked (``taichi-sph check``) without it.
"""
__version__ = "0.1.0"
