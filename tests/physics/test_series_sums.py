"""series.csv's sums on the device (solver/series.py) against the same sums on the host
(taichi_sph.diagnostics, numpy in float64) over the state a few steps in: the energies to
the last digits, the counts, the front and the fastest particle exactly."""
import numpy as np
import pytest
import taichi as ti

from taichi_sph import diagnostics
from taichi_sph.config import load_config
from taichi_sph.core.backend import init_taichi
from taichi_sph.driver import describe, phase_states
from taichi_sph.solver.simulation import Simulation

pytestmark = pytest.mark.physics


def _host_sums(cfg, plan, states) -> dict:
    out = {}
    for phase, st in states.items():
        if phase == "water":
            e = diagnostics.water_energy(st, cfg.numerics.gravity, cfg.materials.water.density,
                                         plan.sound_speed.value)
        else:
            e = diagnostics.soil_energy(st, cfg.numerics.gravity, plan.soil.shear_modulus,
                                        plan.soil.bulk_modulus)
        speed2 = np.sum(st["v"] ** 2, axis=1)
        k = int(np.argmax(speed2))
        out[phase] = dict(e, count=st["x"].shape[0], max_x=float(np.max(st["x"][:, 0])),
                          max_speed2=float(speed2[k]), fastest=k, x=st["x"][k], v=st["v"][k])
    return out


@pytest.mark.parametrize("config, dx", [
    ("configs/dam_break.toml", 0.05),             # water, ghost walls
    ("configs/soil_collapse.toml", 0.01),         # soil: its elastic energy
    ("configs/erodible_dam_break.toml", 0.04),    # both, coupled
    ("configs/jet_vertical.toml", 0.02)])         # an inflow: a dynamic set
def test_the_series_sums_on_the_device_are_the_hosts(config, dx):
    cfg = load_config(config, [f"numerics.dx={dx}"])
    _, scene, plan = describe(cfg)
    backend = init_taichi("cpu", "f32", 0)
    try:
        sim = Simulation(scene, plan, real=backend["real"])
        sim.advance(max_steps=60)
        phases = [p for p, on in (("water", plan.has_water), ("soil", plan.has_soil)) if on]
        host = _host_sums(cfg, plan, phase_states(sim, phases))
        device = sim.series.read()
    finally:
        ti.reset()
    assert set(device) == set(host)
    for phase, h in host.items():
        d = device[phase]
        for k in ("kinetic", "potential", "internal"):
            assert d[k] == pytest.approx(h[k], rel=1e-11, abs=1e-13), (phase, k)
        assert d["count"] == h["count"] > 0
        assert d["max_x"] == h["max_x"] and d["max_speed2"] == h["max_speed2"]
        assert int(d["fastest_id"]) == h["fastest"]    # the state is in id order, ids = rows (none removed)
        assert (d["fastest_x"], d["fastest_y"]) == tuple(h["x"])
        assert (d["fastest_vx"], d["fastest_vy"]) == tuple(h["v"])
