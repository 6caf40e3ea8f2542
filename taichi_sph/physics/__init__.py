"""Pure ``ti.func``s, one per physical term, each citing the paper's equation.

No fields and no kernels live here: the solver's fused neighbour loops call these.
"""
