"""solver.checks.Checks on single points: where a particle is inside a wall (code 4),
outside an open tank's walls (code 6, what domain.outflow removes), and where it is still
in the tank or on a wall's wetted top (0), at the dam break's tank and spacing."""
import pytest

from taichi_sph.config import load_config
from taichi_sph.scene import build_scene
from taichi_sph.solver.checks import SPILLED, Checks

DX = 0.03          # the tank's walls: ceil(2 · 1.2) = 3 layers, 9 cm thick


@pytest.mark.parametrize("point, code", [
    ((3.2, 1.0), 0),                  # in the tank
    ((3.2, 1.9), 0),                  # above the tank, inside its walls' faces: open top
    ((3.24, 1.79), 0),                # under the right wall's top corner, 2 cm in
    ((3.25, 1.0), 4),                 # inside the right wall
    ((3.25, 1.81), 0),                # on the right wall's top, its wetted face
    ((3.305, 1.81), 0),               # on the right wall's top, its last ghost's half
    ((3.315, 1.81), SPILLED),         # past the right wall's top, over its outer face
    ((-0.095, 1.85), SPILLED),        # past the left wall's top
    ((3.33, 0.5), SPILLED),           # fallen outside the right wall
    ((1.0, -0.095), SPILLED),         # under the floor
    ((1.0, -0.05), 4),                # inside the floor
])
def test_a_point_is_in_the_tank_in_a_wall_or_spilled(taichi_cpu, point, code):
    ti = taichi_cpu
    cfg = load_config("configs/dam_break.toml", [f"numerics.dx={DX}", "domain.min=[-1, -1]",
                                                 "domain.max=[5, 5]"])
    checks = Checks.for_scene(build_scene(cfg), ti.f32)
    out = ti.field(ti.i32, shape=())

    @ti.kernel
    def check(x: ti.f32, y: ti.f32):
        out[None] = checks.failure_code(ti.Vector([x, y]), ti.Vector([0.0, 0.0]), 1000.0,
                                        10.0, True)

    check(*point)
    assert out[None] == code


def test_a_lidded_tank_has_no_spill(taichi_cpu):
    ti = taichi_cpu
    cfg = load_config("configs/dam_break.toml", [f"numerics.dx={DX}", "domain.min=[-1, -1]",
                                                 "domain.max=[5, 5]", "tank.lid=true"])
    checks = Checks.for_scene(build_scene(cfg), ti.f32)
    assert not checks.has_open_tank
