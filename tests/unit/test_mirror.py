"""Mirror points of the ghost walls: the image of each ghost across the wetted surface."""
import numpy as np

from taichi_sph.config import load_config
from taichi_sph.scene import build_scene


def _mirror_of(scene, point):
    i = int(np.argmin(np.sum((scene.wall_x - point) ** 2, axis=1)))
    return scene.wall_x[i], scene.wall_mirror[i]


def test_tank_ghosts_mirror_across_their_wetted_face_and_corners():
    scene = build_scene(load_config("configs/dam_break.toml"))
    dx = 0.015
    g, m = _mirror_of(scene, [-0.5 * dx, 0.2925])            # left wall, first layer
    np.testing.assert_allclose(m, [0.5 * dx, g[1]], atol=1e-12)
    g, m = _mirror_of(scene, [1.0, -1.5 * dx])                # floor, second layer: up, not down
    np.testing.assert_allclose(m, [g[0], 1.5 * dx], atol=1e-12)
    g, m = _mirror_of(scene, [3.22 + 2.5 * dx, 0.5025])       # right wall, third layer
    np.testing.assert_allclose(m, [3.22 - 2.5 * dx, g[1]], atol=1e-12)
    g, m = _mirror_of(scene, [-2.5 * dx, -1.5 * dx])          # under the corner: through it
    np.testing.assert_allclose(m, -g, atol=1e-12)
    # every image lies in the tank's water side, at the ghost's distance from the wall
    assert np.all(scene.wall_mirror[:, 0] > 0) and np.all(scene.wall_mirror[:, 0] < 3.22)
    assert np.all(scene.wall_mirror[:, 1] > 0)
