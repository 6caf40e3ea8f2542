"""Console progress display for simulation runs.

On an interactive terminal the status line is redrawn in place (``\\r``) with a
text bar. When the output goes to a file or a batch-system log, a plain line is
printed at most every ``non_tty_interval_s`` seconds so logs stay short.

Throttling uses the caller's ``wall_run_s`` rather than a private clock, so the
display follows exactly the run time the caller measures (and tests can drive
it deterministically).
"""

from __future__ import annotations

import math
import sys
from typing import TextIO

_BAR_WIDTH = 24
_RATE_PREFIXES = ("", "k", "M", "G", "T")


def format_duration(seconds: float) -> str:
    """Format a duration for humans: ``"12.3 s"``, ``"3 min 05 s"``, ``"1 h 02 min"``."""
    if not math.isfinite(seconds) or seconds < 0:
        raise ValueError(f"duration must be finite and non-negative, got {seconds}")
    if round(seconds, 1) < 60:
        return f"{seconds:.1f} s"
    whole_seconds = round(seconds)
    if whole_seconds < 3600:
        minutes, secs = divmod(whole_seconds, 60)
        return f"{minutes} min {secs:02d} s"
    hours, minutes = divmod(round(seconds / 60), 60)
    return f"{hours} h {minutes:02d} min"


def _format_rate(particle_steps_per_s: float) -> str:
    """Format a particle-step rate with an SI prefix, e.g. ``"3.21 M p-steps/s"``."""
    value = particle_steps_per_s
    prefix_index = 0
    while abs(value) >= 1000 and prefix_index < len(_RATE_PREFIXES) - 1:
        value /= 1000
        prefix_index += 1
    prefix = _RATE_PREFIXES[prefix_index]
    return f"{value:.2f} {prefix} p-steps/s" if prefix else f"{value:.2f} p-steps/s"


def _is_tty(stream: TextIO) -> bool:
    """True when ``stream`` is an interactive terminal (closed streams count as not)."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


class Progress:
    """Report simulated time, step count, throughput and ETA of a run.

    ``stream`` defaults to ``sys.stderr`` as it is at construction time (so that
    redirections made after import are honoured). With ``enabled=False`` nothing
    is ever written, which lets callers keep a single code path.
    """

    def __init__(
        self,
        total_time: float,
        n_particles: int,
        stream: TextIO | None = None,
        min_interval_s: float = 0.5,
        enabled: bool = True,
        non_tty_interval_s: float = 10.0,
    ) -> None:
        if not total_time > 0:
            raise ValueError(f"total_time must be positive, got {total_time}")
        self.total_time = float(total_time)
        self.n_particles = int(n_particles)
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.is_tty = _is_tty(self.stream)
        self.interval_s = min_interval_s if self.is_tty else non_tty_interval_s
        self._sim_time = 0.0
        self._steps = 0
        self._particle_steps: int | None = None
        self._wall_run_s = 0.0
        self._last_shown_wall_s: float | None = None
        self._drawn_width = 0
        self._closed = False

    def update(self, sim_time: float, steps: int, wall_run_s: float,
               particle_steps: int | None = None) -> None:
        """Record the run state and redraw if the display interval has passed.
        ``particle_steps``, the particles advanced over ``wall_run_s`` summed step by step,
        gives the rate where the count changes during the run (inflows, outflow); without
        it the rate is ``n_particles`` times ``steps``."""
        if not self.enabled or self._closed:
            return
        self._sim_time, self._steps, self._wall_run_s = float(sim_time), int(steps), float(wall_run_s)
        self._particle_steps = particle_steps
        if (
            self._last_shown_wall_s is not None
            and self._wall_run_s - self._last_shown_wall_s < self.interval_s
        ):
            return
        self._last_shown_wall_s = self._wall_run_s
        self._show(self._status_line(final=False))

    def message(self, text: str) -> None:
        """Print a line of its own (the bar, on a terminal, is redrawn after it)."""
        if self.enabled and self.is_tty and self._drawn_width:
            self.stream.write("\r" + " " * self._drawn_width + "\r")
            self._drawn_width = 0
        self.stream.write(text + "\n")
        self.stream.flush()

    def close(self) -> None:
        """Print the final state with the elapsed time and end the line. Idempotent."""
        if not self.enabled or self._closed:
            return
        self._closed = True
        self._show(self._status_line(final=True))
        if self.is_tty:
            self.stream.write("\n")
        self.stream.flush()

    def _show(self, line: str) -> None:
        """Redraw in place on a terminal, append a full line otherwise."""
        if self.is_tty:
            # Pad with spaces so a shorter line fully covers the previous one.
            self.stream.write("\r" + line.ljust(self._drawn_width))
            self._drawn_width = len(line)
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def _status_line(self, final: bool) -> str:
        """Compose the status text from the last recorded state."""
        fraction = min(max(self._sim_time / self.total_time, 0.0), 1.0)
        fields = [
            f"t = {self._sim_time:.4g} / {self.total_time:.4g} s ({100 * fraction:5.1f}%)",
            f"steps {self._steps}",
        ]
        if self._wall_run_s > 0:
            done = (self._particle_steps if self._particle_steps is not None
                    else self.n_particles * self._steps)
            fields.append(_format_rate(done / self._wall_run_s))
        else:
            fields.append("-- p-steps/s")
        if final:
            fields.append(f"elapsed {format_duration(self._wall_run_s)}")
        else:
            fields.append(f"ETA {self._eta_text()}")
        line = " | ".join(fields)
        if self.is_tty:
            filled = round(fraction * _BAR_WIDTH)
            line = f"[{'#' * filled}{'.' * (_BAR_WIDTH - filled)}] " + line
        return line

    def _eta_text(self) -> str:
        """Remaining wall time at the average simulated-time-per-wall-second rate."""
        remaining_sim = max(self.total_time - self._sim_time, 0.0)
        if remaining_sim == 0:
            return format_duration(0.0)
        if self._sim_time <= 0 or self._wall_run_s <= 0:
            return "--"
        return format_duration(remaining_sim * self._wall_run_s / self._sim_time)
