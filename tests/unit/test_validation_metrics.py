"""Validation metrics, reference loaders and plots: known answers on synthetic series, and the
metric definitions checked against the published Buchner 2002 P1 digitisations."""

import math

import numpy as np
import pytest

from taichi_sph.validation import metrics, plots
from taichi_sph.validation.reference import (
    REFERENCE_DIR,
    load_points,
    load_series,
    reference_path,
)

P1_DIGITISATIONS = [
    "dam_break_pressure/pysph_buchner2002_P1.csv",
    "dam_break_pressure/jaxsph_buchner2002_P1.csv",
    "dam_break_pressure/trixiparticles_buchner2002_P1.csv",
]

# (file, x column, y column): every numeric series that later checks compare against.
SERIES_FILES = [
    ("dam_break_front/MM1952_n2_2_a2.25in_front_table_ocellaris.csv", None, None),
    ("dam_break_front/MM1952_n2_2_a2.25in_height_table_ocellaris.csv", None, None),
    ("dam_break_front/pysph_martin_moyce_n2_2_a2.25in.csv", None, None),
    *[(name, None, None) for name in P1_DIGITISATIONS],
    ("dam_break_pressure/trixiparticles_buchner2002_P2.csv", "time", "P2"),
    *[
        ("dam_break_pressure/trixiparticles_marrone2011_deltaSPH_P1_sim.csv", "time", column)
        for column in ("exp", "h40", "h80", "h320")
    ],
    *[
        ("dam_break_pressure/trixiparticles_marrone2011_deltaSPH_P2_sim.csv", "time", column)
        for column in ("exp", "h40", "h80", "h320")
    ],
    ("analytic/terzaghi_1d_degree_of_consolidation.csv", "Tv", "U_avg"),
    ("analytic/terzaghi_1d_isochrones_u_over_u0.csv", "Z=z/Hdr", "Tv=1.0"),
]


def synthetic_pressure(shift: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Piecewise-linear P(T) sampled every 0.001, with a pre-impact spike before T = 2.

    Rise from 0 at T = 2.4 to the peak 0.7 at 2.75 (so P = 0.1 at T = 2.45), fall to 0.5 at 3.5,
    linear ramp to 0.6 at 4.5 (plateau mean 0.55, std 0.1/sqrt(12)), back to 0 at 7. ``shift``
    moves everything after T = 2 later in time.
    """
    knots_t = np.array([0.0, 0.95, 1.0, 1.05, 2.4, 2.75, 3.5, 4.5, 7.0])
    knots_t[4:] += shift
    knots_p = np.array([0.0, 0.0, 0.3, 0.0, 0.0, 0.7, 0.5, 0.6, 0.0])
    t = np.round(np.arange(0, 8001) * 0.001, 12)
    return t, np.interp(t, knots_t, knots_p)


def test_pressure_metrics_of_synthetic_series() -> None:
    t, p = synthetic_pressure()
    m = metrics.pressure_metrics(t, p)
    assert m["impact_time"] == pytest.approx(2.45, abs=1e-9)  # spike at T = 1 is ignored
    assert m["first_peak"] == pytest.approx(0.7, abs=1e-9)
    assert m["first_peak_time"] == pytest.approx(2.75, abs=1e-9)
    assert m["plateau_mean"] == pytest.approx(0.55, abs=1e-9)
    assert m["plateau_std"] == pytest.approx(0.1 / math.sqrt(12.0), rel=1e-5)


def test_pressure_metrics_unsorted_input_matches_sorted() -> None:
    t, p = synthetic_pressure()
    order = np.random.default_rng(1).permutation(t.size)
    assert metrics.pressure_metrics(t[order], p[order]) == metrics.pressure_metrics(t, p)


def test_plateau_mean_is_time_weighted() -> None:
    # Arithmetic mean of the samples would be 2/3; trapezoids weight the long interval: 0.55.
    m = metrics.pressure_metrics([3.5, 3.6, 4.5], [1.0, 1.0, 0.0])
    assert m["plateau_mean"] == pytest.approx(0.55)


def test_impact_time_nan_when_threshold_never_reached() -> None:
    t = np.linspace(0.0, 7.0, 701)
    m = metrics.pressure_metrics(t, np.full_like(t, 0.05))
    assert math.isnan(m["impact_time"])
    assert m["first_peak"] == pytest.approx(0.05)


def test_compare_pressure_with_itself_gives_zero_errors() -> None:
    t, p = synthetic_pressure()
    c = metrics.compare_pressure(t, p, t, p)
    assert c["impact_time_error"] == 0.0
    assert c["first_peak_error"] == 0.0
    assert c["plateau_error"] == 0.0
    assert c["rmse_window"] == 0.0
    assert c["rmse_n_points"] == 4501  # samples with 2.0 <= T <= 6.5


def test_compare_pressure_time_shift_and_offset() -> None:
    t_ref, p_ref = synthetic_pressure()
    t_sim, p_sim = synthetic_pressure(shift=0.08)
    c = metrics.compare_pressure(t_sim, p_sim, t_ref, p_ref)
    assert c["impact_time_error"] == pytest.approx(0.08, abs=1e-9)
    peak_delay = c["sim"]["first_peak_time"] - c["ref"]["first_peak_time"]
    assert peak_delay == pytest.approx(0.08, abs=1e-9)
    assert c["first_peak_error"] == pytest.approx(0.0, abs=1e-9)

    offset = metrics.compare_pressure(t_ref, p_ref + 0.05, t_ref, p_ref)
    assert offset["rmse_window"] == pytest.approx(0.05)
    assert offset["first_peak_error"] == pytest.approx(0.05 / 0.7)
    assert offset["plateau_error"] == pytest.approx(0.05 / 0.55)


def test_impact_time_is_read_from_the_unfiltered_record() -> None:
    # A jump to P = 5 at T = 2.5: a centred mean over 0.1 crosses P = 0.1 at 2.452, before the
    # water arrives; given the raw record the impact is read where the pressure rises.
    t = np.linspace(2.0, 5.0, 30001)
    p_raw = np.where(t >= 2.5, 5.0, 0.0)
    p_filtered = metrics.running_mean(t, p_raw, 0.1)
    ref = metrics.compare_pressure(t, p_raw, t, p_raw)
    assert ref["impact_time_error"] == pytest.approx(0.0, abs=1e-9)
    smoothed = metrics.compare_pressure(t, p_filtered, t, p_raw)
    assert smoothed["impact_time_error"] == pytest.approx(-0.048, abs=2e-4)
    c = metrics.compare_pressure(t, p_filtered, t, p_raw, sim_P_unfiltered=p_raw)
    assert c["impact_time_error"] == pytest.approx(0.0, abs=1e-4)
    assert c["first_peak_error"] == smoothed["first_peak_error"]   # peaks stay filtered
    assert c["sim_unfiltered"]["first_peak"] == 5.0                  # the raw record's own


def test_compare_pressure_ignores_reference_outside_simulated_range() -> None:
    t_ref, p_ref = synthetic_pressure()
    short = t_ref <= 3.0
    c = metrics.compare_pressure(t_ref[short], p_ref[short], t_ref, p_ref)
    assert c["rmse_window"] == 0.0
    assert c["rmse_n_points"] == 1001  # 2.0 <= T <= 3.0
    assert math.isnan(c["plateau_error"])  # the short run never reaches the plateau


def test_simulated_times_must_increase() -> None:
    with pytest.raises(ValueError, match="strictly increasing"):
        metrics.front_rmse([0.0, 2.0, 1.0], [1.0, 2.0, 3.0], [0.5], [1.0])


def test_front_rmse_against_known_offsets() -> None:
    t_sim = np.linspace(0.0, 3.0, 31)
    z_sim = 1.0 + 1.5 * t_sim
    t_ref = np.array([0.5, 1.0, 2.0, 2.5, 4.0])  # T = 4 lies beyond the simulation
    offsets = np.array([0.1, -0.1, 0.2, 0.0, 9.0])
    r = metrics.front_rmse(t_sim, z_sim, t_ref, 1.0 + 1.5 * t_ref - offsets)
    assert r["rmse"] == pytest.approx(math.sqrt(0.06 / 4))
    assert r["max_abs_error"] == pytest.approx(0.2)
    assert r["n_points"] == 4
    assert r["T_max_compared"] == 2.5


def test_rmse_is_e34() -> None:
    assert metrics.rmse([1.0, 2.0, 3.0], [1.0, 0.0, 3.0]) == pytest.approx(2.0 / math.sqrt(3.0))
    assert math.isnan(metrics.rmse([], []))
    with pytest.raises(ValueError):
        metrics.rmse([1.0, 2.0], [1.0])


@pytest.mark.parametrize(("name", "x_column", "y_column"), SERIES_FILES)
def test_reference_series_load_finite(
    name: str, x_column: str | None, y_column: str | None
) -> None:
    x, y = load_series(name, x_column, y_column)
    assert x.size >= 10 and x.shape == y.shape
    assert np.all(np.isfinite(x)) and np.all(np.isfinite(y))


def test_soil_points_and_material_table_load() -> None:
    surface = load_points("soil_collapse_bui2008/bui2008_exp_final_surface.csv")
    failure = load_points("soil_collapse_bui2008/bui2008_exp_failure_line.csv")
    assert surface[0].size == 23 and failure[0].size == 9  # counts quoted in the data README
    for x, y in (surface, failure):
        assert np.all(np.isfinite(x)) and np.all(np.isfinite(y))
        assert np.all((x >= 0.0) & (x <= 0.5)) and np.all((y >= 0.0) & (y <= 0.1 + 1e-9))
    density, friction = load_series(
        "erodible_dam_break/spinewine_zech_2007_parameters.csv",
        "grain_density_kg_m3",
        "friction_angle_deg",
    )
    np.testing.assert_array_equal(density, [2683.0, 1580.0])
    np.testing.assert_array_equal(friction, [30.0, 38.0])


def test_every_reference_file_has_a_provenance_line() -> None:
    provenance = (REFERENCE_DIR / "PROVENANCE.md").read_text()
    for path in REFERENCE_DIR.rglob("*"):
        if path.is_file() and path.name != "PROVENANCE.md":
            assert f"`{path.name}`" in provenance, path.name


def test_missing_reference_lists_available_files() -> None:
    with pytest.raises(FileNotFoundError, match="pysph_buchner2002_P1.csv"):
        reference_path("dam_break_pressure/no_such_file.csv")
    with pytest.raises(FileNotFoundError):
        reference_path("../validation/reference.py")


def test_loader_tolerates_spaces_and_keeps_stored_order() -> None:
    t_by_name, p_by_name = load_series(P1_DIGITISATIONS[1], "x", "y")
    t, p = load_series(P1_DIGITISATIONS[1])
    np.testing.assert_array_equal(t, t_by_name)
    np.testing.assert_array_equal(p, p_by_name)
    assert np.any(np.diff(t) < 0)  # jax-sph's digitisation is not monotone; not sorted for us


@pytest.mark.parametrize("name", P1_DIGITISATIONS)
def test_p1_digitisations_match_published_features(name: str) -> None:
    # Data README: the three agree on a first peak 0.69 at T 2.75 and a plateau 0.55.
    m = metrics.pressure_metrics(*load_series(name))
    assert 0.6 <= m["first_peak"] <= 0.8
    assert 2.6 <= m["first_peak_time"] <= 2.9
    assert 0.5 <= m["plateau_mean"] <= 0.6
    assert 2.4 <= m["impact_time"] <= 2.6  # pysph's pre-impact scatter must not count


def test_plots_write_png(tmp_path) -> None:
    t, p = synthetic_pressure()
    t_exp, p_exp = load_series(P1_DIGITISATIONS[2])
    t_front, z_front = load_series("dam_break_front/pysph_martin_moyce_n2_2_a2.25in.csv")
    written = [
        plots.plot_pressure(
            tmp_path / "p.png", {"sim": (t, p)}, {"Buchner 2002": (t_exp, p_exp)}, "P1"
        ),
        plots.plot_front(tmp_path / "front.png", {"sim": (t_front, 0.9 * z_front)},
                         {"Martin & Moyce": (t_front, z_front)}, "front"),
        plots.plot_convergence(tmp_path / "sub" / "conv.png", [0.02, 0.01, 0.005],
                               {"peak": [0.2, 0.1, 0.05]}, "convergence"),
        plots.plot_pressure_panels(tmp_path / "panels.png",
                                   [("P1", {"sim": (t, p)}, {"Buchner 2002": (t_exp, p_exp)}),
                                    ("P1 again", {"sim": (t, 0.9 * p)}, {})]),
    ]
    for path in written:
        data = path.read_bytes()
        assert len(data) > 1000 and data.startswith(b"\x89PNG\r\n\x1a\n")


def test_error_ladders_write_png_and_name_a_ladder_of_the_wrong_length(tmp_path) -> None:
    ladders = {"default": plots.Ladder([20, 40, 80, 160], [0.3, 0.2, 0.1, 0.05],
                                       low=[0.25, 0.15, 0.05, 0.05],
                                       high=[0.35, 0.25, 0.15, 0.05],
                                       partial=[False, False, False, True]),
               "records": plots.Ladder([40, 320], [-0.04, 0.01])}
    path = plots.plot_error_ladders(tmp_path / "ladders.png",
                                    [("peak", "relative error", ladders, (-0.01, 0.01)),
                                     ("RMSE", "RMSE of P", ladders, None),
                                     ("plateau", "relative error", ladders, None)], "ladders")
    data = path.read_bytes()
    assert len(data) > 1000 and data.startswith(b"\x89PNG\r\n\x1a\n")
    short = {"short one": plots.Ladder([20, 40], [0.1, 0.05], low=[0.1], high=[0.1, 0.05])}
    with pytest.raises(ValueError, match="'short one': 1 low values for 2 resolutions"):
        plots.plot_error_ladders(tmp_path / "bad.png", [("peak", "error", short, None)], "bad")


def test_slab_middle_reads_the_bottom_row_of_the_middle_only():
    from taichi_sph.validation.metrics import slab_middle
    dx = 0.01
    xs, ys = np.meshgrid(np.arange(0.005, 1.0, dx), np.arange(0.005, 0.08, dx))
    x = np.column_stack([xs.ravel(), ys.ravel()])
    v = np.tile([3.0, 0.0], (x.shape[0], 1))
    p = 1000 * 9.81 * (0.08 - x[:, 1])
    x[x[:, 0] < 0.1, 1] *= 0.5                 # a collapsing end, outside the middle
    out = slab_middle(x, v, p, half_width=0.2)
    assert out["bottom_y"] == pytest.approx(0.005)
    assert out["depth"] == pytest.approx(0.075)
    assert out["bottom_p"] == pytest.approx(1000 * 9.81 * 0.075)
    assert out["speed_x"] == pytest.approx(3.0)
    with pytest.raises(ValueError):
        slab_middle(x, v, p, half_width=0.0)


def test_every_table_that_reads_frames_is_evaluated_and_needs_frames():
    from taichi_sph.config import schema
    from taichi_sph.validation.cases import FRAME_CHECKS
    assert tuple(FRAME_CHECKS) == schema.FRAME_CHECKS
