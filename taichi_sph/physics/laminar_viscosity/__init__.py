"""The laminar viscosity's variants (numerics.laminar_viscosity), one module each,
registered in config/variants.py. Each has ``pair``: the viscous acceleration of water
particle i from j, which the water's rates sum."""
