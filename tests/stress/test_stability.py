"""The stress suite (benchmarks/stability.py), row by row: each run either reaches its end
with bounded energy or stops with the instability message and its last frame kept, never a
silent NaN or a hang. ``pytest -m stress`` runs every row (20 min on two workers on a slow
day here); the rows marked quick run in the default suite. The time-step sweep's margin is
asserted over its rows, and the long rows are held to the still-water speed bound too (the
tank's lattice transition is a strict expected failure there: STABILITY.md)."""
from __future__ import annotations


import pytest

from taichi_sph.bench import stress as stability

ROWS = stability.matrix()
QUICK_TIMEOUT_S = 600.0
# The tank's square lattice gives way to a staggered packing at t ≈ 22–32 s (STABILITY.md):
# its largest speed passes the still-water bound once, 1.12% of sqrt(gH) at 28 s. Known and
# kept, not widened: strict, so the day a relaxed start cures it the mark must go.
LATTICE_TRANSITION = "hydrostatic_tank H/dx=20, 20× (t·sqrt(g/H) = 400)"
_RUNS: dict[str, dict] = {}      # each row runs once a session, for both tests that read it


def _param(s: stability.Stress, known_failure: str | None = None):
    # a row's two tests on one worker, so that it runs once (pytest-xdist, --dist loadgroup)
    marks = [pytest.mark.physics, pytest.mark.xdist_group(s.name)] + (
        [] if s.quick else [pytest.mark.stress])
    if known_failure:
        marks.append(pytest.mark.xfail(strict=True, reason=known_failure))
    return pytest.param(s, id=s.name, marks=marks)


def _run(stress: stability.Stress, tmp_path_factory) -> dict:
    if stress.name not in _RUNS:
        _RUNS[stress.name] = stability.run_stress(
            stress, tmp_path_factory.mktemp("stress"),
            timeout=QUICK_TIMEOUT_S if stress.quick else stability.TIMEOUT_S)
    return _RUNS[stress.name]


@pytest.mark.parametrize("stress", [_param(s) for s in ROWS])
def test_each_stressed_run_ends_bounded_or_stops_clearly(stress, tmp_path_factory):
    row = _run(stress, tmp_path_factory)
    assert row["ok"], (row["status"], row["why"], row.get("message"))
    if stress.group == "cfl" and stress.factor == 1.0:        # the solver's own choice
        assert row["status"] == "completed", row.get("message")
    if stress.group == "long":       # still water: the pressure within 3% of ρgh throughout
        assert all(f["layer_pressure_max_rel_error"] < 0.03 for f in row["drift"])


@pytest.mark.parametrize("stress", [
    _param(s, "the square lattice's transition (STABILITY.md)" if s.name == LATTICE_TRANSITION
           else None) for s in ROWS if s.group == "long"])
def test_still_water_stays_below_one_percent_of_sqrt_gh(stress, tmp_path_factory):
    """The long rows held to issue 2's still-water bound over their whole run: the largest
    speed below 1% of sqrt(gH) (displacement: tabled in STABILITY.md)."""
    row = _run(stress, tmp_path_factory)
    assert row["max_speed_m_s"] < stability.still_water_bound(stress.config, stress.overrides)


@pytest.mark.stress
@pytest.mark.physics
def test_the_default_time_step_keeps_a_margin_below_failure(tmp_path):
    """Each swept case is stable at 1.5 times the solver's own time step."""
    sweep = [s for s in ROWS if s.group == "cfl" and s.factor in (1.0, 1.5)]
    rows = stability.run_sweep(sweep, tmp_path)
    for case, k_ok, _ in stability.sweep_margins(rows):
        assert k_ok is not None and k_ok >= 1.5, case
