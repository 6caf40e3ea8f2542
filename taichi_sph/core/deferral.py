"""Stops that wait for a whole step: while a batch of steps is launched, Ctrl-C, SIGTERM and
SIGHUP are held, the launching ends after the step it is in, and the signal is delivered
again with its own handler in place. A step is several launches (its parts, the probes'
sampling); a stop between two would leave the state and the probes half a step apart, and a
checkpoint of it would not resume to the uninterrupted run."""
from __future__ import annotations

import contextlib
import signal
import threading

STOPS = tuple(s for s in (getattr(signal, n, None) for n in ("SIGINT", "SIGTERM", "SIGHUP"))
              if s is not None)


@contextlib.contextmanager
def held_stops():
    """Yield a list that holds the stops that arrived (empty: none); after the block each
    is raised again as it would have been. Outside the main thread (where signals cannot be
    handled) nothing is held."""
    held: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield held
        return
    # a stop ignored (a suite run in the background ignores SIGINT) stays ignored
    held_ones = [s for s in STOPS if signal.getsignal(s) is not signal.SIG_IGN]
    previous = {s: signal.signal(s, lambda signum, frame: held.append(signum))
                for s in held_ones}
    try:
        yield held
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        for signum in dict.fromkeys(held):
            signal.raise_signal(signum)
