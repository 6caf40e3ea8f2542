"""The stress suite (benchmarks/stability.py), row by row: each run either reaches its end
with bounded energy or stops with the instability message and its last frame kept, never a
silent NaN or a hang. ``pytest -m stress`` runs every row (about 30 min); the rows marked
quick run in the default suite. The time-step sweep's margin is asserted over its rows."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import stability  # noqa: E402
from taichi_sph.config import load_config  # noqa: E402

ROWS = stability.matrix()
QUICK_TIMEOUT_S = 600.0


def _param(s: stability.Stress):
    marks = [pytest.mark.physics] + ([] if s.quick else [pytest.mark.stress])
    return pytest.param(s, id=s.name, marks=marks)


@pytest.mark.parametrize("stress", [_param(s) for s in ROWS])
def test_each_stressed_run_ends_bounded_or_stops_clearly(stress, tmp_path):
    row = stability.run_stress(stress, tmp_path,
                               timeout=QUICK_TIMEOUT_S if stress.quick else stability.TIMEOUT_S)
    assert row["ok"], (row["status"], row["why"], row.get("message"))
    if stress.group == "cfl" and stress.factor == 1.0:        # the solver's own choice
        assert row["status"] == "completed", row.get("message")
    if stress.group == "long":       # still water, judged as issue 2 judges the tank: the
        cfg = load_config(stability.ROOT / stress.config, list(stress.overrides))  # largest
        depth = cfg.validation.hydrostatic.depth                   # speed below 1% of
        assert row["max_speed_m_s"] < 0.01 * math.sqrt(9.81 * depth)   # sqrt(gH), the
        assert all(f["layer_pressure_max_rel_error"] < 0.03        # pressure within 3%
                   for f in row["drift"])                          # (displacement: tabled)


@pytest.mark.stress
@pytest.mark.physics
def test_the_default_time_step_keeps_a_margin_below_failure(tmp_path):
    """Each swept case is stable at 1.5 times the solver's own time step."""
    sweep = [s for s in ROWS if s.group == "cfl" and s.factor in (1.0, 1.5)]
    rows = stability.run_sweep(sweep, tmp_path)
    for case, k_ok, _ in stability.sweep_margins(rows):
        assert k_ok is not None and k_ok >= 1.5, case
