"""Mirror points of the ghost walls: the image of each ghost across the wetted surface; the
ghosts behind a wall-force probe's face."""
import dataclasses

import numpy as np
import pytest

from taichi_sph.config import load_config
from taichi_sph.config.geometry import face_into_wall
from taichi_sph.scene import build_scene
from taichi_sph.scene.build import wall_face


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
    g, m = _mirror_of(scene, [3.22 + 2.5 * dx, 1.8 - 0.5 * dx])   # right wall's top: up
    np.testing.assert_allclose(m, [g[0], 1.8 + 0.5 * dx], atol=1e-12)
    g, m = _mirror_of(scene, [3.22 + 0.5 * dx, 1.8 - 0.5 * dx])   # as near both: the inner face
    np.testing.assert_allclose(m, [3.22 - 0.5 * dx, g[1]], atol=1e-12)
    # every image lies in the tank's water side or over a wall's top, at the ghost's
    # distance from the wall
    inside = (scene.wall_mirror[:, 0] > 0) & (scene.wall_mirror[:, 0] < 3.22)
    over_top = scene.wall_mirror[:, 1] > 1.8
    assert np.all(inside | over_top) and np.all(scene.wall_mirror[:, 1] > 0)
    np.testing.assert_allclose(scene.wall_mirror[over_top, 1] - 1.8,
                               1.8 - scene.wall_x[over_top, 1], atol=1e-12)


def test_wall_normals_are_unit_and_point_to_the_water():
    scene = build_scene(load_config("configs/dam_break.toml"))
    n = scene.wall_normals
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-12)
    dx = 0.015
    for point, expected in [([-0.5 * dx, 0.2925], [1.0, 0.0]),          # left wall
                            ([1.0, -1.5 * dx], [0.0, 1.0]),             # floor
                            ([3.22 + 2.5 * dx, 0.5025], [-1.0, 0.0]),   # right wall
                            ([3.22 + 2.5 * dx, 1.8 - 0.5 * dx], [0.0, 1.0]),   # its top
                            ([-2.5 * dx, -2.5 * dx], None)]:            # corner: towards it
        i = int(np.argmin(np.sum((scene.wall_x - point) ** 2, axis=1)))
        if expected is None:
            expected = -scene.wall_x[i] / np.linalg.norm(scene.wall_x[i])
            assert expected[0] > 0.7 and expected[1] > 0.7
        np.testing.assert_allclose(n[i], expected, atol=1e-12)


def test_only_ghosts_beyond_both_faces_of_a_corner_are_mirrored_through_it():
    """Their velocity image is the reflection through both walls (v_g = -ṽ), so the
    flag must hold for the corner squares only, not for the ghosts of either face."""
    scene = build_scene(load_config("configs/dam_break.toml"))
    dx = 0.015
    corner = scene.wall_corners
    for point, expected in [([-2.5 * dx, -1.5 * dx], True),             # under the left corner
                            ([3.22 + 0.5 * dx, -0.5 * dx], True),       # under the right one
                            ([-0.5 * dx, 0.5 * dx], False),             # left wall, lowest row
                            ([0.5 * dx, -2.5 * dx], False),             # floor, first column
                            ([1.0, -1.5 * dx], False)]:
        i = int(np.argmin(np.sum((scene.wall_x - point) ** 2, axis=1)))
        assert bool(corner[i]) is expected, point
    # a corner ghost's image differs from it in both coordinates, a face ghost's in one
    moved = np.abs(scene.wall_mirror - scene.wall_x) > 1e-12
    np.testing.assert_array_equal(corner, moved.all(axis=1))


def test_a_wall_force_face_takes_the_rows_of_ghosts_behind_it():
    """P1's face, y = 0.160 down to 0.070 m on the right wall, at Δx = 0.015 m: the ghost
    rows behind it are at y = 0.0825 … 0.1575 (six), so its band runs half a spacing past
    them, 0.075 to 0.165 m (0.09 m, as the face), and points into the wall (+x)."""
    cfg = load_config("configs/dam_break.toml")
    scene = build_scene(cfg)
    p1_force = next(p for p in cfg.probes if p.name == "P1_force")
    along, into_wall, start, end = wall_face(p1_force, cfg, scene.wall_x)
    centre_y = 0.115
    np.testing.assert_allclose(along, [0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(into_wall, [1.0, 0.0], atol=1e-12)
    # along points down, so the band's start is its top
    assert centre_y - start == pytest.approx(0.165) and centre_y - end == pytest.approx(0.075)
    # a face on no wall has no normal into one
    assert face_into_wall(cfg, dataclasses.replace(p1_force, position=(3.0, 0.16))) is None
