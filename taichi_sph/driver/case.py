"""Running a scene end to end: Taichi start-up, the step loop, the summary.

The solver knows nothing of files; the recorder (driver.record) owns what the run folder
receives as the run goes. A run that goes unstable, is interrupted (Ctrl-C, or SIGTERM/SIGHUP
once ``handle_termination`` is on) or cannot write its folder stops with a summary whose
``status`` says which (``"unstable"``, ``"interrupted"``, ``"terminated"``, ``"failed"``)
and the message, its last state as a frame where there is one and the disk allows it (the
summary is written before that frame and again after it), then raises the cause, so
nothing written before is lost.
"""
from __future__ import annotations

import contextlib
import dataclasses
import math
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from .. import __version__
from ..config import SceneConfig, config_to_dict
from ..io.progress import Progress
from ..io.run_folder import RunFolder, RunFolderError, prepare, refusal
from ..scene import budget, build_scene
from ..solver.plan import build_plan
from .record import Recorder
from .signals import Terminated


@dataclass
class RunResult:
    run_dir: Path
    summary: dict


def describe(cfg: SceneConfig, source: str | None = None):
    """Derived values of a scene without Taichi (counts, h, c_f0, dt limits, passes, the
    memory it needs), with the scene and plan they come from: ``(info, scene, plan)``.
    The particle count and the memory are estimated and bounded (scene.budget) before any
    particle is made; ``source`` names the config in their errors."""
    need = budget.check(cfg, source)
    scene = build_scene(cfg)
    plan = build_plan(cfg, scene.counts)
    out = {"case": cfg.case.name, "counts": scene.counts, "dx": cfg.numerics.dx, "h": scene.h,
           "kernel": cfg.numerics.kernel, "support_radius": 2.0 * scene.h,
           "time_step_limits": plan.limits.as_dict(),
           "estimated_steps": math.ceil(cfg.run.end_time / plan.limits.chosen),
           "passes": [str(p) for p in plan.passes],
           "memory": need.as_dict()}
    if plan.soil is not None:
        out["soil"] = dataclasses.asdict(plan.soil)
        out["soil"]["drucker_prager_fit"] = cfg.materials.soil.drucker_prager_fit
    if plan.sound_speed is not None:
        c = plan.sound_speed
        out["sound_speed"] = {"value": c.value, "e9_minimum": c.e9_minimum, "u_max": c.u_max,
                              "derived_from_e9": c.derived}
    if plan.has_inflow or plan.has_outflow:
        out["water_slots"] = scene.water_capacity
        out["inflows"] = [{"particles_in_buffer": f.particles, "per_layer": f.per_layer,
                           "injected_by_end": f.injected_by(cfg.run.end_time, cfg.numerics.dx)}
                          for f in scene.inflows]
    return out, scene, plan


def run_case(cfg: SceneConfig, out_dir: str | Path, *, progress: bool = True,
             kernel_profiler: bool = False, evaluate: bool = True,
             video=None, overwrite: bool = False, resume: bool = False) -> RunResult:
    """Run ``cfg`` to its end time, writing the run folder ``out_dir`` (which must be new or
    empty; ``overwrite``: a run's folder is emptied first); with ``video``, the maker of a
    live video (``taichi_sph.render.LiveVideo``), also its MP4 (``cfg.render``), drawn as it
    runs. Without it nothing of the renderer is imported or run. A run that stops early
    writes its summary and raises the cause, with ``run_dir`` and ``kept`` (what the folder
    holds, in words) set on it. ``resume``: ``out_dir`` is a run's folder with a checkpoint
    (driver.checkpoint), and the run goes on from it to ``cfg``'s end time, appending to
    its outputs."""
    from ..core.backend import init_taichi  # taichi is imported only when a run starts

    info, scene, plan = describe(cfg)
    checkpoint = None
    if resume:
        from . import checkpoint as checkpoints
        checkpoint = checkpoints.read(out_dir)       # before Taichi starts: a refusal is quick
    else:
        refused = refusal(out_dir, overwrite)
        if refused is not None:
            raise refused
    # a refused backend leaves no folder
    backend = init_taichi(cfg.run.arch, cfg.run.precision, cfg.run.cpu_threads,
                          kernel_profiler=kernel_profiler, pin_threads=cfg.run.pin_threads)
    folder = RunFolder(out_dir if resume else prepare(out_dir, overwrite))
    state = _RunState(checkpoint=checkpoint)
    try:
        summary = _run(cfg, info, scene, plan, backend, folder, state, progress=progress,
                       kernel_profiler=kernel_profiler, evaluate=evaluate, video=video)
    except BaseException as err:
        err.run_dir, err.kept = folder.path, folder.listing()
        err.summary_written = state.summary_written
        raise
    return RunResult(folder.path, summary)


@dataclass
class _RunState:
    summary_written: bool = False
    checkpoint: tuple | None = None        # a resumed run's (host state, arrays)


def _stop_status(err: BaseException) -> str:
    from ..solver.checks import InstabilityError
    if isinstance(err, InstabilityError):
        return "unstable"
    if isinstance(err, Terminated):
        return "terminated"
    if isinstance(err, KeyboardInterrupt):
        return "interrupted"
    return "failed"


def _run(cfg, info, scene, plan, backend, folder: RunFolder, state: _RunState, *, progress,
         kernel_profiler, evaluate, video) -> dict:
    """The run proper, into a prepared folder: its summary (written), or the cause raised
    once the summary is written (state.summary_written says whether that worked)."""
    from ..solver.checks import InstabilityError

    run_info = {**info, "backend": {k: v for k, v in backend.items() if k != "real"},
                "taichi_sph_version": __version__, "python": platform.python_version(),
                "machine": platform.machine(), "processor_count": budget.cores()}
    phases = plan.phases
    n_particles = sum(scene.counts[p] for p in phases)
    run = _Timing()
    status, message, failure = "completed", "", None
    sim = recorder = bar = None
    video_info = None
    resumed = state.checkpoint
    if resumed is not None:          # the checkpoint into its scene, before a file changes
        sim = _restored(scene, plan, backend, cfg, resumed, folder)
        run.resumed_from = {"time_s": sim.time, "step": sim.steps}
    try:
        folder.write_config(config_to_dict(cfg))
        if resumed is None:
            folder.write_json("run.json", run_info)
            if scene.wall_x.shape[0]:
                folder.write_walls(scene.wall_x)
            sim = _simulation(scene, plan, backend, cfg)
        else:
            folder.resume(resumed[0]["folder"])
        bar = Progress(cfg.run.end_time, n_particles, enabled=progress)
        recorder = Recorder(cfg, plan, sim, folder, phases, video=video, log=bar.message,
                            resume=resumed[0]["recorder"] if resumed is not None else None)
        status = _step_loop(cfg, plan, sim, recorder, bar, run)
    except (InstabilityError, KeyboardInterrupt, RunFolderError) as err:
        run.stopped(sim, recorder)
        status = _stop_status(err)
        message, failure = str(err) or "interrupted by the user", err
        if recorder is not None and status in ("interrupted", "terminated"):
            with contextlib.suppress(RunFolderError):    # where a resumed run goes on from
                sim.sync()
                recorder.checkpoint()
        if sim is not None and status != "failed":   # the last state, unless writing failed
            with contextlib.suppress(RunFolderError):
                # the summary first: a large scene's last frame takes a while to write, and
                # a scheduler's kill may follow its SIGTERM before it is done
                folder.write_json("summary.json", _summary(cfg, scene, plan, sim, recorder,
                                                           run, backend, folder, status,
                                                           message, failure, n_particles))
                state.summary_written = True
                if recorder is not None:
                    recorder.last_state(status)
    finally:
        if bar is not None:
            bar.close()
        if recorder is not None and recorder.video is not None:
            video_info = recorder.video.close()
        for close in (recorder.closers() if recorder is not None else []):
            try:
                close()
            except RunFolderError as err:
                if failure is None:     # the run itself went well: this is why it failed
                    status, message, failure = "failed", str(err), err

    summary = _summary(cfg, scene, plan, sim, recorder, run, backend, folder, status, message,
                       failure, n_particles)
    return _finish(cfg, folder, state, summary, failure, video_info=video_info,
                   kernel_profiler=kernel_profiler, evaluate=evaluate)


class CannotResume(ValueError):
    """A checkpoint that does not fit the run folder's scene: nothing of the folder is
    touched."""


def _simulation(scene, plan, backend, cfg):
    """The scene's simulation on the backend, at t = 0."""
    from ..solver.simulation import Simulation
    return Simulation(scene, plan, real=backend["real"], deterministic=backend["deterministic"],
                      probes_every_step=cfg.run.probe_interval <= 0)


def _restored(scene, plan, backend, cfg, resumed, folder):
    """The simulation of ``scene`` in the state of the checkpoint ``resumed``."""
    from . import checkpoint
    sim = _simulation(scene, plan, backend, cfg)
    host, arrays = resumed
    try:
        checkpoint.restore(sim, host, arrays, folder.path / checkpoint.NAME)
    except RunFolderError as err:
        raise CannotResume(str(err)) from None
    return sim


class _Timing:
    """The run's clocks: the compile (the first step, with every kernel's compile), the
    stepping loop (its outputs included, the video's drawing not), and the particle-steps
    the loop made."""

    def __init__(self):
        self.compile_s = self.run_s = 0.0
        self.start = time.perf_counter()
        self.loop_start = 0.0
        self.drawn_before = 0.0
        self.steps_timed = 0
        self.first_step_particles = 0.0     # the compile step's share of sim.particle_steps
        self.resumed_from = None            # a resumed run: the checkpoint's time and step
        self.steps_before = 0               # the steps made before this process's first

    def compiled(self, sim, recorder) -> None:
        self.compile_s = time.perf_counter() - self.start - recorder.drawing_s
        self.first_step_particles = sim.particle_steps
        self.steps_before = sim.steps
        self.loop_start = time.perf_counter()
        self.drawn_before = recorder.drawing_s

    def loop_time(self, recorder) -> float:
        drawn = recorder.drawing_s if recorder is not None else 0.0
        return time.perf_counter() - self.loop_start - (drawn - self.drawn_before)

    def stopped(self, sim, recorder) -> None:
        self.run_s = self.loop_time(recorder) if self.compile_s else 0.0
        self.steps_timed = max(sim.steps - max(self.steps_before, 1), 0) \
            if sim is not None else 0


def _step_loop(cfg, plan, sim, recorder: Recorder, bar, run: _Timing) -> str:
    """Step to the end time, recording as outputs fall due; returns the run's status."""
    # particle-steps of the timed loop: with inflows or outflow the counts change, so each
    # step adds its own (the water's and the soil's live particles, summed on the device)
    varying = plan.has_inflow or plan.has_outflow
    status = "completed"
    recorder.record()
    sim.step()                      # the first step compiles every kernel of the plan
    run.compiled(sim, recorder)
    recorder.record()
    end = cfg.run.end_time - 1e-12
    max_steps = cfg.run.max_steps or None
    while sim.time < end:
        if max_steps and sim.steps >= max_steps:
            status = "stopped at run.max_steps"
            break
        # on the device until the next output is due (or the end, or the step cap), one
        # step at least
        sim.advance(recorder.bound(end), max_steps)
        run.steps_timed = sim.steps - run.steps_before
        recorder.record()
        bar.update(sim.time, sim.steps, run.loop_time(recorder),
                   sim.particle_steps - run.first_step_particles if varying else None)
    run.run_s = run.loop_time(recorder)
    recorder.record(final=True)
    return status


def _summary(cfg, scene, plan, sim, recorder, run: _Timing, backend, folder, status, message,
             failure, n_particles) -> dict:
    """summary.json: what ran, how it ended, how long it took, where it failed."""
    from ..solver.checks import InstabilityError
    drawing = recorder.drawing_s if recorder is not None else 0.0
    varying = plan.has_inflow or plan.has_outflow
    timed = ((sim.particle_steps - run.first_step_particles) if varying and sim is not None
             else n_particles * run.steps_timed)
    summary = {
        "case": cfg.case.name, "status": status, "message": message,
        "counts": scene.counts, "steps": sim.steps if sim is not None else 0,
        "simulated_time_s": sim.time if sim is not None else 0.0,
        # "run" is the stepping loop with its outputs; drawing the video is apart and in
        # no rate (it is the renderer's cost, not the solver's).
        "wall_time_s": {"compile_and_first_step": run.compile_s, "run": run.run_s,
                        "video": drawing, "total": run.compile_s + run.run_s + drawing},
        "particle_steps_per_s": timed / run.run_s if run.run_s > 0 else None,
        "mean_dt_s": sim.time / sim.steps if sim is not None and sim.steps else None,
        "frames": folder.frame_count,
        "backend": {k: v for k, v in backend.items() if k != "real"},
        # the passes the step kernel holds, as compiled (solver/simulation.py)
        "compiled_passes": list(sim.compiled_passes) if sim is not None else [],
        # the dimension of every neighbour loop the run compiled: the scene's, and no other
        "compiled_dimensions": sorted(set(sim.nbr.compiled_dimensions)) if sim is not None
        else [],
        "taichi_version": backend["taichi_version"],
        "peak_memory_MiB": _peak_memory_mib(), "metrics": {},
    }
    if run.resumed_from is not None:       # this process's times and rate are its own part
        summary["resumed_from"] = run.resumed_from
    if isinstance(failure, InstabilityError):   # where, when and why, for a script to read
        summary["instability"] = {
            "step": failure.step, "time_s": failure.time, "phase": failure.phase,
            "particle": failure.particle, "reason": failure.reason,
            "position_m": [float(c) for c in failure.position],
            "velocity_m_s": [float(c) for c in failure.velocity]}
    return summary


def _finish(cfg, folder, state, summary: dict, failure, *, video_info, kernel_profiler,
            evaluate) -> dict:
    """The summary completed (video, kernels, the validation's metrics) and written; the
    run's cause raised, if it had one."""
    if video_info is not None:
        summary["video"] = video_info
    if kernel_profiler:
        from ..core.backend import launched_kernels
        summary["kernels_launched"] = launched_kernels()
    if evaluate and failure is None:
        from ..validation.cases import evaluate_run
        try:
            summary["metrics"] = evaluate_run(cfg, folder.path)
        except RunFolderError as err:           # its tables could not be written
            summary.update(status="failed", message=str(err))
            failure = err
    if isinstance(failure, RunFolderError):
        summary["failure"] = {"path": str(failure.path), "reason": failure.reason}
    try:
        folder.write_json("summary.json", summary)
        state.summary_written = True
    except RunFolderError as err:
        if failure is None:
            raise
        # the run's own cause stays what is raised; the summary's loss rides with it
        failure.summary_error = str(err)
    if failure is not None:
        raise failure
    return summary


def _peak_memory_mib() -> float | None:
    """The process's peak resident memory so far, MiB (host memory: on a GPU the fields
    live in the device's); one run per process (``taichi-sph run``) makes it the run's."""
    try:
        import resource
    except ImportError:                 # not on Windows
        return None
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024 * 1024 if sys.platform == "darwin" else 1024)   # bytes on macOS
