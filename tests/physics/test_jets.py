"""The paper's jets (4.1, 4.2) at Δx = 1 cm: the count adds up, the vertical jet's pit is
symmetric, the oblique jet's deeper and wider on the side it flows to."""
import numpy as np
import pytest

from taichi_sph.config import load_config
from taichi_sph.driver import run_case
from taichi_sph.validation.cases import read_csv

pytestmark = pytest.mark.physics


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


def test_the_vertical_jet_digs_a_symmetric_pit(tmp_path):
    """Its deepest point and the pit's edges move about as the jet strikes (±15% and two
    bins between frames at this spacing, the jet two particles wide), so the two sides are
    compared as means over the frames from 0.1 s on: depths within 10%, half-widths within
    one spacing."""
    scour, pit = _run("configs/jet_vertical.toml", tmp_path)
    assert scour["final"]["max_depth_m"] > 0.05                       # 5 spacings
    late = pit["time_s"] >= 0.1
    assert np.mean(pit["left_depth_m"][late]) == pytest.approx(
        np.mean(pit["right_depth_m"][late]), rel=0.1)
    assert abs(np.mean(pit["left_width_m"][late] - pit["right_width_m"][late])) <= 0.01


def test_the_oblique_jet_digs_deeper_and_wider_where_it_flows(tmp_path):
    m = _run("configs/jet_oblique.toml", tmp_path)[0]["final"]
    assert m["right_depth_m"] > 1.1 * m["left_depth_m"] > 0.03
    assert m["right_width_m"] > 1.5 * m["left_width_m"]
