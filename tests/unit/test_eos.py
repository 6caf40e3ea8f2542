"""The linear EOS (E8), its internal energy, and the hydrostatic start built from it."""
import numpy as np
import pytest

from taichi_sph.config import load_config
from taichi_sph.diagnostics import internal_energy_per_mass
from taichi_sph.scene import build_scene


def test_linear_eos_values(taichi_cpu_f64):
    ti = taichi_cpu_f64
    from taichi_sph.physics.fluid import linear_eos_pressure
    rho = ti.field(ti.f64, shape=3)
    p = ti.field(ti.f64, shape=3)
    rho.from_numpy(np.array([1000.0, 1001.0, 995.0]))

    @ti.kernel
    def run():
        for i in rho:
            p[i] = linear_eos_pressure(rho[i], 1000.0, 30.0)

    run()
    np.testing.assert_allclose(p.to_numpy(), [0.0, 900.0, -4500.0])


def test_internal_energy_is_the_integral_of_p_over_rho_squared():
    rho0, c0 = 1000.0, 25.0
    rho = np.linspace(980.0, 1020.0, 401)
    e = internal_energy_per_mass(rho, rho0, c0)
    assert e.min() >= 0.0 and e[np.argmin(np.abs(rho - rho0))] == pytest.approx(0.0, abs=1e-12)
    eps = 1e-4
    de = (internal_energy_per_mass(rho + eps, rho0, c0)
          - internal_energy_per_mass(rho - eps, rho0, c0)) / (2 * eps)
    np.testing.assert_allclose(de, c0 ** 2 * (rho - rho0) / rho ** 2, rtol=1e-6, atol=1e-9)


def test_hydrostatic_start_is_consistent_with_the_eos():
    cfg = load_config("configs/dam_break.toml")
    scene = build_scene(cfg)
    w, c0, rho0 = scene.water, scene.water_sound_speed.value, cfg.materials.water.density
    p = c0 ** 2 * (w.rho - rho0)
    np.testing.assert_allclose(p, rho0 * 9.81 * (0.6 - w.x[:, 1]), rtol=1e-12)
    # each particle's volume is its lattice cell: V = m / ρ = Δx²
    np.testing.assert_allclose(w.mass / w.rho, 0.015 ** 2, rtol=1e-12)
    assert w.count == 3200
    assert c0 == pytest.approx(10 * np.sqrt(2 * 9.81 * 0.6))        # E9 with u_max = sqrt(2gH)


def test_e9_takes_the_fastest_initial_body_as_u_max():
    """A slab launched at 4 m/s, faster than its free-fall speed sqrt(2 g 0.06) = 1.08 m/s,
    sets u_max for E9 itself."""
    from taichi_sph.scene.derived import water_sound_speed
    c = water_sound_speed(load_config("configs/checks/sliding_slab.toml"))
    assert c.u_max == pytest.approx(4.0)
    assert c.e9_minimum == pytest.approx(40.0)
    assert c.value == pytest.approx(34.3) and not c.derived


def test_the_devices_compressional_energy_is_the_hosts(taichi_cpu_f64):
    """physics.fluid.compressional_energy_per_mass (the series' sums on the device, with no
    logarithm) against c_f0² [ln(ρ/ρ_0) + ρ_0/ρ - 1] in numpy from ρ_0/2 to 2ρ_0, with f64
    and with f32 densities (an f32 run's): within the rounding of numpy's form, whose terms
    cancel (4 ulps of its largest), and exactly 0 at ρ_0."""
    ti = taichi_cpu_f64
    from taichi_sph.physics.fluid import compressional_energy_per_mass
    rho0, c0 = 1000.0, 25.0
    rho = np.concatenate([np.linspace(500.0, 2000.0, 301), [rho0, 999.9, 1000.1]])
    f64, f32 = ti.field(ti.f64, shape=rho.size), ti.field(ti.f32, shape=rho.size)
    e64, e32 = ti.field(ti.f64, shape=rho.size), ti.field(ti.f64, shape=rho.size)
    f64.from_numpy(rho)
    f32.from_numpy(rho.astype(np.float32))

    @ti.kernel
    def run():
        for i in f64:
            e64[i] = compressional_energy_per_mass(f64[i], rho0, c0)
            e32[i] = compressional_energy_per_mass(f32[i], rho0, c0)

    run()
    for device, r in ((e64, rho), (e32, rho.astype(np.float32).astype(np.float64))):
        rounding = 4 * np.finfo(float).eps * c0 ** 2 * (1 + np.abs(np.log(r / rho0)) + rho0 / r)
        assert np.all(np.abs(device.to_numpy() - internal_energy_per_mass(r, rho0, c0))
                      <= rounding)
    assert e64[301] == 0.0 and e64.to_numpy().min() == 0.0
