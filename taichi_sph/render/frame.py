"""One picture of a snapshot: colours, the view, the back-end's discs, then the overlays.

:class:`FrameRenderer` is what the video writer, ``taichi-sph render``, ``run --video`` and
the sandbox all call. The overlays (interface lines, clock, colour bar or legend) are drawn
with Pillow on the back-end's picture, so both back-ends give the same frame around the
particles.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config.schema import RenderConfig, SceneConfig
from ..validation.interfaces import STACK_GAP
from ..validation.plots import PLASTIC_STRAIN_FLOOR
from ..validation.interfaces import interfaces as extract_interfaces
from . import style
from .overlay import Overlay
from .raster import GGUIRaster, HeadlessRaster, ggui_status
from .snapshot import Snapshot


@dataclass(frozen=True)
class View:
    """World region [lo, hi] (m) onto a width × height picture, y up in the world."""
    lo: tuple[float, float]
    hi: tuple[float, float]
    width: int
    height: int

    @property
    def scale(self) -> float:        # px per m
        return min(self.width / (self.hi[0] - self.lo[0]), self.height / (self.hi[1] - self.lo[1]))

    def to_pixels(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = self.scale
        # centre the region in the picture when the aspects differ
        ox = 0.5 * (self.width - s * (self.hi[0] - self.lo[0]))
        oy = 0.5 * (self.height - s * (self.hi[1] - self.lo[1]))
        px = ox + (x[:, 0] - self.lo[0]) * s - 0.5
        py = self.height - oy - (x[:, 1] - self.lo[1]) * s - 0.5
        return px, py


def _even(n: float) -> int:
    return max(2 * int(round(n / 2.0)), 16)


def make_view(opts: RenderConfig, points: np.ndarray, dx: float) -> View:
    """The region of ``opts`` or, when unset, the bounding box of ``points`` with a margin of
    2Δx; the height follows the aspect when 0."""
    if tuple(opts.region_min) != tuple(opts.region_max):
        lo, hi = tuple(opts.region_min), tuple(opts.region_max)
    else:
        lo = tuple(points.min(axis=0) - 2.0 * dx)
        hi = tuple(points.max(axis=0) + 2.0 * dx)
    width = _even(opts.width)
    height = _even(opts.height if opts.height else width * (hi[1] - lo[1]) / (hi[0] - lo[0]))
    return View(lo, hi, width, height)


def default_range(cfg: SceneConfig) -> dict[str, tuple[float, float]]:
    """Physical colour bar ranges (in the shown units) for a scene: ρgH of its tallest body
    for the pressure (ρ the water's, or the soil's in a soil scene); for the vertical stress
    and sqrt(J2), with soil, the soil's geostatic ρ_s g H_s at the bottom of its tallest
    body (the sediment carries the larger stress); sqrt(2gH) for speed."""
    g = math.hypot(*cfg.numerics.gravity) or 9.81
    tallest = max((b.max[1] - b.min[1] for b in cfg.bodies), default=1.0)
    phase = cfg.materials.water or cfg.materials.soil
    rho = phase.density if phase is not None else 1000.0
    p_scale = rho * g * tallest * 1e-3              # kPa
    soil = [b.max[1] - b.min[1] for b in cfg.bodies if b.phase == "soil"]
    s_scale = (cfg.materials.soil.density * g * max(soil) * 1e-3
               if soil and cfg.materials.soil is not None else p_scale)
    return {"pressure": (0.0, p_scale), "vertical_stress": (-s_scale, 0.0),
            "speed": (0.0, math.sqrt(2.0 * g * tallest)),
            "sqrt_j2": (0.0, 0.5 * s_scale), "plastic_strain": (0.0, 1.0)}


def choose_backend(name: str, width: int, height: int, capacity: int, log=print):
    """The back-end ``name`` asks for; ``auto`` tries GGUI and falls back to headless,
    saying which it used and why."""
    if name == "headless":
        return HeadlessRaster(width, height, style.BACKGROUND)
    if name == "auto":
        ok, reason = ggui_status()
        if not ok:
            log(f"renderer: GGUI unavailable ({reason}); using the headless rasteriser")
            return HeadlessRaster(width, height, style.BACKGROUND)
    _ensure_taichi()
    raster = GGUIRaster(width, height, style.BACKGROUND, capacity)
    log("renderer: GGUI off-screen")
    return raster


def _ensure_taichi() -> None:
    import taichi as ti
    from taichi.lang import impl
    if impl.get_runtime().prog is None:      # a render of saved frames: no run has started it
        ti.init(arch=ti.cpu, log_level=ti.ERROR)


class FrameRenderer:
    """Draws snapshots of one scene: same view, colours and walls for every frame."""

    def __init__(self, cfg: SceneConfig, walls: np.ndarray, first: Snapshot, *, log=print,
                 backend: str | None = None):
        """``first`` fixes the view (with the walls); ``backend`` overrides render.backend."""
        self.cfg, self.opts = cfg, cfg.render
        self.dx = cfg.numerics.dx
        self.walls = walls if self.opts.walls else np.zeros((0, 2))
        # What the picture frames: the walls and the bodies, or the domain if there are no
        # walls to hold the water in view.
        points = (np.concatenate([walls, first.x]) if walls.size
                  else np.array([cfg.domain.min, cfg.domain.max], dtype=float))
        self.view = make_view(self.opts, points, self.dx)
        capacity = self.walls.shape[0] + first.count
        self.raster = choose_backend(backend or self.opts.backend, self.view.width,
                                     self.view.height, capacity, log)
        self.backend = self.raster.name
        # at least the back-end's cover of the lattice's pitch: no moiré on a still body
        pitch = self.dx * self.view.scale
        self.radius_px = max(self.opts.particle_radius * pitch,
                             self.raster.cover_radius(pitch), 0.5)
        self.field = None if self.opts.color_by == "phase" else style.FIELDS[self.opts.color_by]
        lo, hi = self.opts.range
        self.range = (lo, hi) if hi > lo else default_range(cfg).get(self.opts.color_by, (0, 1))
        self.log = self.opts.color_scale == "log" or (self.opts.color_scale == "auto"
                                                      and self.opts.color_by == "plastic_strain")
        if self.log and self.range[0] <= 0:      # decades from the soil plot's floor
            self.range = (PLASTIC_STRAIN_FLOOR, max(self.range[1], 10 * PLASTIC_STRAIN_FLOOR))
        self.clipped = (False, False)            # values below / above the range in the last frame
        self.lut = style.colour_lut(self.opts.colormap) if self.field else None
        self.wall_px = self.view.to_pixels(self.walls) if self.walls.size else None
        self.wall_rgb = np.tile(np.asarray(style.PALETTE["wall"], np.float32),
                                (self.walls.shape[0], 1))      # walls never change colour
        self.height_T = cfg.validation.reference_height
        self.g = math.hypot(*cfg.numerics.gravity)
        self.overlay = Overlay(self.view.width, self.view.height)
        # the scale bar in the bottom corner the first frame leaves emptier, off the flow
        px, py = self.view.to_pixels(first.x) if first.count else (np.zeros(0), np.zeros(0))
        low = py > 0.85 * self.view.height
        self.scale_right = bool(np.count_nonzero(low & (px < 0.25 * self.view.width))
                                > np.count_nonzero(low & (px > 0.75 * self.view.width)))
        # each probe where it reads (a sensor's face from position to position + extent)
        self.markers = [(p.name, np.stack(self.view.to_pixels(
            np.array([p.position, np.add(p.position, p.extent)], dtype=float)), axis=1))
            for p in cfg.probes]

    def colours(self, snap: Snapshot) -> np.ndarray:
        base = style.phase_colours(snap)
        if self.field is None:
            return base
        values = self.field.values(snap) * self.field.unit_scale
        finite = values[np.isfinite(values)]
        self.clipped = (bool((finite < self.range[0]).any()), bool((finite > self.range[1]).any()))
        return style.field_colours(values, self.lut, *self.range, base, log=self.log)

    def discs(self, snap: Snapshot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pixel centres and colours of what the back-end draws: the walls, then ``snap``."""
        px, py = self.view.to_pixels(snap.x)
        rgb = self.colours(snap)
        if self.wall_px is not None:
            wall_px = self.wall_px          # a lifted gate: the ghosts where they are now
            if snap.walls is not None and snap.walls.shape == self.walls.shape:
                wall_px = self.view.to_pixels(snap.walls)
            px = np.concatenate([wall_px[0], px])
            py = np.concatenate([wall_px[1], py])
            rgb = np.concatenate([self.wall_rgb, rgb])
        return px, py, rgb

    def overlays(self, image: np.ndarray, snap: Snapshot) -> np.ndarray:
        """The interface lines, clock and colour bar (or legend) over the back-end's picture."""
        lines = self.interface_lines(snap) if self.opts.interfaces else []
        clock = self.clock_text(snap.time) if self.opts.clock else None
        extra = {"scale": self.view.scale if self.opts.scale_bar else None,
                 "markers": self.markers if self.opts.markers else (),
                 "scale_right": self.scale_right}
        # every line drawn is named in the legend, beside the phases (or under the bar)
        named = [(style.INTERFACE_NAMES[key], colour) for key, colour in
                 style.INTERFACE_COLOURS.items() if any(c == colour for _, c in lines)]
        if self.field is not None:
            bar = (self.field.label, self.range, self.lut, self.log, self.clipped)
            return self.overlay.draw(image, lines, clock, colour_bar=bar, legend=named,
                                     **extra)
        return self.overlay.draw(image, lines, clock, legend=style.legend_entries(snap) + named,
                                 **extra)

    def render(self, snap: Snapshot) -> np.ndarray:
        """(H, W, 3) uint8 picture of ``snap``."""
        return self.overlays(self.raster.draw(*self.discs(snap), self.radius_px), snap)

    def interface_lines(self, snap: Snapshot) -> list[tuple[np.ndarray, tuple]]:
        """Pixel polylines of z1, z2, z3 (each split where a bin is empty)."""
        lo, hi = self.view.lo, self.view.hi
        found = extract_interfaces(snap.x, snap.phase, snap.arrays.get("erodible"), self.dx,
                                   (lo[0], hi[0]), max_gap=STACK_GAP * self.dx)
        out = []
        for key in ("z1", "z2", "z3"):
            z = found[key]
            if not np.isfinite(z).any():
                continue
            pts = np.stack([found["x"], z], axis=1)
            px, py = self.view.to_pixels(np.nan_to_num(pts))
            ok = np.isfinite(z)
            for run in np.split(np.arange(z.size), np.flatnonzero(np.diff(ok.astype(int))) + 1):
                if ok[run[0]] and run.size >= 2:
                    out.append((np.stack([px[run], py[run]], axis=1),
                                style.INTERFACE_COLOURS[key]))
        return out

    def clock_text(self, t: float) -> str:
        text = f"t = {t:.3f} s"
        if self.height_T > 0 and self.g > 0:     # T = t sqrt(g/H), the dam break's own time
            text += f",  T = {t * math.sqrt(self.g / self.height_T):.2f}"
        return text

    def close(self) -> None:
        self.raster.close()
