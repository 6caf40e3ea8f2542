"""The paper's jets (4.1, 4.2) at Δx = 1 cm: the count adds up, the vertical jet's pit is
symmetric, the oblique jet's deeper and wider on the side it flows to."""
import numpy as np
import pytest

from taichi_sph.config import load_config
from taichi_sph.driver import run_case
from taichi_sph.validation.cases import read_csv

pytestmark = pytest.mark.physics


@pytest.fixture(scope="module")
def vertical(tmp_path_factory):
    """The vertical jet's run, shared by the tests that read it."""
    return _run("configs/jet_vertical.toml", tmp_path_factory.mktemp("jet_vertical"))


def _run(config, tmp_path):
    cfg = load_config(config, ["numerics.dx=0.01", "run.end_time=0.3",
                               "run.output_interval=0.05"])
    summary = run_case(cfg, tmp_path / "run", progress=False).summary
    assert summary["status"] == "completed"
    s = read_csv(tmp_path / "run" / "series.csv")
    buffer = s["n_water"][0]
    assert np.array_equal(s["n_water"], buffer + s["injected"] - s["removed_water"])
    assert np.array_equal(s["n_soil"], 1000 - s["removed_soil"])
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


def test_the_vertical_jet_sends_an_elastic_stress_wave_to_the_bottom(vertical):
    """The soil-stress probes under the axis (50, 100, 150 and 195 mm deep) see the wave
    arrive in depth order, each near the elastic P wave's arrival from when the jet's
    front comes within 2h of the bed, t_contact + r / c_p (c_p = 20.0 m/s), and the
    arrivals' slope gives a speed near c_p: 12% above it at this spacing, where the front
    is smeared over 2h = 2.4 cm of its 19.5 cm path, 4% above at the paper's 5 mm
    (benchmarks/RESULTS_jets.md)."""
    wave = vertical[0]["stress_wave"]
    arrivals = [p["arrival_s"] for p in wave["probes"].values()]
    assert all(a is not None for a in arrivals) and arrivals == sorted(arrivals)
    for p in wave["probes"].values():
        assert abs(p["arrival_s"] - p["p_wave_arrival_s"]) < 1e-3          # within 1 ms
    assert wave["p_wave_speed_m_s"] < wave["implied_speed_m_s"] < 1.15 * wave["p_wave_speed_m_s"]
    assert wave["at_bottom_s"] == arrivals[-1] < 0.015


def test_the_oblique_jet_digs_deeper_and_wider_where_it_flows(tmp_path):
    m = _run("configs/jet_oblique.toml", tmp_path)[0]["final"]
    assert m["right_depth_m"] > 1.1 * m["left_depth_m"] > 0.03
    assert m["right_width_m"] > 1.5 * m["left_width_m"]
