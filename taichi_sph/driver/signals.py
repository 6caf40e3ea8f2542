"""A batch scheduler's stop (SIGTERM) or a closed terminal (SIGHUP) handled as Ctrl-C is."""
from __future__ import annotations

import contextlib
import signal


class Terminated(KeyboardInterrupt):
    """The run was sent SIGTERM or SIGHUP (a batch scheduler's stop, a closed terminal):
    handled as Ctrl-C is, with status "terminated"."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(f"terminated by {signal.Signals(signum).name}")


@contextlib.contextmanager
def handle_termination():
    """While inside, SIGTERM and SIGHUP raise Terminated in the main thread (once: a second
    signal while the run folder is being closed is ignored, so the summary gets written);
    the previous handlers come back on leaving."""
    raised = []

    def handler(signum, _frame):
        if not raised:
            raised.append(signum)
            raise Terminated(signum)

    wanted = [s for s in (getattr(signal, "SIGTERM", None), getattr(signal, "SIGHUP", None))
              if s is not None]
    previous = {s: signal.signal(s, handler) for s in wanted}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
