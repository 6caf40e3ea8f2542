"""A scene compiles and launches the passes of its plan and nothing else."""
import pytest

from taichi_sph.config import load_config
from taichi_sph.driver import run_case

pytestmark = pytest.mark.physics

SOLVER_KERNELS = {"_sort", "walls_from_water", "water_shear_stress", "water_rates",
                  "renormalise_wall_continuity", "water_leapfrog", "_sample_probes",
                  "advance_inflows"}


def _launched(tmp_path, overrides, config="configs/dam_break.toml", dx=0.05, end_time=0.02):
    cfg = load_config(config, [f"numerics.dx={dx}", f"run.end_time={end_time}",
                               "run.output_interval=0"] + overrides)
    result = run_case(cfg, tmp_path / "run", progress=False, kernel_profiler=True,
                      evaluate=False)
    return result.summary["kernels_launched"], result.summary["steps"]


def test_water_scene_launches_only_its_plan(tmp_path):
    launched, steps = _launched(tmp_path, [])
    solver = {k: n for k, n in launched.items() if k in SOLVER_KERNELS}
    assert set(solver) == {"_sort", "walls_from_water", "water_rates", "water_leapfrog",
                           "_sample_probes"}
    for name in ("water_rates", "water_leapfrog"):
        assert solver[name] == steps                       # once per step
    assert solver["walls_from_water"] == steps + 1         # and once for the t = 0 outputs
    assert solver["_sort"] == steps + 2                    # every step, + the initial sorts
    # nothing of the phases and terms the scene lacks: every other launch is Taichi's own
    # field access (snode readers/writers, numpy transfers)
    others = set(launched) - SOLVER_KERNELS
    assert all(k.startswith(("snode_", "ext_arr_", "fill_", "tensor_to_", "matrix_to_",
                             "vector_to_", "ndarray_", "field_"))
               or "numpy" in k or "ext_arr" in k for k in others), others
    assert not any(word in k for k in launched
                   for word in ("soil", "coupl", "seep", "inflow", "lift"))


def test_a_lifted_gate_adds_its_pass_and_sorts_the_walls_every_step(tmp_path):
    """The dam break held by a gate lifted at 2 m/s: lift_walls once a step, and the walls
    re-sorted with it (one sort more per step than the water's)."""
    launched, steps = _launched(tmp_path, [
        'walls=[{name="gate", min=[1.2, 0.0], max=[1.35, 0.8], lift_speed=2.0}]'])
    assert launched["lift_walls"] == steps
    assert launched["_sort"] == 2 * steps + 2


def test_only_a_scene_with_inflows_launches_their_pass(tmp_path):
    """The jets' buffers move in a pass of their own, advance_inflows, once a step; the dam
    break (above) never launches it, and Taichi compiles a kernel at its first launch, so a
    scene without inflows compiles none of it either. The outflow's removal is a branch of
    the leap-frogs compiled only with domain.outflow (ti.static)."""
    launched, steps = _launched(tmp_path, ["run.output_interval=0.01"],   # scour reads frames
                                config="configs/jet_vertical.toml", dx=0.01, end_time=0.01)
    assert launched["advance_inflows"] == steps
    assert launched["water_leapfrog"] == steps


WATER_KERNELS = {"walls_from_water", "water_shear_stress", "water_rates",
                 "renormalise_wall_continuity", "water_leapfrog", "advance_inflows"}
SOIL_KERNELS = {"walls_from_soil", "soil_rates", "soil_leapfrog"}


def test_a_soil_scene_launches_no_water_kernel(tmp_path):
    """The soil collapse: its soil passes once a step, and nothing of the water, the
    coupling, the inflows or a gate (the soil's walls are sampled, never the water's)."""
    launched, steps = _launched(tmp_path, ["run.output_interval=0.004"],
                                config="configs/soil_collapse.toml", dx=0.01, end_time=0.004)
    assert launched["soil_rates"] == launched["soil_leapfrog"] == steps
    assert not set(launched) & WATER_KERNELS
    assert not any(word in k for k in launched
                   for word in ("water", "coupl", "seep", "inflow", "lift"))


def test_a_coupled_scene_launches_both_phases_and_no_inflow(tmp_path):
    """The erodible dam break with its gate removed: both phases' passes once a step (the
    coupling lives inside their fused loops), no inflow or gate pass."""
    launched, steps = _launched(tmp_path, ["run.output_interval=0.004",
                                           "validation.interfaces.times=[0.004]"],
                                config="configs/erodible_dam_break.toml", dx=0.04,
                                end_time=0.004)
    for name in ("water_rates", "water_leapfrog", "soil_rates", "soil_leapfrog"):
        assert launched[name] == steps
    assert not any(word in k for k in launched for word in ("inflow", "lift"))


@pytest.mark.parametrize("override, kernel", [
    ("numerics.laminar_viscosity=newtonian_stress", "water_shear_stress"),
    ("numerics.wall_continuity=renormalised", "renormalise_wall_continuity")])
def test_a_term_switched_on_adds_its_pass(tmp_path, override, kernel):
    launched, steps = _launched(tmp_path, [override])
    assert launched[kernel] == steps


def test_particle_shifting_is_compiled_only_when_asked_for(tmp_path):
    """Shifting lives inside water_rates and water_leapfrog (no pass of its own), so what
    shows that a scene without it runs none of it is the plan and the fields: the shift
    field is allocated, and the plan names the term, only with it on."""
    from taichi_sph.driver import describe
    from taichi_sph.core.backend import init_taichi
    from taichi_sph.solver.simulation import Simulation
    import taichi as ti
    for shifting, expected in (("none", False), ("sun2017", True)):
        cfg = load_config("configs/dam_break.toml",
                          ["numerics.dx=0.05", f"numerics.particle_shifting={shifting}"])
        _, scene, plan = describe(cfg)
        assert any("Sun et al. 2017" in p.does for p in plan.passes) == expected
        backend = init_taichi("cpu", "f32", 0)
        sim = Simulation(scene, plan, real=backend["real"])
        assert hasattr(sim.water, "shift") == expected
        sim.step()
        ti.reset()
