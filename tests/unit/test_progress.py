"""Tests for the console progress display."""

import io

import pytest

from taichi_sph.io.progress import Progress, format_duration


class FakeTty(io.StringIO):
    """A StringIO that claims to be a terminal."""

    def isatty(self) -> bool:
        return True


def test_non_tty_prints_full_lines_throttled():
    stream = io.StringIO()
    progress = Progress(total_time=2.0, n_particles=1_000_000, stream=stream)
    assert not progress.is_tty
    progress.update(sim_time=0.5, steps=321, wall_run_s=100.0)  # shown: first update
    progress.update(sim_time=0.6, steps=400, wall_run_s=105.0)  # throttled (< 10 s)
    progress.update(sim_time=1.0, steps=642, wall_run_s=200.0)  # shown
    progress.close()

    lines = stream.getvalue().splitlines()
    assert stream.getvalue().endswith("\n")
    assert "\r" not in stream.getvalue()
    assert len(lines) == 3
    # 1e6 particles * 321 steps / 100 s = 3.21 M particle-steps per second.
    assert "3.21 M p-steps/s" in lines[0]
    assert "25.0%" in lines[0]
    assert "steps 321" in lines[0]
    # 0.5 sim-s per 100 wall-s leaves 1.5 sim-s: 300 s.
    assert "ETA 5 min 00 s" in lines[0]
    assert "ETA 3 min 20 s" in lines[1]
    assert "elapsed 3 min 20 s" in lines[2]
    assert "[" not in lines[0]


def test_a_changing_count_gives_its_rate_from_the_particle_steps():
    """A jet's count grows: the rate is the particle-steps summed over the steps, not the
    starting count times the steps."""
    stream = io.StringIO()
    progress = Progress(total_time=1.0, n_particles=1000, stream=stream)
    progress.update(sim_time=0.5, steps=100, wall_run_s=10.0, particle_steps=2_500_000)
    assert "250.00 k p-steps/s" in stream.getvalue()     # not 1000 · 100 / 10 = 10 k


def test_non_tty_interval_is_configurable():
    stream = io.StringIO()
    progress = Progress(1.0, 10, stream=stream, non_tty_interval_s=1.0)
    for second in range(5):
        progress.update(sim_time=0.1 * second, steps=second, wall_run_s=float(second))
    assert len(stream.getvalue().splitlines()) == 5


def test_tty_rewrites_one_line_with_bar():
    stream = FakeTty()
    progress = Progress(total_time=1.0, n_particles=5000, stream=stream, min_interval_s=0.5)
    assert progress.is_tty
    progress.update(sim_time=0.5, steps=1000, wall_run_s=2.0)
    progress.update(sim_time=0.55, steps=1100, wall_run_s=2.1)  # throttled (< 0.5 s)
    progress.update(sim_time=0.75, steps=1500, wall_run_s=3.0)
    progress.close()

    output = stream.getvalue()
    assert output.count("\r") == 3
    assert output.count("\n") == 1
    assert output.endswith("\n")
    redraws = output.rstrip("\n").split("\r")[1:]
    assert "2.50 M p-steps/s" in redraws[0]
    assert "ETA 2.0 s" in redraws[0]
    assert "[############............]" in redraws[0]
    assert "ETA 1.0 s" in redraws[1]
    assert "elapsed 3.0 s" in redraws[2]


def test_tty_pads_shorter_line_over_longer_one():
    stream = FakeTty()
    progress = Progress(total_time=1.0, n_particles=1, stream=stream, min_interval_s=0.0)
    progress.update(sim_time=0.1, steps=10**9, wall_run_s=1.0)
    progress.update(sim_time=0.2, steps=1, wall_run_s=2.0)
    first, second = stream.getvalue().split("\r")[1:]
    assert len(second) >= len(first)


def test_unknown_rate_and_eta_before_any_time_passes():
    stream = io.StringIO()
    progress = Progress(1.0, 100, stream=stream)
    progress.update(sim_time=0.0, steps=0, wall_run_s=0.0)
    assert "-- p-steps/s" in stream.getvalue()
    assert "ETA --" in stream.getvalue()


def test_disabled_and_idempotent_close():
    stream = io.StringIO()
    progress = Progress(1.0, 100, stream=stream, enabled=False)
    progress.update(0.5, 10, 1.0)
    progress.close()
    assert stream.getvalue() == ""

    progress = Progress(1.0, 100, stream=stream)
    progress.update(0.5, 10, 1.0)
    progress.close()
    progress.close()
    progress.update(0.9, 20, 2.0)
    assert len(stream.getvalue().splitlines()) == 2


def test_rejects_non_positive_total_time():
    with pytest.raises(ValueError):
        Progress(0.0, 10, stream=io.StringIO())


@pytest.mark.parametrize(
    ("seconds", "expected"),
    [
        (0.0, "0.0 s"),
        (12.34, "12.3 s"),
        (59.94, "59.9 s"),
        (59.96, "1 min 00 s"),
        (185.0, "3 min 05 s"),
        (3599.4, "59 min 59 s"),
        (3599.6, "1 h 00 min"),
        (3720.0, "1 h 02 min"),
        (90061.0, "25 h 01 min"),
    ],
)
def test_format_duration(seconds, expected):
    assert format_duration(seconds) == expected


@pytest.mark.parametrize("seconds", [-1.0, float("inf"), float("nan")])
def test_format_duration_rejects_invalid(seconds):
    with pytest.raises(ValueError):
        format_duration(seconds)
