"""numerics.initial_jitter: a perturbed start for the stress suite (benchmarks/stability.py).
Every body particle moves within ±J·Δx of its lattice point, the same seed gives the same
start, and the hydrostatic and geostatic states are those of the moved positions."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from taichi_sph.config import load_config
from taichi_sph.scene import build_scene

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def _scene(config: str, *overrides: str):
    return build_scene(load_config(CONFIGS / config, ["numerics.dx=0.05", *overrides]))


def test_jitter_moves_each_particle_within_its_bound_and_repeats_with_its_seed():
    still = _scene("dam_break.toml")
    moved = _scene("dam_break.toml", "numerics.initial_jitter=0.3")
    again = _scene("dam_break.toml", "numerics.initial_jitter=0.3")
    other = _scene("dam_break.toml", "numerics.initial_jitter=0.3", "numerics.jitter_seed=7")
    shift = (moved.water.x - still.water.x) / 0.05
    assert np.abs(shift).max() <= 0.3
    assert np.abs(shift).max() > 0.25                   # it uses its range
    assert abs(shift.mean()) < 0.05                     # no drift of the body as a whole
    np.testing.assert_array_equal(moved.water.x, again.water.x)
    assert not np.array_equal(moved.water.x, other.water.x)
    np.testing.assert_array_equal(moved.wall_x, still.wall_x)     # walls stay put


def test_a_jittered_start_is_hydrostatic_at_the_moved_positions():
    cfg = load_config(CONFIGS / "dam_break.toml", ["numerics.dx=0.05",
                                                  "numerics.initial_jitter=0.2"])
    scene = build_scene(cfg)
    c0 = scene.water_sound_speed.value
    pressure = (scene.water.rho - 1000.0) * c0 ** 2          # E8
    np.testing.assert_allclose(pressure, 1000.0 * 9.81 * (0.6 - scene.water.x[:, 1]),
                               rtol=1e-9, atol=1e-6)


def test_a_jittered_soil_starts_geostatic_at_the_moved_positions():
    scene = _scene("soil_collapse.toml", "numerics.dx=0.01", "numerics.initial_jitter=0.2")
    rho = scene.soil.rho[0]
    top = max(b.max[1] for b in scene.cfg.bodies if b.phase == "soil")
    np.testing.assert_allclose(scene.soil.sigma[:, 1, 1],
                               -rho * 9.81 * (top - scene.soil.x[:, 1]), rtol=1e-9, atol=1e-9)
