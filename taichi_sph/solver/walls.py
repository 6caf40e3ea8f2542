"""The ghost particles of the walls: their fixed arrays, and a gate that rises.

The ghosts are shared by the phases: the water sets their pressure (solver/water.py, E30–E31)
and the soil their stress (solver/soil.py), each adding the fields it needs before
``upload``. A gate (``walls[].lift_speed_m_s``) moves its box's ghosts at each step
(``lift``), and the walls are re-sorted by cell.
"""
import numpy as np
import taichi as ti

from ..config import variants
from ..core.particles import ParticleSet


@ti.data_oriented
class GhostWalls:
    """The ghosts of ``scene.solid_boxes``. Which fixed arrays they keep follows the
    water's and the soil's wall options (``numerics.water_wall``, ``ghost_sampling``,
    ``wall_normal``, ``wall_tension``) and whether a box rises."""

    def __init__(self, scene, plan, grid, real, deterministic: bool):
        model = plan.walls                   # the plan's WallModel
        self.real, self.dim = real, scene.dim
        # numerics.water_wall: "adami2012" (dummy particles, the default) or "mirror_ghosts"
        # (whose options are the ghost_sampling and wall_* keys); the water reads these
        self.dummy = model.water_wall == "adami2012"
        self.mirrors = model.ghost_sampling == "mirror_point"     # mirror points, any phase's
        self.mirror_sampling = self.mirrors and not self.dummy   # the water's, at them
        self.geometric_normal = (model.normal == "geometric" and not self.mirror_sampling
                                 and not self.dummy)
        # numerics.wall_tension: its module (config/variants.py, physics/wall_tension/); with
        # "hold_off_face" (the default) the wall holds water in tension off its face
        self.tension = variants.term_module(variants.WALL_TENSION, model.tension)
        self.hold_tension = self.tension.HOLDS
        self.lifted = plan.lifted_walls
        # the wall's own normal: for the geometric normal, the held tension, a moving gate,
        # the dummies' normal artificial viscosity
        self.normals = (self.geometric_normal or self.hold_tension or self.lifted
                        or (self.dummy and model.viscosity))
        # where the velocity is mirrored about the wall's own normal, a corner ghost takes
        # the reflection through both walls instead (scene.mirror.wall_images)
        self.corners = self.geometric_normal or self.mirror_sampling
        self.particles = ParticleSet("walls", scene.wall_x.shape[0], grid, deterministic)
        self.grid = grid
        # fixed walls: per cell, 1 where ghosts lie in the block a neighbour loop from it
        # walks (``mark_cells_near``), so that a particle far from every wall skips that
        # loop's rows (``near``: in a 3D tank most water, 25 row lookups each)
        self.cells_near = None if self.lifted else ti.field(ti.i32, shape=grid.num_cells)
        g = self.particles
        g.add("x", real, (self.dim,), state=True)
        g.add("mass", real, state=True)
        if self.mirrors:
            g.add("x_mirror", real, (self.dim,), state=True)
        if self.normals:
            g.add("normal", real, (self.dim,), state=True)
        if self.hold_tension:
            g.add("depth", real, state=True)     # the ghost's distance behind the face
        if self.corners:
            g.add("corner", ti.i32, state=True)  # 1: mirrored through a corner
        self.box_lift = None
        if self.lifted:
            # each ghost's box (scene.solid_boxes); per box its lift so far, this step's
            # rise, and the velocity that rise gives the ghost images (lift)
            g.add("box", ti.i32, state=True)
            n_boxes = len(scene.solid_boxes)
            self.box_lift = ti.field(real, shape=n_boxes)
            self.box_rise = ti.field(real, shape=n_boxes)
            self.box_velocity = ti.Vector.field(self.dim, real, shape=n_boxes)
            self.box_speed = ti.field(real, shape=n_boxes)
            self.box_height = ti.field(real, shape=n_boxes)
            self.box_lifts = np.array(scene.wall_lifts, dtype=np.float64).reshape(n_boxes, 2)

    def initial_values(self, scene, with_volume: bool) -> list[tuple]:
        """The ghosts' fixed arrays (every phase has added its fields by now; to be sorted by
        cell), a gate back where it started: (field, array) pairs for a ``FieldTransfer``."""
        density = (scene.cfg.materials.water or scene.cfg.materials.soil).density
        arrays = dict(x=scene.wall_x, mass=density * scene.wall_volume)
        if with_volume:                     # the soil's ghosts weigh by their volume
            arrays["volume"] = scene.wall_volume
        if self.mirrors:
            arrays["x_mirror"] = scene.wall_mirror
        if self.normals:
            arrays["normal"] = scene.wall_normals
        if self.hold_tension:
            arrays["depth"] = scene.wall_depths
        if self.corners:
            arrays["corner"] = scene.wall_corners.astype(np.int32)
        boxes = []
        if self.lifted:
            arrays["box"] = scene.wall_box.astype(np.int32)
            lifts, n_boxes = self.box_lifts, self.box_lifts.shape[0]
            boxes = [(self.box_speed, lifts[:, 0]), (self.box_height, lifts[:, 1]),
                     (self.box_lift, np.zeros(n_boxes)),
                     (self.box_velocity, np.zeros((n_boxes, self.dim)))]
        return self.particles.initial_values(**arrays) + boxes

    @ti.kernel
    def mark_cells_near(self):
        """``cells_near`` from the ghosts in cell order (after they are sorted)."""
        for c in range(self.grid.num_cells):
            self.cells_near[c] = self.particles.cells.any_within_reach(
                self.grid.cell_of_index(c))

    @ti.func
    def near(self, x):
        """Whether a neighbour loop from x can meet a ghost (always, where a gate moves
        them)."""
        found = True
        if ti.static(not self.lifted):
            found = self.cells_near[self.grid.cell_index(self.grid.cell_coords(x))] != 0
        return found

    @ti.func
    def lift(self, time, dt, go):
        """A gate (``walls[].lift_speed_m_s``): each lifted box stands at min(U t, its lift
        height) above where it started; its ghosts and their mirror points rise by this
        step's share, and its velocity, rise/dt upwards (along the last axis), is what
        ``advancing_velocity`` reads.
        A box that has stopped rises no more. Loops at the kernel's top level."""
        for b in range(self.box_lift.shape[0] * go):
            lift = ti.cast(ti.min(self.box_speed[b] * time, self.box_height[b]), self.real)
            rise = ti.max(lift - self.box_lift[b], 0.0)
            self.box_rise[b] = rise
            self.box_lift[b] = lift
            self.box_velocity[b] = self._upwards(rise / dt)
        for g in range(self.particles.count() * go):
            up = self._upwards(self.box_rise[self.particles.box[g]])
            self.particles.x[g] += up
            if ti.static(self.mirrors):
                self.particles.x_mirror[g] += up

    @ti.func
    def _upwards(self, length):
        """A vector of ``length`` along the vertical, the last axis."""
        out = ti.Vector.zero(self.real, self.dim)
        out[self.dim - 1] = length
        return out

    @ti.func
    def advancing_velocity(self, g):
        """The part of ghost g's wall velocity that advances on the particles,
        max(u·n, 0) n, with u the velocity of its box (``lift``; 0 for a fixed wall) and n
        the wall's normal towards the particles. A wall that advances pushes: a dummy
        particle moves with it, a mirror image takes 2 u_n - ṽ_n (no penetration of a
        moving wall). One that recedes, as a lifted gate's bottom does, is a wall at rest
        where it now stands and never sucks the water or the soil after it (the image about
        u would recede at 2u, and its continuity pull water into the gap as a jet faster
        than the head drives: a column released by a gate lifted at 4 m/s then ran 20%
        ahead of one whose gate was removed). The tangential motion of a gate changes
        nothing at a free-slip wall, and the gate touches the bed with its bottom face
        only."""
        advance = ti.Vector.zero(self.real, self.dim)
        if ti.static(self.lifted):
            u, n = self.box_velocity[self.particles.box[g]], self.particles.normal[g]
            advance = ti.max(u.dot(n), 0.0) * n
        return advance

    def state(self) -> dict:
        """The ghosts' positions, and where the water sets them their pressure and density,
        float64, in the scene's order."""
        names = ("x", "p", "rho") if hasattr(self.particles, "p") else ("x",)
        return {k: v.astype(np.float64) for k, v in self.particles.gather(*names).items()}
