"""The live sandbox: ``taichi-sph run CONFIG --gui`` opens a GGUI window that runs the scene with
pause, step, reset, a colour-by switch and a screenshot, and sliders for the constants a course
would tweak.

What a slider changes is a run-time value of the solver (its parameter struct, read by the
kernels at every step), so it applies live and no kernel recompiles: δ of the density
diffusion (E12), α_Π and β_Π of the artificial viscosity (E3–E6), and the time scale
(simulated seconds per second shown); in a soil scene ζ of the stress diffusion (E24), the
soil's α_Π and β_Π, and its friction angle and cohesion (α_φ and k_c of E15–E16 follow), and
in a scene of water and soil the soil's knobs and its permeability k (the seepage force E28).
The choices frozen with ``ti.static`` at the first compile (kernel, diffusion variant, which
terms run) are not offered.

The window is the scene, drawn by the same :class:`FrameRenderer` as the videos (headless
rasteriser, shown with ``canvas.set_image``), with a panel docked at its right: the readout
and the buttons are drawn into the picture and answer GGUI's queued mouse and key events (a
click between two slow frames still counts, on the next frame), the sliders are GGUI's
widgets below them. Each frame steps within a wall-clock budget. It needs a display (Xvfb
will do).
"""

import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import taichi as ti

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


WATER_KNOBS = (Knob("delta", "delta E12", 0.0, 0.5),
               Knob("alpha", "alpha E3", 0.0, 0.5),
               Knob("beta", "beta E3", 0.0, 2.0))
SOIL_KNOBS = (Knob("zeta", "zeta E24", 0.0, 0.5),
              Knob("alpha", "alpha E3", 0.0, 0.5),
              Knob("beta", "beta E3", 0.0, 2.0),
              Knob("friction_angle", "phi deg E15", 0.0, 45.0),
              Knob("cohesion", "c Pa E16", 0.0, 5000.0))
COUPLING_KNOBS = (Knob("permeability", "k m/s E28", 1e-5, 0.05),)
FRAME_BUDGET_S = 1.0 / 20     # wall time a frame may take, stepping, drawing and showing
PANEL_WIDTH = 300             # the docked panel, px
MIN_HEIGHT = 560              # the window's height at least: the panel fits (a wide scene is letterboxed)
PANEL_COLOUR = (236, 236, 236)
BUTTON_HEIGHT = 30
PANEL_REFRESH_S = 0.25        # the readout is drawn anew at most this often (and on a press)
LIVE_WIDTH = 960              # the live picture's width at most, px (videos: render.width)
FIRST_STEPS = 4               # steps of a frame before the step's cost is known
MAX_LAG_S = 0.5               # shown seconds the simulation may fall behind its clock
STRENGTH = ("friction_angle", "cohesion")     # set through SoilPhase.set_strength


# the buttons, top to bottom: what each does, its key (GGUI's name for it) and its label
BUTTONS = (("pause", " ", "pause / run  [space]"), ("step", "n", "step  [n]"),
           ("reset", "r", "reset  [r]"), ("colour", "c", "colour by  [c]"),
           ("screenshot", "p", "screenshot  [p]"))
# a 3D scene's orbit camera: its keys (not panel buttons), and the turn a press makes
ORBIT_KEYS = (("orbit_left", "a"), ("orbit_right", "d"))
ORBIT_STEP_DEG = 15.0
COLOURS = ("phase", "pressure", "speed", "vertical_stress")       # what [c] cycles through
SOIL_COLOURS = ("sqrt_j2", "plastic_strain")


TILE = 32     # _to_canvas's tile, px: its reads and writes both stay in the cache


@ti.kernel
def _to_canvas(pixels: ti.types.ndarray(dtype=ti.u8, ndim=3),
               image: ti.types.ndarray(dtype=ti.u32, ndim=2), x0: ti.i32):
    """A picture's bytes by (row, column), row 0 at the top, into the window's RGBA words by
    (x, y), y up, from column x0: GGUI's own layout, in one pass by tiles (numpy's
    transpose took 10 ms a frame, GGUI's conversion of bytes 40, untiled 9)."""
    rows, columns = pixels.shape[0], pixels.shape[1]
    for tx, ty in ti.ndrange((columns + TILE - 1) // TILE, (rows + TILE - 1) // TILE):
        for i, j in ti.ndrange(TILE, TILE):
            row, x = ty * TILE + i, tx * TILE + j
            if row < rows and x < columns:
                image[x0 + x, rows - 1 - row] = (
                    ti.cast(pixels[row, x, 0], ti.u32)
                    | (ti.cast(pixels[row, x, 1], ti.u32) << 8)
                    | (ti.cast(pixels[row, x, 2], ti.u32) << 16)
                    | (ti.cast(255, ti.u32) << 24))


def _show_words(canvas, words: np.ndarray) -> None:
    """Hand GGUI's canvas the window's RGBA words as they are: its public set_image takes
    floats or bytes and converts them (40 ms at 1260 × 560 from bytes); where this Taichi's
    canvas has no such entry, the public one, from bytes."""
    try:
        from taichi.ui.utils import get_field_info
        canvas.canvas.set_image(get_field_info(words))
    except (ImportError, AttributeError):
        canvas.set_image(np.ascontiguousarray(words.view(np.uint8).reshape(*words.shape, 4)))


class Sandbox:
    """The scene's simulation behind a window; every control is a method, so a script (or a
    test) can drive it as the widgets do."""

    def __init__(self, cfg: SceneConfig, *, show_window: bool = True, log=print):
        from ..core.backend import init_taichi
        from ..driver import describe

        _, scene, plan = describe(cfg)
        backend = init_taichi(cfg.run.arch, cfg.run.precision, cfg.run.cpu_threads,
                              pin_threads=cfg.run.pin_threads)
        from ..solver.simulation import Simulation

        self.ti, self.cfg, self.log = ti, cfg, log
        self.sim = Simulation(scene, plan, real=backend["real"],
                              deterministic=backend["deterministic"])
        self.phase = "soil" if plan.has_soil else "water"      # whose constants the knobs set
        self.phases = plan.phases
        self.knobs = SOIL_KNOBS if plan.has_soil else WATER_KNOBS
        if plan.coupled and not plan.rigid_skeleton:
            self.knobs = SOIL_KNOBS + COUPLING_KNOBS
        self.time_scale = 0.25          # simulated s per shown s: slow motion by default
        self.paused = False
        self.frames = 0
        # the frame's budget: the steps it may take from the measured cost of one, and the
        # time the sandbox's clock has reached (the simulation follows it, within the budget)
        self.step_s: float | None = None
        self.sim.advance(max_steps=1)    # compile every kernel of a step now, not in frame 1
        self.sim.reset()
        self.overhead_s = 0.0            # a frame's wall time besides stepping
        self.stepping_s = 0.0
        self.target_time = 0.0
        self.fps = 0.0
        self.steps_per_s = 0.0
        self.behind = False
        self.first = self._snapshot()         # fixes the view, whatever the colour
        self.scene_walls = scene.wall_x
        self.colours = COLOURS + (SOIL_COLOURS if plan.has_soil else ())
        self.color_by = cfg.render.color_by
        self.azimuth = 0.0               # a 3D scene's orbit camera, degrees about z
        self._renderer()
        self.width = self.renderer.view.width + PANEL_WIDTH       # the scene, then the panel
        self.height = self.renderer.view.height
        self.window = ti.ui.Window(f"taichi-sph sandbox: {cfg.case.name}",
                                   (self.width, self.height), show_window=show_window,
                                   vsync=False)
        self.canvas = self.window.get_canvas()
        self.gui = self.window.get_gui()
        # the window's picture as GGUI takes it, RGBA bytes by (x, y): the scene's and the
        # panel's pictures are put in by _to_canvas (GGUI packs it on its own)
        self.image = np.zeros((self.width, self.height), np.uint32)
        self.panel = _Panel(self.height)
        self.last_draw = time.perf_counter()
        self.failure = None
        self.message = ""                # the last screenshot's path, or what went wrong
        self._panel_at, self._panel_paused = -1e9, None      # when the readout was drawn
        self.shots = 0

    def _renderer(self) -> None:
        """The live picture's renderer for the colour chosen: at most LIVE_WIDTH wide, at
        least MIN_HEIGHT high (a wide scene letterboxed), the view of the first frame."""
        opts = self.cfg.render
        width = min(opts.width, LIVE_WIDTH)
        natural = self._natural_height(width)
        live = replace(self.cfg, render=replace(opts, width=width, color_by=self.color_by,
                                                height=max(natural, MIN_HEIGHT)))
        self.renderer = self._make_renderer(live, self.log)

    def _make_renderer(self, cfg: SceneConfig, log) -> FrameRenderer:
        """A headless renderer of the sandbox's scene, a 3D one framed for any azimuth and
        turned to the orbit camera's."""
        renderer = FrameRenderer(cfg, self.scene_walls, self.first, backend="headless",
                                 log=log, turning=cfg.dim == 3)
        if self.azimuth:
            renderer.orbit(self.azimuth)
        return renderer

    def _natural_height(self, width: int) -> int:
        """The live picture's height at ``width`` as the scene's view gives it."""
        from .frame import frame_points, make_view
        cfg = replace(self.cfg, render=replace(self.cfg.render, width=width))
        return make_view(cfg, frame_points(cfg, self.scene_walls, self.first,
                                           turning=cfg.dim == 3)).height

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
        self.target_time = 0.0

    def cycle_colour(self) -> str:
        """Colour by the next of phase, pressure, speed, vertical stress (and the soil's
        sqrt(J2) and plastic strain in a soil scene); returns it."""
        k = self.colours.index(self.color_by) if self.color_by in self.colours else -1
        self.color_by = self.colours[(k + 1) % len(self.colours)]
        self._renderer()
        return self.color_by

    def press(self, action: str) -> None:
        """What a button or its key does."""
        if action == "pause":
            self.toggle_pause()
        elif action == "step":
            self.step_once()
        elif action == "reset":
            self.reset()
        elif action == "colour":
            self.cycle_colour()
        elif action in ("orbit_left", "orbit_right") and self.cfg.dim == 3:
            turn = ORBIT_STEP_DEG if action == "orbit_right" else -ORBIT_STEP_DEG
            self.azimuth += turn
            self.renderer.orbit(turn)
        elif action == "screenshot":
            self.shots += 1
            path = Path("runs", "screenshots",
                        f"{self.cfg.case.name}_{self.color_by}_{self.shots:03d}.png")
            self.message = f"saved {self.screenshot(path)}"
            self.log(f"sandbox: {self.message}")

    def handle_events(self) -> list[str]:
        """The clicks and keys GGUI queued since the last frame, each done: a click on a
        button (where the cursor is now) or its key. Returns what was done."""
        done = []
        for event in self.window.get_events(ti.ui.PRESS):
            action = None
            if event.key == ti.ui.LMB:
                x, y = self.window.get_cursor_pos()         # fractions, y up
                action = self.panel.button_at(x * self.width - self.renderer.view.width,
                                              (1.0 - y) * self.height)
            else:
                action = next((a for a, key, _ in BUTTONS if event.key == key), None) or next(
                    (a for a, key in ORBIT_KEYS if event.key == key), None)
            if action:
                self.press(action)
                done.append(action)
                self._panel_at = -1e9        # the readout says what the press did
        return done

    def _advance(self, *, seconds: float = 0.0, steps: int = 0) -> None:
        """``steps`` steps, or towards the clock moved on by ``seconds`` of simulated time in
        as many steps as the frame's budget allows (``behind`` says when it could not)."""
        from ..solver.simulation import InstabilityError
        if self.failure is not None:
            return
        try:
            if steps:
                self.sim.advance(max_steps=self.sim.steps + steps)
            if seconds > 0 and self.sim.time < self.cfg.run.end_time:
                end = self.cfg.run.end_time
                if self.sim.time > self.target_time + self.sim.last_dt:   # stepped ahead
                    self.target_time = self.sim.time
                self.target_time = min(self.target_time + seconds, end,
                                       self.sim.time + self.time_scale * MAX_LAG_S)
                room = max(FRAME_BUDGET_S - self.overhead_s, 0.2 * FRAME_BUDGET_S)
                cap = FIRST_STEPS if self.step_s is None else max(1, int(room / self.step_s))
                start, first = time.perf_counter(), self.sim.steps
                self.sim.advance(self.target_time, max_steps=first + cap)
                taken = self.sim.steps - first
                self.stepping_s = time.perf_counter() - start
                if taken:
                    cost = self.stepping_s / taken
                    self.step_s = cost if self.step_s is None else 0.5 * (self.step_s + cost)
                self.behind = self.sim.time < self.target_time - 1e-12
        except InstabilityError as err:
            self.failure = str(err)
            self.paused = True
            self.log(f"sandbox: {err} (reset to start again)")

    # ---------------------------------------------------------------- one frame
    def frame(self, wall_dt: float | None = None) -> None:
        """The clicks and keys since the last frame, then advance by the time scale (unless
        paused) within the frame's budget, draw, the sliders, show."""
        now = time.perf_counter()
        dt = (now - self.last_draw) if wall_dt is None else wall_dt
        self.last_draw = now
        if dt > 0:
            self.fps = 1.0 / dt if not self.fps else 0.8 * self.fps + 0.2 / dt
            if wall_dt is None:   # the last frame's drawing, widgets and showing: its rest
                rest = max(dt - self.stepping_s, 0.0)
                self.overhead_s = rest if not self.overhead_s else 0.5 * (self.overhead_s + rest)
        self.handle_events()
        self.stepping_s = 0.0
        if not self.paused:
            self._advance(seconds=self.time_scale * min(dt, 0.1))
        drawing = time.perf_counter()
        self.draw()
        self.overhead_s = max(self.overhead_s, time.perf_counter() - drawing)
        self.steps_per_s = 1.0 / self.step_s if self.step_s else 0.0
        self._widgets()
        self.frames += 1

    def status(self) -> list[str]:
        """The panel's readout."""
        lines = [f"t = {self.sim.time:.3f} s, {self.sim.steps} steps",
                 f"{self.fps:.0f} fps, {self.steps_per_s:.0f} steps/s",
                 "paused" if self.paused else f"time scale {self.time_scale:.2f}"]
        if self.behind and not self.paused:
            lines.append("behind the clock: the step is slow")
        if self.failure:
            lines.append("unstable: reset to start again")
        lines.append(f"colour: {self.color_by}")
        if self.cfg.dim == 3:
            lines.append(f"orbit [a] [d]: {self.azimuth:+.0f}°")
        if self.message:
            lines.append(self.message)
        return lines

    def draw(self) -> None:
        picture = self.renderer.render(self._snapshot())
        _to_canvas(np.ascontiguousarray(picture), self.image, 0)
        now = time.perf_counter()
        if self.paused != self._panel_paused or now - self._panel_at > PANEL_REFRESH_S:
            panel = self.panel.draw(self.status(), paused=self.paused)
            _to_canvas(panel, self.image, picture.shape[1])
            self._panel_at, self._panel_paused = now, self.paused
        _show_words(self.canvas, self.image)

    def _widgets(self) -> None:
        g = self.gui
        x0 = self.renderer.view.width / self.width
        top = self.panel.sliders_top / self.height
        with g.sub_window("constants", x0, top, PANEL_WIDTH / self.width, 1.0 - top) as w:
            for k in self.knobs:
                now = self.constant(k.param)
                value = w.slider_float(k.label, now, k.low, k.high)
                if value != now:
                    self.set_constant(k.param, value)
            self.time_scale = w.slider_float("time scale", self.time_scale,
                                             0.01, 2.0)

    def screenshot(self, path: str | Path) -> Path:
        """The scene now, at render.width (the window's picture is at most LIVE_WIDTH), as a
        PNG."""
        from . import save_png
        opts = replace(self.cfg.render, color_by=self.color_by)
        full = self._make_renderer(replace(self.cfg, render=opts), lambda *_: None)
        try:
            return save_png(full.render(self._snapshot()), path)
        finally:
            full.close()

    @property
    def running(self) -> bool:
        return self.window.running

    def show(self) -> None:
        self.window.show()


class _Panel:
    """The docked panel's picture: the readout at the top, the buttons under it (drawn once,
    their boxes kept for the clicks), and room for the sliders below."""

    def __init__(self, height: int):
        from .overlay import _font
        self.height = height
        self.size = 16
        self.font = _font(self.size)
        self.lines = 7                                     # readout lines kept room for
        top = 10 + self.lines * (self.size + 6)
        self.boxes = {action: (10, top + k * (BUTTON_HEIGHT + 6), PANEL_WIDTH - 10,
                               top + k * (BUTTON_HEIGHT + 6) + BUTTON_HEIGHT)
                      for k, (action, _, _) in enumerate(BUTTONS)}
        self.sliders_top = top + len(BUTTONS) * (BUTTON_HEIGHT + 6) + 6
        self._base = {paused: self._buttons(paused) for paused in (False, True)}

    def _buttons(self, paused: bool) -> np.ndarray:
        from PIL import Image, ImageDraw
        pic = Image.new("RGB", (PANEL_WIDTH, self.height), PANEL_COLOUR)
        d = ImageDraw.Draw(pic)
        for action, _, label in BUTTONS:
            box = self.boxes[action]
            on = action == "pause" and paused
            d.rectangle(box, fill=(66, 150, 250) if on else (200, 215, 235),
                        outline=(90, 110, 140))
            text = label.replace("pause / run", "run") if on else label.replace(
                "pause / run", "pause")
            d.text((box[0] + 10, (box[1] + box[3]) // 2), text, fill=(20, 20, 20),
                   font=self.font, anchor="lm")
        return np.asarray(pic)

    def button_at(self, x: float, y: float) -> str | None:
        """The button under the panel's pixel (x, y), if any."""
        return next((a for a, (x0, y0, x1, y1) in self.boxes.items()
                     if x0 <= x <= x1 and y0 <= y <= y1), None)

    def draw(self, lines: list[str], paused: bool) -> np.ndarray:
        from PIL import Image, ImageDraw
        base = self._base[paused]
        top = self.boxes[BUTTONS[0][0]][1]
        pic = Image.fromarray(base[:top].copy())
        d = ImageDraw.Draw(pic)
        for k, text in enumerate(lines[:self.lines]):
            d.text((10, 8 + k * (self.size + 6)), text, fill=(20, 20, 20), font=self.font)
        return np.concatenate([np.asarray(pic), base[top:]], axis=0)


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
