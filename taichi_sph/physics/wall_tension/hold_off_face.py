"""A wall that holds water in tension off its face, as the atmosphere holds real water to a
wall: a particle at least ``hold_distance`` off the face (0.4 Δx, near its natural standoff
of Δx/2) that moves away from a ghost keeps both pressures of that pair, the dummy's
extrapolated tension included. The pull then only slows the pair's separation and never
draws a particle in. A wall that only pushes lets its continuity term stretch water it does
not hold; holding tension any closer, or for approaching particles too, draws water through
the floor after the impact (benchmarks/WALL_STUDY.md)."""
import taichi as ti

HOLDS = True        # reads the ghosts' normal and their depth behind the face


@ti.func
def held(walls: ti.template(), g, x_ig, v_ig, hold_distance):
    """Ghost g's pair with the particle at x_g + x_ig moving at v_g + v_ig: held when the
    particle is off the face by ``hold_distance`` or more and leaves the ghost."""
    off_face = x_ig.dot(walls.normal[g]) - walls.depth[g]
    return off_face >= hold_distance and v_ig.dot(x_ig) > 0.0
