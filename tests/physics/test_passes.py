"""A scene compiles the passes of its plan and nothing else, in one kernel launched once a
step (solver/simulation.py), with a handful of launches a step in all."""
import pytest

from taichi_sph.config import load_config
from taichi_sph.driver import describe, run_case

pytestmark = pytest.mark.physics

# Taichi's own launches: field access (snode readers/writers) and numpy transfers
TAICHI_OWN = ("snode_", "ext_arr_", "fill_", "tensor_to_", "matrix_to_", "vector_to_",
              "ndarray_", "field_")
# the solver's kernels that are not the step: the fixed sets' sorts at reset (and the cells
# near the fixed walls), the uploads and reads of arrays (core/transfer.py), the probes, the
# series' sums (solver/series.py) and the status' read-back
SETUP = {"_sort_kernel", "mark_cells_near", "move", "sample", "_sample", "_copy"}


def _run(tmp_path, overrides, config="configs/dam_break.toml", dx=0.05, end_time=0.02):
    cfg = load_config(config, [f"numerics.dx={dx}", f"run.end_time={end_time}",
                               "run.output_interval=0"] + overrides)
    result = run_case(cfg, tmp_path / "run", progress=False, kernel_profiler=True,
                      evaluate=False)
    _, _, plan = describe(cfg)
    return result.summary, plan


def _plan_passes(plan) -> set:
    """The plan's passes that live in the step kernel (the probes have a launch of their
    own; a rigid skeleton is sorted once, before the first step)."""
    return set(plan.pass_names) - {"probes", "soil_sort_once"}


def _solver_launches(summary) -> dict:
    return {k: n for k, n in summary["kernels_launched"].items() if not k.startswith(TAICHI_OWN)}


def test_a_water_scene_compiles_its_plan_into_one_kernel_launched_once_a_step(tmp_path):
    summary, plan = _run(tmp_path, [])
    assert set(summary["compiled_passes"]) == _plan_passes(plan) == {
        "walls_from_water", "water_rates", "water_leapfrog", "water_sort"}
    launched, steps = _solver_launches(summary), summary["steps"]
    assert set(launched) <= {"_step"} | SETUP, launched
    # the reset's two (its sorts, its ghosts), and a batch may end past a stop: empty
    assert steps + 2 <= launched["_step"] <= steps + 4
    assert launched["sample"] == steps + 1            # probes at every step, and at t = 0
    assert not any(word in name for name in summary["compiled_passes"]
                   for word in ("soil", "coupl", "seep", "inflow", "lift"))


@pytest.mark.parametrize("config, dx, limit", [("configs/dam_break.toml", 0.05, 3),
                                               ("configs/erodible_dam_break.toml", 0.02, 5)])
def test_a_step_costs_a_few_launches_in_all(tmp_path, config, dx, limit):
    """Every launch of a run (Taichi's field reads and transfers for the outputs included,
    and the set-up's) over its steps: at most 3 a step for a water scene, 5 for a coupled
    one (issue 25). The step itself is one; the probes' sampling another."""
    end = 0.2 if "erodible" not in config else 0.1
    over = (["run.output_interval=0.1", "validation.interfaces.times=[0.1]"]
            if "erodible" in config else [])
    summary, _ = _run(tmp_path, over, config=config, dx=dx, end_time=end)
    total = sum(summary["kernels_launched"].values())
    assert summary["status"] == "completed"
    assert total / summary["steps"] <= limit, summary["kernels_launched"]


def test_a_lifted_gate_adds_its_pass_and_sorts_the_walls_in_the_step(tmp_path):
    """The dam break held by a gate lifted at 2 m/s: lift_walls is in the step kernel (the
    walls re-sorted with it), and nothing else is launched for it."""
    summary, plan = _run(tmp_path, [
        'walls=[{name="gate", min=[1.2, 0.0], max=[1.35, 0.8], lift_speed_m_s=2.0}]'])
    assert "lift_walls" in summary["compiled_passes"]
    assert set(summary["compiled_passes"]) == _plan_passes(plan)
    assert set(_solver_launches(summary)) <= {"_step"} | SETUP


def test_only_a_scene_with_inflows_compiles_their_pass(tmp_path):
    """The jets' buffers move in a pass of their own, advance_inflows; the dam break
    (above) never compiles it. The outflow's removal is a branch of the leap-frogs compiled
    only with domain.outflow (ti.static)."""
    summary, plan = _run(tmp_path, ["run.output_interval=0.01"],   # scour reads frames
                         config="configs/jet_vertical.toml", dx=0.01, end_time=0.01)
    assert "advance_inflows" in summary["compiled_passes"]
    assert set(summary["compiled_passes"]) == _plan_passes(plan)


def test_a_soil_scene_compiles_no_water_pass(tmp_path):
    """The soil collapse: its soil passes, and nothing of the water, the coupling, the
    inflows or a gate (the soil's walls are sampled, never the water's)."""
    summary, plan = _run(tmp_path, ["run.output_interval=0.004"],
                         config="configs/soil_collapse.toml", dx=0.01, end_time=0.004)
    assert set(summary["compiled_passes"]) == _plan_passes(plan) == {
        "walls_from_soil", "soil_rates", "soil_leapfrog", "soil_sort"}
    assert set(_solver_launches(summary)) <= {"_step"} | SETUP


def test_a_coupled_scene_compiles_both_phases_and_no_inflow(tmp_path):
    """The erodible dam break with its gate removed: both phases' passes (the coupling lives
    inside their fused loops), no inflow or gate pass."""
    summary, plan = _run(tmp_path, ["run.output_interval=0.004",
                                    "validation.interfaces.times=[0.004]"],
                         config="configs/erodible_dam_break.toml", dx=0.04, end_time=0.004)
    assert {"water_rates", "water_leapfrog", "soil_rates", "soil_leapfrog"} <= set(
        summary["compiled_passes"])
    assert set(summary["compiled_passes"]) == _plan_passes(plan)
    assert not any(word in k for k in summary["compiled_passes"] for word in ("inflow", "lift"))


@pytest.mark.parametrize("override, kernel", [
    ("numerics.laminar_viscosity=newtonian_stress", "water_shear_stress"),
    ("numerics.wall_continuity=renormalised", "renormalise_wall_continuity")])
def test_a_term_switched_on_adds_its_pass(tmp_path, override, kernel):
    summary, plan = _run(tmp_path, [override])
    assert kernel in summary["compiled_passes"]
    assert set(summary["compiled_passes"]) == _plan_passes(plan)


def test_particle_shifting_is_compiled_only_when_asked_for(tmp_path):
    """Shifting lives inside water_rates and water_leapfrog (no pass of its own), so what
    shows that a scene without it runs none of it is the plan and the fields: the shift
    field is allocated, and the plan names the term, only with it on."""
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
        assert hasattr(sim.water.particles, "shift") == expected
        sim.step()
        ti.reset()
