"""The paper's jets (4.1, 4.2): at Δx = 1 cm the count adds up, the vertical jet's pit is
symmetric and the oblique jet's deeper and wider on the side it flows to; in the vertical
jet's first 40 ms at the paper's 5 mm its column keeps its speed and width, and its stress
wave runs through the bed at the elastic P wave's speed."""
import numpy as np
import pytest

from taichi_sph.config import load_config
from taichi_sph.driver import run_case
from taichi_sph.validation.cases import read_csv

# one worker for the module: its fixtures run once (pytest-xdist, --dist loadgroup)
pytestmark = [pytest.mark.physics, pytest.mark.xdist_group("jets")]


@pytest.fixture(scope="module")
def vertical(tmp_path_factory):
    """The vertical jet's run, shared by the tests that read it."""
    return _run("configs/jet_vertical.toml", tmp_path_factory.mktemp("jet_vertical"))


@pytest.fixture(scope="module")
def vertical_at_5mm(tmp_path_factory):
    """The vertical jet's first 40 ms at the paper's Δx = 5 mm (frames every 5 ms): the
    column and the stress wave, which a jet two particles wide does not resolve."""
    return _run("configs/jet_vertical.toml", tmp_path_factory.mktemp("jet_vertical_5mm"),
                ["numerics.dx=0.005", "run.end_time=0.04", "run.output_interval=0.005"])


def _run(config, tmp_path, overrides=("numerics.dx=0.01", "run.end_time=0.3",
                                      "run.output_interval=0.05")):
    cfg = load_config(config, list(overrides))
    summary = run_case(cfg, tmp_path / "run", progress=False).summary
    assert summary["status"] == "completed"
    s = read_csv(tmp_path / "run" / "series.csv")
    buffer = s["n_water"][0]
    assert np.array_equal(s["n_water"], buffer + s["injected"] - s["removed_water"])
    assert np.array_equal(s["n_soil"], s["n_soil"][0] - s["removed_soil"])
    return summary["metrics"]["scour"], read_csv(tmp_path / "run" / "scour.csv")


def test_the_vertical_jet_digs_a_symmetric_pit(vertical):
    """Its deepest point and the pit's edges move about as the jet strikes (±15% and two
    bins between frames at this spacing, the jet two particles wide), so the two sides are
    compared as means over the frames from 0.1 s on: depths within 10%, half-widths within
    one spacing."""
    scour, pit = vertical
    assert scour["final"]["max_depth_m"] > 0.05                       # 5 spacings
    late = pit["time_s"] >= 0.1
    assert np.mean(pit["left_depth_m"][late]) == pytest.approx(
        np.mean(pit["right_depth_m"][late]), rel=0.1)
    assert abs(np.mean(pit["left_width_m"][late] - pit["right_width_m"][late])) <= 0.01


def test_the_jets_column_keeps_its_speed_and_width_until_it_strikes(vertical_at_5mm):
    """Half-way from the exit to the bed (5 cm), over the frames after the jet has reached
    the bed, the column moves as free fall from the exit says (10.05 m/s, within 3%;
    measured 1.5% slower) and is as wide as its flux says, W U / V (within a spacing)."""
    column = vertical_at_5mm[0]["jet_column"]
    assert column["frames"] >= 5
    assert column["speed_m_s"] == pytest.approx(column["expected_speed_m_s"], rel=0.03)
    assert column["width_m"] == pytest.approx(column["expected_width_m"], abs=0.005)


def test_the_vertical_jet_sends_an_elastic_stress_wave_to_the_bottom(vertical_at_5mm):
    """The soil-stress probes under the axis (50, 100, 150 and 195 mm deep) see the wave
    arrive in depth order, each within 1 ms of the elastic P wave's arrival from when the
    jet's front comes within 2h of the bed, t_contact + r / c_p (c_p = 20.0 m/s; the
    front, smeared over 2h, crosses the 10% threshold a little ahead of it), and the
    arrivals' slope gives a speed near c_p (measured 4.8% above it; 12% at Δx = 1 cm, where
    the front is smeared over 2.4 cm of its 19.5 cm path)."""
    wave = vertical_at_5mm[0]["stress_wave"]
    arrivals = [p["arrival_s"] for p in wave["probes"].values()]
    assert all(a is not None for a in arrivals) and arrivals == sorted(arrivals)
    for p in wave["probes"].values():
        assert abs(p["arrival_s"] - p["p_wave_arrival_s"]) < 1e-3
    assert wave["p_wave_speed_m_s"] < wave["implied_speed_m_s"] < 1.1 * wave["p_wave_speed_m_s"]
    assert wave["at_bottom_s"] == arrivals[-1] < 0.02


def test_the_oblique_jet_digs_further_where_it_flows(tmp_path, vertical):
    """From 0.1 s on, the oblique jet's pit reaches further from the axis on the side the
    jet flows to: its half-width asymmetry (R - L)/(R + L) averages above 0.1 (measured 0.22
    here, 0.41-0.57 from 0.2 s at Δx = 5 mm), where the vertical jet's stays within 0.1 of 0. Its
    depths to either side differ little at this spacing, the jet two particles wide; at the
    paper's 2.5 mm the flow side is the deeper too (depth asymmetry +0.32 at 0.5 s,
    benchmarks/RESULTS_jets.md)."""
    _, pit = _run("configs/jet_oblique.toml", tmp_path)
    late = pit["time_s"] >= 0.1
    assert np.mean(pit["width_asymmetry"][late]) > 0.1
    assert pit["max_depth_m"][late].min() > 0.03
    vertical_pit = vertical[1]
    assert abs(np.mean(vertical_pit["width_asymmetry"][vertical_pit["time_s"] >= 0.1])) < 0.1
