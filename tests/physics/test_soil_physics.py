"""The soil phase at coarse resolution: a settled layer stays, the column collapses onto Bui
et al. 2008's surface and comes to rest, a cohesive column stands, and failures are named."""
import json
import math

import numpy as np
import pytest

from taichi_sph.config import load_config
from taichi_sph.driver import run_case
from taichi_sph.scene import build_scene
from taichi_sph.solver.plan import build_plan

pytestmark = pytest.mark.physics


def _run(tmp_path, config, overrides, name="run"):
    cfg = load_config(config, overrides)
    return run_case(cfg, tmp_path / name, progress=False).summary


@pytest.mark.parametrize("diffusion", ["feng2021", "none"])
def test_a_geostatic_layer_stays_at_rest_with_its_stress(tmp_path, diffusion):
    """H/Δx = 20 for 1 s: the largest speed stays below 0.5% of sqrt(gH) (H/Δx = 40 reaches
    0.07%), σ_yy matches -ρ g (depth) within 3% layer by layer away from the walls, and the
    lateral ratio σ_xx/σ_yy matches the elastic K0 = ν/(1-ν) within 5%."""
    s = _run(tmp_path, "configs/checks/geostatic_layer.toml",
             ["numerics.dx=0.01", f"numerics.stress_diffusion={diffusion}",
              "run.output_interval=0.5"])
    assert s["status"] == "completed"
    g = s["metrics"]["geostatic"]
    assert g["max_speed_over_sqrt_gH"] < 5e-3
    assert g["layer_sigma_yy_max_rel_error"] < 0.03
    assert g["k0"] == pytest.approx(0.35 / 0.65)
    assert g["lateral_ratio_xx_max_rel_error"] < 0.05
    assert g["lateral_ratio_zz_mean"] == pytest.approx(g["k0"], rel=0.05)
    assert g["layers_compared"] >= 15
    assert s["metrics"]["energy"]["n_soil_min"] == s["metrics"]["energy"]["n_soil_max"] == 1000


def test_the_walls_push_stress_free_soil_back(tmp_path):
    """A column of the paper's soil twice as tall as wide (0.1 m × 0.2 m, Δx = 5 mm) against
    the back wall: the grains at the top of what stays by the wall are left stress-free by
    the tension cut, and ghosts that only interpolate the soil's stress cannot push them.
    Without the repulsive wall force (numerics.soil_wall_repulsion = 0) one is behind the
    wall's face by t = 0.75 s (without the soil's density diffusion too it passes the first
    ghost layer at t = 0.64 s and the run stops); with it (the default) every grain stays in
    front of the face."""
    column = ["numerics.dx=0.005", "bodies.0.max=[0.1, 0.2]", "tank.max=[1.5, 0.35]",
              "domain.max=[1.52, 0.4]", "run.end_time=0.75", "run.output_interval=0.75"]

    def last_frame(name):
        return np.load(sorted((tmp_path / name / "frames").glob("frame_*.npz"))[-1])

    off = _run(tmp_path, "configs/soil_collapse.toml",
               [*column, "numerics.soil_wall_repulsion=0.0"], "off")
    assert off["status"] == "completed"
    assert last_frame("off")["x"][:, 0].min() < 0.0
    on = _run(tmp_path, "configs/soil_collapse.toml", column, "on")
    assert on["status"] == "completed"
    frame = last_frame("on")
    assert np.all(frame["x"][:, 0] > 0.0) and np.all(frame["x"][:, 1] > 0.0)
    assert on["metrics"]["energy"]["n_soil_min"] == on["metrics"]["energy"]["n_soil_max"] == 800


def test_the_soil_column_collapses_onto_buis_surface_and_comes_to_rest(tmp_path):
    """Δx = 5 mm (800 particles), the paper's material, 1 s: the kinetic energy falls below
    1% of its peak before 0.8 s (Bui: at rest by about 0.6 s), the final surface is within
    6 mm RMSE of Bui's (a bit over one spacing; 3.4 mm at Δx = 2.5 mm), 95% of the soil lies
    within 0.30–0.38 m of the wall (Bui's profile: 0.32 m; 0.35 m here and at finer
    spacings: the simulated mass runs out further), the failure line within 3 spacings of
    Bui's on average, the floor holds (the lowest particle stays above a quarter spacing);
    mass is exact and the energy never rises. The soil's density stays within 30% below
    ρ_0 and 1% above it in every frame (its density diffusion: without it 0.52–1.09 ρ_0)."""
    s = _run(tmp_path, "configs/soil_collapse.toml", ["numerics.dx=0.005"])
    assert s["status"] == "completed"
    m = s["metrics"]["soil_collapse"]
    assert m["rest_1pc_time_s"] is not None and m["rest_1pc_time_s"] < 0.8
    assert m["final_kinetic_over_peak"] < 1e-3
    assert m["surface_rmse_m"] < 0.006
    assert 0.30 < m["runout_x95_m"] < 0.38
    assert m["runout_x95_reference_m"] == pytest.approx(0.320, abs=1e-3)
    assert m["failure_line_mean_distance_m"] < 3 * 0.005
    assert s["metrics"]["energy"]["largest_rise_over_initial"] < 1e-4
    assert (tmp_path / "run" / "frames").is_dir()
    frame = np.load(sorted((tmp_path / "run" / "frames").glob("frame_*.npz"))[-1])
    assert str(frame["phase"]) == "soil"
    assert frame["sigma"].shape == (800, 2, 2)
    assert np.all(frame["plastic_strain"] >= 0)
    moved = np.linalg.norm(frame["displacement"], axis=1)
    np.testing.assert_array_equal(frame["erodible"], moved > 0.005)   # the paper's figure 9
    assert 0.2 < frame["erodible"].mean() < 0.9      # the slid mass, not the wedge
    assert np.all(frame["x"][:, 1] > 0.25 * 0.005) and np.all(frame["x"][:, 0] > 0)
    for path in sorted((tmp_path / "run" / "frames").glob("frame_*.npz")):
        rho = np.load(path)["rho"] / 2683.0
        assert rho.min() > 0.7 and rho.max() < 1.01, path.name


@pytest.mark.parametrize("diffusion, largest_move", [("feng2021", 0.5), ("none", 0.1)])
def test_a_cohesive_column_stands(tmp_path, diffusion, largest_move):
    """c = 2 kPa (critical height 0.43 m) holds the 0.1 m face, where the cohesionless
    column runs out past 0.4 m: after 0.5 s at Δx = 5 mm no particle has more than a trace of
    plastic strain (under 3%: 0.7% at the face here, 2% at Δx = 2.5 mm, where the
    cohesionless column's sliding mass reaches 1 and more) and the face is within a spacing
    of where it was. Without the stress diffusion nothing moves a tenth of a spacing (0.17 mm
    at 1 s). With it the face's foot creeps, slowing (1.1 mm at 0.5 s, 1.5 mm at 1 s): E24–E26
    pull σ towards the geostatic differences, which a standing face does not have; applied
    everywhere, one-sided on the face, it creeps 6.0 mm in 1 s at Δx = 2.5 mm
    (benchmarks/RESULTS_soil.md)."""
    s = _run(tmp_path, "configs/soil_collapse_cohesive.toml",
             ["numerics.dx=0.005", "run.end_time=0.5", "run.output_interval=0.25",
              f"numerics.stress_diffusion={diffusion}"])
    assert s["status"] == "completed"
    frame = np.load(sorted((tmp_path / "run" / "frames").glob("frame_*.npz"))[-1])
    moved = np.linalg.norm(frame["displacement"], axis=1)
    assert moved.max() < largest_move * 0.005
    assert frame["plastic_strain"].max() < 0.03
    assert frame["x"][:, 0].max() < 0.2 + 0.005


def test_a_broken_soil_particle_stops_the_step_naming_it(taichi_cpu):
    from taichi_sph.solver.simulation import InstabilityError, Simulation
    cfg = load_config("configs/soil_collapse.toml", ["numerics.dx=0.01"])
    scene = build_scene(cfg)
    sim = Simulation(scene, build_plan(cfg, scene.counts), real=taichi_cpu.f32)
    sim.step()
    soil = sim.soil.particles
    slot = int(np.nonzero(soil.id.to_numpy()[: soil.n] == 33)[0][0])
    soil.sigma_half[slot] = [[float("nan"), 0.0], [0.0, 0.0]]
    with pytest.raises(InstabilityError) as info:
        sim.step()
    err = info.value
    assert err.particle == 33 and err.phase == "soil" and "non-finite" in err.reason
    assert "soil particle 33" in str(err) and err.step == 2


def test_a_soil_scene_launches_only_soil_passes(tmp_path):
    cfg = load_config("configs/soil_collapse.toml",
                      ["numerics.dx=0.01", "run.end_time=0.01", "run.output_interval=0.01"])
    s = run_case(cfg, tmp_path / "run", progress=False, kernel_profiler=True).summary
    launched, steps = s["kernels_launched"], s["steps"]
    assert {"walls_from_soil", "soil_rates", "soil_leapfrog"} <= set(s["compiled_passes"])
    assert steps <= launched["_step"] <= steps + 2
    assert not any(k.startswith("water") or k == "walls_from_water" or "probe" in k
                   for k in s["compiled_passes"] + list(launched)), launched
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["counts"]["soil"] == 200 and summary["counts"]["water"] == 0
    assert math.isfinite(summary["particle_steps_per_s"])
