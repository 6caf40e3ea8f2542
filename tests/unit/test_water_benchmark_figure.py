"""The dam break's other records (taichi_sph.validation.peers, which benchmarks/water.py
tables): the band that Buchner's record itself pins each P1 measure to, read from the three
stored digitisations, and the converged simulations' own spread at the wall points."""
from pathlib import Path

import numpy as np
import pytest

from taichi_sph.config import load_config
from taichi_sph.validation import metrics
from taichi_sph.validation import peers

DAM_BREAK = Path(__file__).resolve().parents[2] / "configs" / "dam_break.toml"


def test_every_digitisation_crosses_the_impact_threshold_inside_the_impact_band():
    bands = peers.experiment_bands()
    low, high = bands["impact_time_error"]
    ref_T, ref_P = peers.record(peers.BUCHNER_P1)
    ref_impact = metrics.pressure_metrics(ref_T, ref_P)["impact_time"]
    for relative in peers.P1_DIGITISATIONS:
        T, P = peers.record(relative)
        impact = metrics.pressure_metrics(T, P)["impact_time"]
        assert low < impact - ref_impact < high, relative
    # the samples around the crossing are a few hundredths of T apart: the band is that wide
    assert 0.01 < high - low < 0.06


def test_the_digitisations_agree_on_the_peak_and_plateau_far_closer_than_the_runs_differ():
    bands = peers.experiment_bands()
    for key in ("first_peak_error", "plateau_error"):
        low, high = bands[key]
        assert low <= 0.0 <= high and high - low < 0.01, (key, bands[key])
    assert bands["rmse_window"][0] == 0.0 and 0.0 < bands["rmse_window"][1] < 0.1
    assert all(np.isfinite(v) for band in bands.values() for v in band)


def test_reference_spread_scores_the_peer_as_its_rows_do():
    """The converged references' spread at each wall point is the same number the table's
    H/Δx = 400 WCSPH row reads against De Courcy (one scoring for both), and every pair is a
    small positive RMSE."""
    spread = peers.reference_spread(load_config(DAM_BREAK))
    peer_400 = next(r for r in peers.trixi_rows(load_config(DAM_BREAK))
                    if r["n"] == 400 and "WCSPH" in r["case"])
    assert set(spread) == set(peers.WALL_POINTS)
    for point, pairs in spread.items():
        assert pairs["De Courcy – WCSPH 400"] == pytest.approx(
            peer_400["probes"][point]["rmse_window"], rel=1e-12)
        assert all(0.0 < v < 0.1 for v in pairs.values())
