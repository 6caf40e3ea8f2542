"""The driver's runaway check (driver.runaway.Runaway): a blow-up that trips no particle check
still stops the run, as an InstabilityError naming the fastest particle."""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest

from taichi_sph.config import load_config
from taichi_sph.driver.runaway import Runaway, fastest_of
from taichi_sph.solver.simulation import InstabilityError

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
SIM = SimpleNamespace(steps=120, time=0.25)


def _states(speeds):
    """The fastest of water particles 0, 1, ... moving along x at ``speeds``, as the series'
    sums on the device give it (solver/series.py)."""
    k = max(range(len(speeds)), key=lambda i: (speeds[i], -i))
    return fastest_of({"water": {"count": len(speeds), "max_speed2": speeds[k] ** 2,
                                 "fastest_id": k, "fastest_x": 0.1 * k, "fastest_y": 0.0,
                                 "fastest_vx": speeds[k], "fastest_vy": 0.0}})


def test_energy_rising_past_its_bound_stops_the_run_at_the_fastest_particle():
    cfg = load_config(CONFIGS / "dam_break.toml", [])
    check = Runaway(cfg, SIM)
    check.check(100.0, _states([0.0, 0.0, 0.0]))                  # E0
    check.check(99.0, _states([1.0, 3.0, 2.0]))                   # falling: fine
    check.check(104.9, _states([1.0, 3.0, 2.0]))                  # within 5%: fine
    with pytest.raises(InstabilityError) as err:
        check.check(106.0, _states([1.0, 3.0, 2.0]))
    assert err.value.particle == 1 and err.value.step == 120
    assert tuple(err.value.position) == (0.1, 0.0) and tuple(err.value.velocity) == (3.0, 0.0)
    assert "energy rose 6.0% above its start" in str(err.value)


def test_the_energy_check_can_be_turned_off():
    cfg = load_config(CONFIGS / "dam_break.toml", ["run.max_energy_rise=0"])
    check = Runaway(cfg, SIM)
    check.check(100.0, _states([0.0]))
    check.check(1000.0, _states([1.0]))


def test_with_an_inflow_a_particle_far_faster_than_the_jet_stops_the_run():
    cfg = load_config(CONFIGS / "jet_vertical.toml", [])
    check = Runaway(cfg, SIM)
    limit = check.speed_limit                   # 2 (10 m/s + free fall over the domain)
    assert 20.0 < limit < 30.0
    check.check(1.0, _states([10.0]))
    check.check(50.0, _states([10.0, 0.5 * limit]))   # injected energy is not a blow-up
    with pytest.raises(InstabilityError, match="faster than twice the jet"):
        check.check(60.0, _states([10.0, 1.01 * limit]))
