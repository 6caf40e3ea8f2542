"""Soil-collapse measures (free surface, run-out toe, failure line, comparison with Bui et al.
2008) on synthetic particle sets whose answers are known, and on the shipped Bui data.

Lattice particles sit at cell centres ((i + 1/2)Δx, (j + 1/2)Δx), so a column of n particles
reads n Δx exactly and a bin-quantised quantity is known to the rounding of the float grid.
Where the body is cut from a line that does not pass through cell corners, the column top is
the highest centre below the line plus Δx/2, hence within Δx/2 of the line at the bin centre:
that, not a loose fudge, is where the Δx/2 tolerances below come from.
"""
import math

import numpy as np
import pytest

from taichi_sph.validation import plots, soil
from taichi_sph.validation.soil import (
    COLUMN_HEIGHT,
    COLUMN_LENGTH,
    compare_soil_collapse,
    failure_line,
    load_bui2008,
    runout_toe,
    surface_profile,
)

DX = 0.005
EPS = 1e-12


def lattice(nx: int, ny: int, dx: float = DX, x0: float = 0.0) -> np.ndarray:
    """nx × ny cell-centred particles of spacing dx, the block's left edge at x0."""
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    return np.column_stack([x0 + (i.ravel() + 0.5) * dx, (j.ravel() + 0.5) * dx])


def column_block() -> np.ndarray:
    """The initial Bui column, 0.2 m × 0.1 m, at Δx = 5 mm."""
    return lattice(round(COLUMN_LENGTH / DX), round(COLUMN_HEIGHT / DX))


def filled_below(profile_x: np.ndarray, profile_y: np.ndarray, dx: float) -> np.ndarray:
    """Lattice particles under the polyline (profile_x, profile_y): in each column whose centre
    lies within the polyline's x range, the centres below it, and at least the bottom particle
    where the line is above the floor (a deposit thinner than Δx/2 is one particle thick)."""
    nx = int(np.floor(profile_x.max() / dx))
    centres = (np.arange(nx) + 0.5) * dx
    centres = centres[centres >= profile_x.min()]
    heights = np.interp(centres, profile_x, profile_y)
    rows = []
    for xc, h in zip(centres, heights):
        n = max(int(np.ceil(h / dx - 0.5)), 1 if h > 0 else 0)   # (j + 1/2)Δx < h
        rows.append(np.column_stack([np.full(n, xc), (np.arange(n) + 0.5) * dx]))
    return np.concatenate(rows)


# ---------------------------------------------------------------- surface and toe


def test_a_block_reads_its_top_in_every_bin_and_its_right_edge_as_toe():
    x = column_block()
    centres, heights = surface_profile(x, DX)
    assert centres == pytest.approx((np.arange(40) + 0.5) * DX, abs=EPS)
    assert heights == pytest.approx(np.full(40, COLUMN_HEIGHT), abs=EPS)
    assert runout_toe(x, DX) == pytest.approx(COLUMN_LENGTH, abs=EPS)
    # A longer range only adds empty bins.
    centres, heights = surface_profile(x, DX, x_max=0.3)
    assert centres.size == 60 and np.all(np.isnan(heights[40:]))


def test_the_bins_follow_the_back_wall_position():
    x = lattice(40, 20, x0=0.05)
    centres, heights = surface_profile(x, DX, origin_x=0.05)
    assert centres[0] == pytest.approx(0.05 + DX / 2, abs=EPS)
    assert heights == pytest.approx(np.full(40, COLUMN_HEIGHT), abs=EPS)
    assert runout_toe(x, DX, origin_x=0.05) == pytest.approx(0.25, abs=EPS)
    # Measured from x = 0 the wall bin is empty: there is no run from the wall, no toe.
    assert math.isnan(runout_toe(x, DX))


def test_a_sloping_surface_is_recovered_exactly_between_bin_centres():
    # Trapezoid: 10 columns 20 high, then one particle less per column down to 1, so the
    # column tops lie on the polyline (x_c, top) with a kink at the centre of column 9 and a
    # 45° slope after it: y = 0.1 - (x - 0.0475) on [0.0475, 0.1425].
    cols = [np.column_stack([np.full(n, (k + 0.5) * DX), (np.arange(n) + 0.5) * DX])
            for k, n in enumerate([20] * 10 + list(range(19, 0, -1)))]
    x = np.concatenate(cols)
    kink, end = 9.5 * DX, 28.5 * DX
    xs = np.linspace(DX / 2, end, 57)
    ys = np.where(xs <= kink, 0.1, 0.1 - (xs - kink))
    assert runout_toe(x, DX) == pytest.approx(29 * DX, abs=EPS)
    result = compare_soil_collapse(x, np.zeros(len(x)), DX, np.column_stack([xs, ys]),
                                   np.empty((0, 2)), plastic_threshold=0.0)
    assert result["surface_rmse_m"] < 1e-12
    assert result["surface_points"] == 57
    # A line 1 mm higher is seen as 1 mm off everywhere.
    off = compare_soil_collapse(x, np.zeros(len(x)), DX, (xs, ys + 0.001), np.empty((0, 2)),
                                plastic_threshold=0.0)
    assert off["surface_rmse_m"] == pytest.approx(0.001, abs=1e-12)
    assert off["surface_max_abs_error_m"] == pytest.approx(0.001, abs=1e-12)


def test_reference_points_beyond_the_toe_count_as_no_soil():
    x = column_block()
    xs = np.array([0.0, 0.1, 0.2, 0.3])
    ys = np.array([0.1, 0.1, 0.1, 0.05])           # the last point lies past the toe (0.2)
    result = compare_soil_collapse(x, np.zeros(len(x)), DX, (xs, ys), np.empty((0, 2)),
                                   plastic_threshold=0.0)
    assert result["surface_rmse_m"] == pytest.approx(math.sqrt(0.05 ** 2 / 4), abs=1e-12)
    assert result["surface_max_abs_error_m"] == pytest.approx(0.05, abs=1e-12)
    assert result["toe_x_m"] == pytest.approx(0.2, abs=EPS)
    assert result["toe_reference_x_m"] == 0.3
    assert result["toe_error_m"] == pytest.approx(-0.1, abs=EPS)


def test_a_grain_flung_past_an_empty_bin_does_not_move_the_toe():
    block = column_block()
    flung = np.array([[0.2 + 2.5 * DX, 0.5 * DX]])            # in bin 42; bins 40, 41 empty
    x = np.concatenate([block, flung])
    _, heights = surface_profile(x, DX)
    assert np.all(np.isnan(heights[40:42])) and heights[42] == pytest.approx(DX, abs=EPS)
    assert runout_toe(x, DX) == pytest.approx(0.2, abs=EPS)
    # The grain's bin lies past the toe, so a reference point on it is compared with 0.
    result = compare_soil_collapse(x, np.zeros(len(x)), DX, [[0.2 + 2.5 * DX, DX]],
                                   np.empty((0, 2)), plastic_threshold=0.0)
    assert result["surface_rmse_m"] == pytest.approx(DX, abs=EPS)
    # A grain in the very next bin extends the run by one bin.
    touching = np.concatenate([block, [[0.2 + 0.5 * DX, 0.5 * DX]]])
    assert runout_toe(touching, DX) == pytest.approx(0.2 + DX, abs=EPS)


# ---------------------------------------------------------------- failure line

A, B = 0.1, 0.1 / 0.18          # true wedge boundary y = A - B x, meeting the floor at 0.18 m


def wedge_block() -> tuple[np.ndarray, np.ndarray]:
    """The column with plastic strain 0.1 above y = A - B x and 0 below it."""
    x = column_block()
    strain = np.where(x[:, 1] < A - B * x[:, 0], 0.0, 0.1)
    return x, strain


def test_the_non_yielded_wedge_is_read_within_half_a_spacing_of_its_boundary():
    x, strain = wedge_block()
    centres, heights = failure_line(x, strain, DX, threshold=0.01)
    line = A - B * centres
    present = line > DX / 2 + 1e-9                # a bin holds a rigid particle iff Δx/2 < line
    assert np.array_equal(~np.isnan(heights), present)
    assert np.max(np.abs(heights[present] - line[present])) <= DX / 2 + EPS
    # The threshold is inclusive, and above 0.1 every particle counts: the block's top.
    _, at_zero = failure_line(x, strain, DX, threshold=0.0)
    np.testing.assert_array_equal(at_zero, heights)
    _, all_rigid = failure_line(x, strain, DX, threshold=0.2)
    assert all_rigid == pytest.approx(np.full(40, COLUMN_HEIGHT), abs=EPS)


def test_a_rigid_clump_riding_on_a_sheared_layer_is_not_the_wedge():
    x = column_block()
    strain = np.where(x[:, 1] < 0.05, 0.3, 0.0)   # sheared below 5 cm, rigid above
    _, heights = failure_line(x, strain, DX, threshold=0.01)
    assert np.all(np.isnan(heights))
    # ... while a rigid layer standing on the floor is.
    _, heights = failure_line(x, 0.3 - strain, DX, threshold=0.01)
    assert heights == pytest.approx(np.full(40, 0.05), abs=EPS)


def test_failure_line_metrics_are_small_for_the_true_line_and_large_for_a_wrong_one():
    x, strain = wedge_block()
    xs = np.arange(1, 10) * 0.02                   # 0.02 ... 0.18, the last on the floor
    right = np.column_stack([xs, A - B * xs])
    result = compare_soil_collapse(x, strain, DX, np.empty((0, 2)), right,
                                   plastic_threshold=0.01)
    # The tip (0.18, 0) has no rigid stack around it (the line is below Δx/2 there).
    assert result["failure_line_points"] == 8
    assert result["failure_line_rmse_m"] <= DX / 2
    # Eight points within Δx/2; the tip is within √((1.5Δx)² + Δx²) of the last bin's top.
    assert result["failure_line_mean_distance_m"] <= (8 * DX / 2 + math.hypot(1.5 * DX, DX)) / 9
    assert result["plastic_threshold"] == 0.01

    # A wedge boundary that is too steep, y = 0.1 - x/1.2, read off the same particles: the
    # errors are the vertical and perpendicular gaps between the two lines, each to within
    # the Δx/2 by which the simulated line may sit off the true one.
    xw = np.arange(1, 6) * 0.02
    wrong = np.column_stack([xw, A - xw / 1.2])
    result = compare_soil_collapse(x, strain, DX, np.empty((0, 2)), wrong,
                                   plastic_threshold=0.01)
    vertical = (A - B * xw) - wrong[:, 1]
    assert result["failure_line_points"] == 5
    assert result["failure_line_rmse_m"] == pytest.approx(np.sqrt(np.mean(vertical ** 2)),
                                                          abs=DX / 2)
    perpendicular = vertical / math.hypot(1.0, B)
    assert result["failure_line_mean_distance_m"] == pytest.approx(np.mean(perpendicular),
                                                                   abs=DX / 2)
    assert result["failure_line_rmse_m"] > 3 * DX


def test_no_rigid_particle_gives_nan_failure_metrics():
    x = column_block()
    result = compare_soil_collapse(x, np.ones(len(x)), DX, np.empty((0, 2)),
                                   [[0.05, 0.07], [0.1, 0.04]], plastic_threshold=0.01)
    assert result["failure_line_points"] == 0
    assert math.isnan(result["failure_line_rmse_m"])
    assert math.isnan(result["failure_line_mean_distance_m"])


# ---------------------------------------------------------------- Bui et al. 2008


def test_the_bui_reference_files_load():
    surface, failure = load_bui2008()
    assert surface.shape == (23, 2) and failure.shape == (9, 2)
    assert np.all(np.diff(surface[:, 0]) > 0)
    assert surface[0, 0] == pytest.approx(0.00012288) and surface[-1, 0] == 0.442348498
    assert surface[0, 1] == pytest.approx(COLUMN_HEIGHT, abs=0.001)
    # The failure line runs from about (0.18, 0) up to (0.02, 0.099) at about 33°.
    lo, hi = failure[np.argmax(failure[:, 0])], failure[np.argmin(failure[:, 0])]
    assert lo == pytest.approx([0.18, 0.0], abs=0.002)
    assert hi == pytest.approx([0.02, 0.099], abs=0.002)
    slope = -np.polyfit(failure[:, 0], failure[:, 1], 1)[0]
    assert 30.0 < math.degrees(math.atan(slope)) < 35.0


@pytest.mark.parametrize("dx", [0.005, 0.0025, 0.00125])
def test_particles_filling_the_bui_profiles_match_them(dx):
    surface, failure = load_bui2008()
    x = filled_below(surface[:, 0], surface[:, 1], dx)
    # Rigid below Bui's failure line (extended along the floor beyond its tip), sheared above.
    fx, fy = failure[np.argsort(failure[:, 0])].T
    strain = np.where(x[:, 1] < np.interp(x[:, 0], fx, fy, right=0.0), 0.0, 0.5)
    result = compare_soil_collapse(x, strain, dx, surface, (failure[:, 0], failure[:, 1]),
                                   plastic_threshold=0.01)
    assert result["surface_points"] == 23
    # Column tops are within Δx/2 of the surface at the bin centres; only the one-particle
    # tail (surface below Δx/2) may be off by up to Δx, and the last point, when it lies past
    # the toe, by its own height (1.5 mm).
    assert result["surface_rmse_m"] < dx / 2
    assert result["surface_max_abs_error_m"] <= max(dx, surface[-1, 1])
    # The last column centre at or before 0.4423 m sets the toe: within one bin of it.
    assert result["toe_reference_x_m"] == 0.442348498
    assert abs(result["toe_error_m"]) <= dx
    # Away from its tip the failure line is read within Δx/2, as in the synthetic wedge.
    assert result["failure_line_points"] >= 8
    assert result["failure_line_rmse_m"] <= dx / 2
    assert result["failure_line_mean_distance_m"] < dx


# ---------------------------------------------------------------- figure


def test_the_soil_collapse_figure_is_written(tmp_path):
    surface, failure = load_bui2008()
    x = filled_below(surface[:, 0], surface[:, 1], DX)
    strain = np.clip(x[:, 1] - (A - B * x[:, 0]), 0.0, None)
    out = plots.plot_soil_collapse(tmp_path / "fig" / "soil.png", x, strain, surface,
                                   (failure[:, 0], failure[:, 1]), surface_profile(x, DX),
                                   failure_line(x, strain, DX, 0.0), "soil collapse", DX)
    assert out == tmp_path / "fig" / "soil.png"
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_runout_quantiles_of_a_block_and_of_a_measured_profile():
    """A uniform block 0.2 m long has 95% of its mass left of 0.19 m (to a spacing), and the
    area under a measured triangle from height 0.1 at x = 0 to 0 at x = 0.4 has 95% left of
    0.4 (1 - sqrt(0.05)) = 0.3106 m; a sheet of a few particles ahead moves neither much."""
    dx = 0.0025
    block = lattice(80, 40, dx)
    x95, x99 = soil.runout_quantiles(block)
    assert x95 == pytest.approx(0.19, abs=dx) and x99 == pytest.approx(0.198, abs=dx)
    tri = np.column_stack([np.linspace(0, 0.4, 41), np.linspace(0.1, 0.0, 41)])
    r95, r99 = soil.reference_runout_quantiles(tri)
    assert r95 == pytest.approx(0.4 * (1 - np.sqrt(0.05)), rel=1e-3)
    assert r99 == pytest.approx(0.4 * (1 - np.sqrt(0.01)), rel=1e-3)
    sheet = np.column_stack([np.arange(0.2, 0.3, dx) + dx / 2, np.full(40, dx / 2)])
    assert soil.runout_quantiles(np.vstack([block, sheet]))[0] == pytest.approx(x95, abs=2 * dx)
