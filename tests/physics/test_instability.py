"""Each stability check stops the run naming the step, the time, the particle and why."""
import numpy as np
import pytest

from taichi_sph.config import load_config
from taichi_sph.scene import build_scene
from taichi_sph.solver.plan import build_plan

pytestmark = pytest.mark.physics


def _simulation(ti):
    from taichi_sph.solver.simulation import Simulation
    cfg = load_config("configs/dam_break.toml", ["numerics.dx=0.05"])
    scene = build_scene(cfg)
    return Simulation(scene, build_plan(cfg, scene.counts), real=ti.f32)


def _poke(sim, particle, field, value):
    """Set one particle's value, wherever the cell sort has put it."""
    water = sim.water.particles
    slot = int(np.nonzero(water.id.to_numpy()[: water.n] == particle)[0][0])
    getattr(water, field)[slot] = value


@pytest.mark.parametrize("field, value, reason", [
    ("v_half", [float("nan"), 0.0], "non-finite"),
    ("v_half", [500.0, 0.0], "faster than the sound speed"),
    ("x", [1.0, -0.08], "through a wall"),
    ("x", [1.0, 3.499], "outside the domain"),
])
def test_a_broken_particle_stops_the_step(taichi_cpu, field, value, reason):
    from taichi_sph.solver.simulation import InstabilityError
    sim = _simulation(taichi_cpu)
    sim.step()
    _poke(sim, 77, field, value)
    if field == "x" and value[1] > 3:          # launched upwards below c_f0, it leaves soon
        _poke(sim, 77, "v_half", [0.0, 20.0])
    with pytest.raises(InstabilityError) as info:
        for _ in range(3):
            sim.step()
    err = info.value
    assert err.particle == 77 and reason in err.reason
    assert err.step == 2 and err.time > 0
    assert f"step {err.step}" in str(err) and "particle 77" in str(err)
