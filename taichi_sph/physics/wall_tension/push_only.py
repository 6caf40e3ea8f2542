"""A wall that pushes and never pulls: no water–ghost pair keeps its tension."""
import taichi as ti

HOLDS = False


@ti.func
def held(walls: ti.template(), g, x_ig, v_ig, hold_distance):
    """Never: every pair's pressures are taken ≥ 0."""
    return False
