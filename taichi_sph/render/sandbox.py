"""The live sandbox: ``taichi-sph run CONFIG --gui`` opens a GGUI window that runs the scene with
pause, step and reset, and sliders for the constants a course would tweak.

What a slider changes is a run-time value of the solver (its parameter struct, read by the
kernels at every step), so it applies live and no kernel recompiles: δ of the density
diffusion (E12), α_Π and β_Π of the artificial viscosity (E3–E6), and the time scale
(simulated seconds per second shown); in a soil scene ζ of the stress diffusion (E24), the
soil's α_Π and β_Π, and its friction angle and cohesion (α_φ and k_c of E15–E16 follow), and
in a scene of water and soil the soil's knobs and its permeability k (the seepage force E28).
The choices frozen with ``ti.static`` at the first compile (kernel, diffusion variant, which
terms run) are not offered.

The picture is the same :class:`FrameRenderer` as the videos (headless rasteriser, shown with
``canvas.set_image``), with GGUI's widgets drawn over it; it needs a display (Xvfb will do).
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config.schema import SceneConfig
from .frame import FrameRenderer
from .snapshot import Snapshot


@dataclass(frozen=True)
class Knob:
    """A run-time constant the sandbox exposes: its parameter name, label and range."""
    param: str
    label: str
    low: float
    high: float


WATER_KNOBS = (Knob("delta", "delta, diffusion E12", 0.0, 0.5),
               Knob("alpha", "alpha, visc. E3", 0.0, 0.5),
               Knob("beta", "beta, visc. E3", 0.0, 2.0))
SOIL_KNOBS = (Knob("zeta", "zeta, stress diff. E24", 0.0, 0.5),
              Knob("alpha", "alpha, visc. E3", 0.0, 0.5),
              Knob("beta", "beta, visc. E3", 0.0, 2.0),
              Knob("friction_angle", "phi, degrees E15", 0.0, 45.0),
              Knob("cohesion", "c, Pa E16", 0.0, 5000.0))
COUPLING_KNOBS = (Knob("permeability", "k, m/s seepage E28", 1e-5, 0.05),)
STRENGTH = ("friction_angle", "cohesion")     # set through SoilPhase.set_strength


class Sandbox:
    """The scene's simulation behind a window; every control is a method, so a script (or a
    test) can drive it as the widgets do."""

    def __init__(self, cfg: SceneConfig, *, show_window: bool = True, log=print):
        from ..core.backend import init_taichi
        from ..driver import describe

        _, scene, plan = describe(cfg)
        backend = init_taichi(cfg.run.arch, cfg.run.precision, cfg.run.cpu_threads)
        import taichi as ti
        from ..solver.simulation import Simulation

        self.ti, self.cfg, self.log = ti, cfg, log
        self.sim = Simulation(scene, plan, real=backend["real"],
                              deterministic=backend["deterministic"])
        self.phase = "soil" if plan.has_soil else "water"      # whose constants the knobs set
        self.phases = [p for p, on in (("water", plan.has_water), ("soil", plan.has_soil)) if on]
        self.knobs = SOIL_KNOBS if plan.has_soil else WATER_KNOBS
        if plan.coupled and not plan.rigid_skeleton:
            self.knobs = SOIL_KNOBS + COUPLING_KNOBS
        self.time_scale = 0.25          # simulated s per shown s: slow motion by default
        self.paused = False
        self.frames = 0
        first = self._snapshot()
        self.renderer = FrameRenderer(cfg, scene.wall_x, first, backend="headless", log=log)
        self.width, self.height = self.renderer.view.width, self.renderer.view.height
        self.panel_height = 0.36
        self.window = ti.ui.Window(f"taichi-sph sandbox: {cfg.case.name}",
                                   (self.width, self.height), show_window=show_window,
                                   vsync=show_window)
        self.canvas = self.window.get_canvas()
        self.gui = self.window.get_gui()
        self.image = ti.Vector.field(3, ti.f32, shape=(self.width, self.height))
        self.last_draw = time.perf_counter()
        self.failure = None

    # ---------------------------------------------------------------- controls
    def set_constant(self, param: str, value: float) -> None:
        """Set a knob's constant; it applies from the next step."""
        knob = next((k for k in self.knobs if k.param == param), None)
        if knob is None:
            raise KeyError(f"no sandbox constant {param!r}: expected one of "
                           f"{[k.param for k in self.knobs]}")
        value = float(np.clip(value, knob.low, knob.high))
        if self.phase == "water":
            self.sim.set_params(**{param: value})
        elif param in STRENGTH:
            self.sim.soil.set_strength(**{param: value})
        else:
            self.sim.soil.set_params(**{param: value})

    def constant(self, param: str) -> float:
        """A knob's constant as the solver has it now."""
        if self.phase == "water":
            return float(getattr(self.sim.params[None], param))
        if param in STRENGTH:
            return float(getattr(self.sim.soil, param))
        return float(getattr(self.sim.soil.params[None], param))

    def _snapshot(self) -> Snapshot:
        """What is drawn: every phase of the scene (and a lifted gate where it is), as a
        frame of the run holds them."""
        from ..driver import frame_of, phase_states
        phase, arrays = frame_of(phase_states(self.sim, self.phases), self.sim)
        return Snapshot.from_arrays(self.sim.time, phase, arrays)

    def toggle_pause(self) -> None:
        self.paused = not self.paused

    def step_once(self) -> None:
        """One solver step (what the step button does, paused or not)."""
        self._advance(steps=1)

    def reset(self) -> None:
        """Back to t = 0 with the constants as they are now."""
        self.sim.reset()
        self.failure = None

    def _advance(self, *, seconds: float = 0.0, steps: int = 0) -> None:
        from ..solver.simulation import InstabilityError
        if self.failure is not None:
            return
        try:
            if steps:
                self.sim.advance(max_steps=self.sim.steps + steps)
            if seconds > 0 and self.sim.time < self.cfg.run.end_time:
                self.sim.advance(min(self.sim.time + seconds, self.cfg.run.end_time))
        except InstabilityError as err:
            self.failure = str(err)
            self.paused = True
            self.log(f"sandbox: {err} (reset to start again)")

    # ---------------------------------------------------------------- one frame
    def frame(self, wall_dt: float | None = None) -> None:
        """Advance by the time scale (unless paused), draw, handle the widgets, show."""
        now = time.perf_counter()
        dt = (now - self.last_draw) if wall_dt is None else wall_dt
        self.last_draw = now
        if not self.paused:
            self._advance(seconds=self.time_scale * min(dt, 0.1))
        self.draw()
        self._widgets()
        self.frames += 1

    def draw(self) -> None:
        snap = self._snapshot()
        picture = self.renderer.render(snap)
        # GGUI images are indexed (x, y) with y up.
        self.image.from_numpy(np.ascontiguousarray(
            np.transpose(picture[::-1], (1, 0, 2)).astype(np.float32) / 255.0))
        self.canvas.set_image(self.image)

    def _widgets(self) -> None:
        g = self.gui
        # top centre (fractions of the window, y from the top): clear of the clock, the
        # legend or colour bar, and of the floor where the water gathers
        with g.sub_window("controls", 0.25, 0.07, 0.5, self.panel_height) as w:
            w.text(f"t = {self.sim.time:.3f} s, {self.sim.steps} steps"
                   + ("  (paused)" if self.paused else ""))
            if self.failure:
                w.text("unstable: reset to start again")
            if w.button("pause" if not self.paused else "run"):
                self.toggle_pause()
            if w.button("step"):
                self.step_once()
            if w.button("reset"):
                self.reset()
            for k in self.knobs:
                now = self.constant(k.param)
                value = w.slider_float(k.label, now, k.low, k.high)
                if value != now:
                    self.set_constant(k.param, value)
            self.time_scale = w.slider_float("time scale", self.time_scale,
                                             0.01, 2.0)

    def screenshot(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        self.window.save_image(str(path))
        return path

    @property
    def running(self) -> bool:
        return self.window.running

    def show(self) -> None:
        self.window.show()


def run_sandbox(cfg: SceneConfig, *, max_frames: int = 0, screenshot: str | None = None) -> int:
    """The ``--gui`` loop: until the window closes (or ``max_frames``); a screenshot of the
    last frame on request."""
    import os
    import sys
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        print("taichi-sph: --gui needs a display (none is set: DISPLAY is empty); for pictures "
              "without one use --video or taichi-sph render; on a server, xvfb-run works",
              file=sys.stderr)
        return 2
    box = Sandbox(cfg)
    while box.running:
        box.frame()
        last = max_frames and box.frames >= max_frames
        if last and screenshot:
            box.screenshot(screenshot)
        box.show()
        if last:
            break
    return 0
