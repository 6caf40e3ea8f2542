"""Running a scene: ``run_case`` (the step loop and the run folder, driver.case), what it
records as it goes (driver.record), the runaway check (driver.runaway) and the stop signals
of a batch scheduler (driver.signals)."""
from .case import CannotResume, RunResult, build_scene, describe, run_case
from .record import frame_of, phase_states
from .runaway import inflow_speed_limit
from .signals import Terminated, handle_termination

__all__ = ["CannotResume", "RunResult", "Terminated", "build_scene", "describe", "frame_of",
           "handle_termination", "inflow_speed_limit", "phase_states", "run_case"]
