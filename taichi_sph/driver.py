"""Running a scene end to end: Taichi start-up, the step loop, outputs, the summary.

The solver knows nothing of files; this module owns the run folder and decides
when to sample probes, log series and write frames. A run that goes unstable, is
interrupted (Ctrl-C, or SIGTERM/SIGHUP once ``handle_termination`` is on) or cannot write
its folder stops with a summary whose ``status`` says which (``"unstable"``,
``"interrupted"``, ``"terminated"``, ``"failed"``) and the message, its last state as a
frame where there is one and the disk allows it (the summary is written before that frame
and again after it), then raises the cause, so nothing written before is lost.
"""
from __future__ import annotations

import contextlib
import dataclasses
import math
import platform
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import __version__, diagnostics
from .config import SceneConfig, config_to_dict
from .io.progress import Progress
from .io.run_folder import RunFolder, RunFolderError, prepare, refusal
from .scene import budget, build_scene
from .solver.plan import build_plan


@dataclass
class RunResult:
    run_dir: Path
    summary: dict


class _Every:
    """Fires when simulated time has passed the next multiple of an interval (at
    every new time when the interval is 0), never twice at the same time."""

    def __init__(self, interval: float):
        self.interval = interval
        self.next_time = 0.0
        self.fired_at = -math.inf

    def due(self, t: float, force: bool = False) -> bool:
        if t <= self.fired_at:
            return False
        if force or self.interval <= 0 or t + 1e-12 >= self.next_time:
            self.fired_at = t
            if self.interval > 0:
                self.next_time = (math.floor(t / self.interval + 1e-9) + 1) * self.interval
            return True
        return False

    def bound(self) -> float:
        """The smallest time at which ``due`` fires next: a step may start while the time
        is below it (the simulation steps on the device up to it, without asking)."""
        after = math.nextafter(self.fired_at, math.inf)      # never twice at one time
        if self.interval <= 0:
            return after
        t = self.next_time - 1e-12          # the smallest t with t + 1e-12 >= next_time
        while t + 1e-12 >= self.next_time:
            t = math.nextafter(t, -math.inf)
        while not t + 1e-12 >= self.next_time:
            t = math.nextafter(t, math.inf)
        return max(t, after)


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
             video: bool = False, overwrite: bool = False) -> RunResult:
    """Run ``cfg`` to its end time, writing the run folder ``out_dir`` (which must be new or
    empty; ``overwrite``: a run's folder is emptied first); with ``video`` also its MP4
    (``cfg.render``), drawn as it runs. Without it nothing of the renderer is imported or
    run. A run that stops early writes its summary and raises the cause, with
    ``run_dir`` and ``kept`` (what the folder holds, in words) set on it."""
    from .core.backend import init_taichi  # taichi is imported only when a run starts

    info, scene, plan = describe(cfg)
    refused = refusal(out_dir, overwrite)      # before Taichi starts: a refusal is quick
    if refused is not None:
        raise refused
    backend = init_taichi(cfg.run.arch, cfg.run.precision, cfg.run.cpu_threads,
                          kernel_profiler=kernel_profiler)   # a refused backend leaves no folder
    folder = RunFolder(prepare(out_dir, overwrite))
    state = _RunState()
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


def _stop_status(err: BaseException) -> str:
    from .solver.simulation import InstabilityError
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
    from .solver.simulation import InstabilityError, Simulation

    run_info = {**info, "backend": {k: v for k, v in backend.items() if k != "real"},
                "taichi_sph_version": __version__, "python": platform.python_version(),
                "machine": platform.machine(), "processor_count": budget.cores()}
    phases = [p for p, on in (("water", plan.has_water), ("soil", plan.has_soil)) if on]
    n_particles = sum(scene.counts[p] for p in phases)
    status, message, failure = "completed", "", None
    compile_s = run_s = 0.0
    run_start = steps_timed = 0
    # particle-steps of the timed loop: with inflows or outflow the counts change, so each
    # step adds its own (the water's and the soil's live particles, summed on the device)
    varying = plan.has_inflow or plan.has_outflow
    sim = live = bar = series = probes = None
    first_step_particles = 0.0          # the compile step's share of sim.particle_steps
    drawn_before = 0.0

    def drawing_s():                    # time spent drawing the video so far
        return live.seconds if live is not None else 0.0

    def flush_probes():
        times, values = sim.read_probes()
        probes.write_rows([t, *row] for t, row in zip(times.tolist(), values))

    def timed_particle_steps() -> float:
        return sim.particle_steps - first_step_particles

    def make_summary() -> dict:
        summary = {
            "case": cfg.case.name, "status": status, "message": message,
            "counts": scene.counts, "steps": sim.steps if sim is not None else 0,
            "simulated_time_s": sim.time if sim is not None else 0.0,
            # "run" is the stepping loop with its outputs; drawing the video is apart and in
            # no rate (it is the renderer's cost, not the solver's).
            "wall_time_s": {"compile_and_first_step": compile_s, "run": run_s,
                            "video": drawing_s(), "total": compile_s + run_s + drawing_s()},
            "particle_steps_per_s": ((timed_particle_steps() if varying
                                      else n_particles * steps_timed)
                                     / run_s if run_s > 0 else None),
            "mean_dt_s": sim.time / sim.steps if sim is not None and sim.steps else None,
            "frames": folder.frame_count, "backend": run_info["backend"],
            # the passes the step kernel holds, as compiled (solver/simulation.py)
            "compiled_passes": list(sim.compiled_passes) if sim is not None else [],
            "taichi_version": backend["taichi_version"],
            "peak_memory_MiB": _peak_memory_mib(), "metrics": {},
        }
        if isinstance(failure, InstabilityError):   # where, when and why, for a script to read
            summary["instability"] = {
                "step": failure.step, "time_s": failure.time, "phase": failure.phase,
                "particle": failure.particle, "reason": failure.reason,
                "position_m": [float(c) for c in failure.position],
                "velocity_m_s": [float(c) for c in failure.velocity]}
        return summary

    wall_start = time.perf_counter()
    try:
        folder.write_config(config_to_dict(cfg))
        folder.write_json("run.json", run_info)
        if scene.wall_x.shape[0]:
            folder.write_walls(scene.wall_x)
        sim = Simulation(scene, plan, real=backend["real"], deterministic=backend["deterministic"],
                         probes_every_step=cfg.run.probe_interval <= 0)
        probes = folder.csv("probes.csv", ["time_s"] + [p.column for p in cfg.probes]) \
            if plan.has_probes else None
        # with inflows or outflow the counts change: injected (water), removed (per phase)
        counters = list(sim.counters())
        series = folder.csv("series.csv", ["time_s", "kinetic_J", "potential_J", "internal_J",
                                           "total_J", "front_x_m", "max_speed_m_s",
                                           *[f"n_{p}" for p in phases], *counters])
        frame_clock = _Every(cfg.run.output_interval) if cfg.run.output_interval > 0 else None
        series_clock, probe_clock = _Every(cfg.run.series_interval), _Every(cfg.run.probe_interval)
        # the clocks the host keeps: probes at every step are sampled inside the step
        clocks = [c for c in (frame_clock, series_clock) if c is not None]
        if probes is not None and not sim.probes_every_step:
            clocks.append(probe_clock)
        bar = Progress(cfg.run.end_time, n_particles, enabled=progress)
        if video:
            from .render import LiveVideo
            live = LiveVideo(cfg, folder.path, scene.wall_x, log=bar.message)
            video_clock = _Every(live.interval)
            clocks.append(video_clock)
        runaway = _Runaway(cfg, sim)

        def record(final: bool = False):
            t = sim.time
            if probes is not None and sim.probes_full():
                flush_probes()
            host_probe = not sim.probes_every_step or sim.steps == 0
            if probes is not None and host_probe and probe_clock.due(t):
                if sim.sample_probes():
                    flush_probes()
            want_series = series_clock.due(t, force=final)
            want_frame = frame_clock is not None and frame_clock.due(t, force=final)
            want_video = live is not None and video_clock.due(t, force=final)
            if want_series or want_frame or want_video:
                states = _states(sim, phases)
                phase, arrays = _frame(states, sim)
                if want_video:
                    live.add(t, phase, arrays)
                if want_series:
                    e = _energy(cfg, plan, states)
                    runaway.check(e["total"], states)
                    series.write([t, e["kinetic"], e["potential"], e["internal"], e["total"],
                                  diagnostics.front_position(states[phases[0]]["x"],
                                                             cfg.numerics.dx),
                                  diagnostics.max_speed(arrays["v"]),
                                  *[states[p]["x"].shape[0] for p in phases],
                                  *sim.counters().values()])
                if want_frame:
                    folder.write_frame(t, phase, arrays)

        record()
        sim.step()                      # the first step compiles every kernel of the plan
        compile_s = time.perf_counter() - wall_start - drawing_s()
        first_step_particles = sim.particle_steps
        run_start = time.perf_counter()
        drawn_before = drawing_s()
        record()
        end = cfg.run.end_time - 1e-12
        max_steps = cfg.run.max_steps or None
        while sim.time < end:
            if max_steps and sim.steps >= max_steps:
                status = "stopped at run.max_steps"
                break
            # on the device until the next output is due (or the end, or the step cap), one
            # step at least
            until = min([end] + [c.bound() for c in clocks])
            sim.advance(max(until, math.nextafter(sim.time, math.inf)), max_steps)
            steps_timed = sim.steps - 1
            record()
            bar.update(sim.time, sim.steps, time.perf_counter() - run_start,
                       timed_particle_steps() if varying else None)
        run_s = time.perf_counter() - run_start - (drawing_s() - drawn_before)
        record(final=True)
    except (InstabilityError, KeyboardInterrupt, RunFolderError) as err:
        run_s = (time.perf_counter() - run_start - (drawing_s() - drawn_before)
                 if compile_s else 0.0)
        steps_timed = max(sim.steps - 1, 0) if sim is not None else 0
        status = _stop_status(err)
        message, failure = str(err) or "interrupted by the user", err
        if sim is not None and status != "failed":   # the last state, unless writing failed
            with contextlib.suppress(RunFolderError):
                # the summary first: a large scene's last frame takes a while to write, and
                # a scheduler's kill may follow its SIGTERM before it is done
                folder.write_json("summary.json", make_summary())
                state.summary_written = True
                phase, last = _frame(_states(sim, phases), sim)
                folder.write_frame(sim.time, phase, last, suffix=f"_{status}")
                if live is not None:
                    live.add(sim.time, phase, last)
    finally:
        if bar is not None:
            bar.close()
        video_info = live.close() if live is not None else None
        closing = []
        if series is not None:
            closing.append(series.close)
        if probes is not None:
            closing += [flush_probes, probes.close]
        for close in closing:
            try:
                close()
            except RunFolderError as err:
                if failure is None:     # the run itself went well: this is why it failed
                    status, message, failure = "failed", str(err), err

    summary = make_summary()
    if video_info is not None:
        summary["video"] = video_info
    if kernel_profiler:
        from .core.backend import launched_kernels
        summary["kernels_launched"] = launched_kernels()
    if evaluate and failure is None:
        from .validation.cases import evaluate_run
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


def inflow_speed_limit(cfg: SceneConfig) -> float | None:
    """With an inflow, the fastest a particle may go before the run counts as blown up:
    twice the fastest jet plus free fall over the domain's height (None without one)."""
    if not cfg.inflows:
        return None
    fall = math.sqrt(2.0 * math.hypot(*cfg.numerics.gravity)
                     * (cfg.domain.max[1] - cfg.domain.min[1]))
    return 2.0 * (max(f.speed for f in cfg.inflows) + fall)


class _Runaway:
    """A blow-up that no particle check trips, read at every series row: the energy rising
    above its start by more than run.max_energy_rise of |E0| (a scene without inflow can
    only lose energy), or, with an inflow, a particle faster than inflow_speed_limit.
    Raises the solver's InstabilityError naming the fastest particle, so the run stops as
    any unstable run does."""

    def __init__(self, cfg: SceneConfig, sim):
        self.sim = sim
        self.fraction = cfg.run.max_energy_rise
        self.start = None
        self.speed_limit = inflow_speed_limit(cfg)

    def check(self, energy: float, states: dict[str, dict]) -> None:
        if self.start is None:
            self.start = energy
            return
        if self.speed_limit is not None:
            speed, phase, k = self._fastest(states)
            if speed > self.speed_limit:
                self._stop(states, phase, k, "a particle faster than twice the jet plus free "
                           f"fall over the domain, {self.speed_limit:.3g} m/s")
        elif self.fraction > 0 and energy - self.start > self.fraction * abs(self.start):
            _, phase, k = self._fastest(states)
            self._stop(states, phase, k,
                       f"the energy rose {(energy - self.start) / abs(self.start):.1%} above "
                       f"its start (run.max_energy_rise = {self.fraction:g})")

    @staticmethod
    def _fastest(states: dict[str, dict]) -> tuple[float, str, int]:
        """(speed, phase, index) of the fastest particle of any phase."""
        best = (-1.0, "", 0)
        for phase, st in states.items():
            if st["v"].shape[0]:
                speed = np.hypot(*st["v"].T)
                k = int(np.argmax(speed))
                best = max(best, (float(speed[k]), phase, k))
        return best

    def _stop(self, states, phase: str, k: int, reason: str):
        from .solver.simulation import InstabilityError
        st = states[phase]
        raise InstabilityError(self.sim.steps, self.sim.time, k, reason, st["x"][k],
                               st["v"][k], phase)


def _states(sim, phases: list[str]) -> dict[str, dict]:
    return {p: sim.soil_state() if p == "soil" else sim.water_state() for p in phases}


def _energy(cfg: SceneConfig, plan, states: dict) -> dict:
    """The energy of every phase of the scene, summed (J per m of depth)."""
    parts = []
    if "water" in states:
        parts.append(diagnostics.water_energy(states["water"], cfg.numerics.gravity,
                                              cfg.materials.water.density, plan.sound_speed.value))
    if "soil" in states:
        parts.append(diagnostics.soil_energy(states["soil"], cfg.numerics.gravity,
                                             plan.soil.shear_modulus, plan.soil.bulk_modulus))
    return {k: sum(e[k] for e in parts) for k in parts[0]}


# What a frame keeps of each phase (npz and VTK; the renderer reads these names).
FRAME_FIELDS = {"water": ("x", "v", "rho", "p", "mass"),
                "soil": ("x", "v", "rho", "mass", "sigma", "sigma_zz", "mean_stress",
                         "sqrt_j2", "plastic_strain", "displacement", "erodible")}


def _frame_arrays(state: dict, phase: str = "water") -> dict:
    return {k: state[k] for k in FRAME_FIELDS[phase]}


def _frame(states: dict[str, dict], sim=None):
    """What a frame (and the video) is drawn from: ``(phase, arrays)``. One phase: its name
    and its fields. Both: the water then the soil, ``phase`` their integer codes (0 water, 1
    soil; render.snapshot) and ``phase_code`` the same among the fields for ParaView; a
    field only one phase has is NaN (False, for ``erodible``) on the other's particles.
    A scene whose gate rises (``sim.lifted_walls``) adds ``walls_x``, where the ghosts are."""
    phase, arrays = _particle_frame(states)
    if sim is not None and sim.lifted_walls:
        arrays["walls_x"] = sim.wall_state()["x"]
    return phase, arrays


def _particle_frame(states: dict[str, dict]):
    if len(states) == 1:
        (phase, state), = states.items()
        return phase, _frame_arrays(state, phase)
    from .validation.interfaces import SOIL, WATER
    per = {p: _frame_arrays(st, p) for p, st in states.items()}
    counts = {p: a["x"].shape[0] for p, a in per.items()}
    names = list(dict.fromkeys(k for a in per.values() for k in a))
    arrays = {}
    for k in names:
        like = next(a[k] for a in per.values() if k in a)
        parts = [a[k] if k in a else np.full((counts[p],) + like.shape[1:],
                                             False if like.dtype == bool else np.nan)
                 for p, a in per.items()]
        arrays[k] = np.concatenate(parts)
    codes = np.concatenate([np.full(counts[p], WATER if p == "water" else SOIL, np.int8)
                            for p in per])
    arrays["phase_code"] = codes
    return codes, arrays


def _peak_memory_mib() -> float | None:
    """The process's peak resident memory so far, MiB (host memory: on a GPU the fields
    live in the device's); one run per process (``taichi-sph run``) makes it the run's."""
    try:
        import resource
    except ImportError:                 # not on Windows
        return None
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024 * 1024 if sys.platform == "darwin" else 1024)   # bytes on macOS
