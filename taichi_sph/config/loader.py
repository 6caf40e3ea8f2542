"""Strict loading of scene configs: TOML -> frozen SceneConfig.

Two stages, both before Taichi starts:

1. structure: every table and key is matched against the dataclasses of
   ``schema``; unknown keys (with the nearest valid spelling), missing required
   keys and wrong types are errors;
2. meaning: positive spacing, bodies inside the domain, no overlaps, probes that
   exist, reference files that exist, and the like.

Each error names the dotted key, the value found and what was expected.
"""
from __future__ import annotations

import dataclasses
import difflib
import math
import re
import tomllib
import types
import typing
from pathlib import Path
from typing import Any, Iterable

from . import schema
from .schema import SceneConfig


# The numerics keys that tune the mirror ghosts (numerics.water_wall = "mirror_ghosts") only.
MIRROR_GHOST_KEYS = ("wall_normal",)


class ConfigError(ValueError):
    """A config is invalid: names the key, the value and what was expected."""

    def __init__(self, key: str, value: Any, expected: str, source: str | None = None):
        self.key, self.value, self.expected, self.source = key, value, expected, source
        where = f" in {source}" if source else ""
        shown = "(missing)" if value is _MISSING else repr(value)
        super().__init__(f"config error{where}: {key} = {shown}: expected {expected}")


_MISSING = object()


# ---------------------------------------------------------------- structure
def _type_name(tp) -> str:
    origin = typing.get_origin(tp)
    if origin is typing.Literal:
        return "one of " + ", ".join(repr(a) for a in typing.get_args(tp))
    if tp is float:
        return "a number"
    if tp is int:
        return "an integer"
    if tp is bool:
        return "true or false"
    if tp is str:
        return "a string"
    if origin is tuple:
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            inner = args[0]
            if dataclasses.is_dataclass(inner):
                return "an array of tables"
            return f"an array of {_type_name(inner)}s"
        return f"an array of {len(args)} numbers"
    if dataclasses.is_dataclass(tp):
        return "a table"
    return str(tp)


def _convert(tp, value, key: str, source: str | None):
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        inner = [a for a in typing.get_args(tp) if a is not type(None)]
        return _convert(inner[0], value, key, source)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ConfigError(key, value, "a table", source)
        return _from_dict(tp, value, key, source)
    if origin is typing.Literal:
        choices = typing.get_args(tp)
        if value not in choices:
            near = difflib.get_close_matches(str(value), [str(c) for c in choices], n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise ConfigError(key, value, _type_name(tp) + hint, source)
        return value
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, list):
            raise ConfigError(key, value, _type_name(tp), source)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, f"{key}[{i}]", source) for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(key, value, _type_name(tp), source)
        return tuple(_convert(a, v, f"{key}[{i}]", source) for i, (a, v) in enumerate(zip(args, value)))
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(key, value, "a number", source)
        if not math.isfinite(value):
            raise ConfigError(key, value, "a finite number", source)
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(key, value, "an integer", source)
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(key, value, "true or false", source)
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(key, value, "a string", source)
        return value
    raise TypeError(f"schema type {tp!r} of {key} is not handled")  # a bug in schema.py


def _from_dict(cls, data: dict, prefix: str, source: str | None):
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for name in data:
        if name not in fields:
            near = difflib.get_close_matches(name, list(fields), n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            valid = ", ".join(fields)
            raise ConfigError(_join(prefix, name), data[name],
                              f"no such key (valid keys: {valid}){hint}", source)
    kwargs = {}
    for name, f in fields.items():
        key = _join(prefix, name)
        if name in data:
            kwargs[name] = _convert(hints[name], data[name], key, source)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise ConfigError(key, _MISSING, f"{_type_name(hints[name])}: {f.metadata['doc']}",
                              source)
    return cls(**kwargs)


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


# ---------------------------------------------------------------- overrides
def parse_override(text: str) -> tuple[list[str], Any]:
    """Parse ``a.b.c=VALUE`` (``bodies[0].max`` is ``bodies.0.max``, as errors spell it);
    VALUE is a TOML value, or a bare string if it is not one."""
    if "=" not in text:
        raise ConfigError(text, _MISSING, "KEY=VALUE with a dotted key, e.g. run.end_time=0.5")
    key, raw = text.split("=", 1)
    key = re.sub(r"\[(\d+)\]", r".\1", key.strip())     # bodies[0].max == bodies.0.max
    if not key or any(not part for part in key.split(".")):
        raise ConfigError(key, raw, "a dotted key such as run.end_time")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key.split("."), value


def apply_overrides(raw: dict, overrides: Iterable[str]) -> dict:
    """Set dotted keys in the raw TOML dict; a numeric part indexes an array of tables."""
    for text in overrides:
        parts, value = parse_override(text)
        node: Any = raw
        for depth, part in enumerate(parts[:-1]):
            here = ".".join(parts[: depth + 1])
            if isinstance(node, list):
                if not part.isdigit() or int(part) >= len(node):
                    raise ConfigError(here, _MISSING, f"an index below {len(node)} into the array")
                node = node[int(part)]
            else:
                node = node.setdefault(part, {})
            if not isinstance(node, (dict, list)):
                raise ConfigError(here, node, "a table to set a key in")
        last = parts[-1]
        if isinstance(node, list):
            if not last.isdigit() or int(last) >= len(node):
                raise ConfigError(".".join(parts), value, f"an index below {len(node)}")
            node[int(last)] = value
        else:
            node[last] = value
    return raw


# ---------------------------------------------------------------- meaning
def _require(cond: bool, key: str, value, expected: str, source):
    if not cond:
        raise ConfigError(key, value, expected, source)


def _box_ok(lo, hi) -> bool:
    return lo[0] < hi[0] and lo[1] < hi[1]


def _inside(lo, hi, outer_lo, outer_hi, tol=1e-12) -> bool:
    return all(outer_lo[k] - tol <= lo[k] and hi[k] <= outer_hi[k] + tol for k in range(2))


def _overlap(a_lo, a_hi, b_lo, b_hi, tol=1e-12) -> bool:
    return all(a_lo[k] < b_hi[k] - tol and b_lo[k] < a_hi[k] - tol for k in range(2))


def wall_layers(cfg: SceneConfig) -> int:
    """Ghost layers: as configured, or enough to fill the kernel support 2h."""
    if cfg.tank is not None and cfg.tank.layers > 0:
        return cfg.tank.layers
    return math.ceil(2.0 * cfg.numerics.h_over_dx - 1e-9)


def tank_wall_boxes(cfg: SceneConfig) -> list[tuple[str, tuple, tuple]]:
    """The solid boxes (name, min, max) behind the tank's faces: floor, left, right, lid."""
    if cfg.tank is None:
        return []
    t = cfg.tank
    d = wall_layers(cfg) * cfg.numerics.dx
    (x0, y0), (x1, y1) = t.min, t.max
    boxes = [("tank.floor", (x0 - d, y0 - d), (x1 + d, y0)),
             ("tank.left", (x0 - d, y0), (x0, y1)),
             ("tank.right", (x1, y0), (x1 + d, y1))]
    if t.lid:
        boxes.append(("tank.lid", (x0 - d, y1), (x1 + d, y1 + d)))
    return boxes


def inflow_layers(cfg: SceneConfig, inflow) -> int:
    """Lattice layers of an inflow's buffer: as configured, or enough to fill the support."""
    return inflow.layers or math.ceil(2.0 * cfg.numerics.h_over_dx - 1e-9)


def inflow_frame(inflow) -> tuple[tuple[float, float], tuple[float, float]]:
    """The jet's unit direction and the unit vector across it (the direction turned by 90°)."""
    a = math.radians(inflow.angle)
    return (math.cos(a), math.sin(a)), (-math.sin(a), math.cos(a))


def inflow_buffer_corners(cfg: SceneConfig, inflow) -> list[tuple[float, float]]:
    """The four corners of an inflow's buffer: the exit's ends and those one buffer length
    (layers · Δx) back along the jet."""
    (dx_, dy_), (px, py) = inflow_frame(inflow)
    back = inflow_layers(cfg, inflow) * cfg.numerics.dx
    half = 0.5 * inflow.width
    x0, y0 = inflow.position
    return [(x0 + s * half * px - b * dx_, y0 + s * half * py - b * dy_)
            for s in (-1, 1) for b in (0.0, back)]


def wall_boxes(cfg: SceneConfig) -> list[tuple[str, tuple, tuple]]:
    """Every solid box the scene fills with ghosts: the tank's, then the [[walls]]."""
    return tank_wall_boxes(cfg) + [(f"walls.{w.name}", w.min, w.max) for w in cfg.walls]


def face_into_wall(cfg: SceneConfig, probe) -> tuple[float, float] | None:
    """The unit normal into the wall behind a probe's face (position to position +
    extent), or None when the face does not lie on a wall's face: a quarter spacing to
    one side of it must be solid and to the other side not, along all of it."""
    length = math.hypot(*probe.extent)
    t = (probe.extent[0] / length, probe.extent[1] / length)
    boxes = wall_boxes(cfg)
    step = 0.25 * cfg.numerics.dx

    def solid(x, y):
        return any(lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1] for _, lo, hi in boxes)

    points = [(probe.position[0] + probe.extent[0] * f, probe.position[1] + probe.extent[1] * f)
              for f in (0.1, 0.5, 0.9)]
    for n in ((t[1], -t[0]), (-t[1], t[0])):
        if all(solid(x + step * n[0], y + step * n[1]) and not solid(x - step * n[0], y - step * n[1])
               for x, y in points):
            return n
    return None


def check_meaning(cfg: SceneConfig, source: str | None = None) -> None:
    """Checks that need more than one key: signs, ranges, geometry, cross references."""
    r, n = cfg.run, cfg.numerics
    _require(re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", cfg.case.name) is not None, "case.name",
             cfg.case.name, "a name of letters, digits, '_', '-' or '.' (it names run folders)",
             source)
    _require(r.end_time > 0, "run.end_time", r.end_time, "a positive time in s", source)
    for name in ("output_interval", "series_interval", "probe_interval"):
        v = getattr(r, name)
        _require(v >= 0, f"run.{name}", v, "a time interval ≥ 0 in s", source)
    _require(r.max_steps >= 0, "run.max_steps", r.max_steps, "an integer ≥ 0", source)
    _require(r.max_energy_rise >= 0, "run.max_energy_rise", r.max_energy_rise,
             "a fraction of the initial energy ≥ 0 (0: no check)", source)
    _require(r.cpu_threads >= 0, "run.cpu_threads", r.cpu_threads, "an integer ≥ 0", source)
    _require(r.max_memory_GiB >= 0, "run.max_memory_GiB", r.max_memory_GiB,
             "a memory in GiB ≥ 0 (0: 80% of this machine's)", source)
    _require(not (r.arch == "vulkan" and r.precision == "f64"), "run.precision", r.precision,
             "f32 on the vulkan backend (it has no f64)", source)
    _require(n.dx > 0, "numerics.dx", n.dx, "a positive particle spacing in m", source)
    _require(0.5 <= n.h_over_dx <= 3.0, "numerics.h_over_dx", n.h_over_dx,
             "a ratio h/Δx between 0.5 and 3 (MODEL.md uses 1.2)", source)
    for name in ("cfl", "force_cfl", "viscous_cfl"):
        v = getattr(n, name)
        _require(0 < v <= 1.0, f"numerics.{name}", v, "a coefficient in (0, 1]", source)
    _require(n.delta >= 0, "numerics.delta", n.delta, "δ ≥ 0 (0.1 in the paper)", source)
    _require(0 <= n.shifting_coefficient <= 20, "numerics.shifting_coefficient",
             n.shifting_coefficient, "A in [0, 20] (Sun et al. 2017: 4)", source)
    _require(0 <= n.shifting_anti_clustering <= 1, "numerics.shifting_anti_clustering",
             n.shifting_anti_clustering, "R in [0, 1] (Sun et al. 2017: 0.2)", source)
    _require(math.hypot(*n.gravity) < 1e3, "numerics.gravity", n.gravity,
             "a body force below 1000 m/s²", source)
    _require(0 <= n.initial_jitter < 0.5, "numerics.initial_jitter", n.initial_jitter,
             "a fraction of Δx in [0, 0.5) (a particle stays in its lattice cell)", source)
    _require(n.jitter_seed >= 0, "numerics.jitter_seed", n.jitter_seed, "an integer ≥ 0",
             source)
    _require(0 <= n.soil_wall_repulsion <= 10, "numerics.soil_wall_repulsion",
             n.soil_wall_repulsion, "D/c_s0² in [0, 10] (0: no repulsive wall force)", source)
    _require(0 <= n.soil_density_diffusion <= 1, "numerics.soil_density_diffusion",
             n.soil_density_diffusion, "δ in [0, 1] (0: no density diffusion in the soil)",
             source)
    if n.water_wall == "adami2012":        # the mirror ghosts' own options, not the dummies'
        defaults = schema.NumericsConfig(dx=n.dx)
        for name in MIRROR_GHOST_KEYS:
            _require(getattr(n, name) == getattr(defaults, name), f"numerics.{name}",
                     getattr(n, name), f"{getattr(defaults, name)!r} (the key applies to "
                     "numerics.water_wall = \"mirror_ghosts\" only)", source)
    from ..scene.budget import check_counts     # the scene's size, before any geometry
    check_counts(cfg, source)                     # divides by Δx

    w = cfg.materials.water
    # the phases present: the bodies', and water wherever an inflow injects it
    phases = {b.phase for b in cfg.bodies} | ({"water"} if cfg.inflows else set())
    if "water" in phases:
        _require(w is not None, "materials.water", None,
                 "a [materials.water] table: the scene has water bodies", source)
    if w is not None:
        _require(w.density > 0, "materials.water.density", w.density, "a density > 0 in kg/m³", source)
        _require(w.dynamic_viscosity >= 0, "materials.water.dynamic_viscosity", w.dynamic_viscosity,
                 "a dynamic viscosity ≥ 0 in Pa·s", source)
        _require(w.sound_speed >= 0, "materials.water.sound_speed", w.sound_speed,
                 "a speed ≥ 0 in m/s (0 derives it from E9)", source)
        _require(w.max_speed >= 0, "materials.water.max_speed", w.max_speed,
                 "a speed ≥ 0 in m/s", source)
        for name in ("artificial_alpha", "artificial_beta"):
            v = getattr(w, name)
            _require(v >= 0, f"materials.water.{name}", v, "a coefficient ≥ 0", source)

    _check_soil(cfg, phases, source)
    _require(n.zeta >= 0, "numerics.zeta", n.zeta, "ζ ≥ 0 (0.1 in the paper)", source)

    dom = cfg.domain
    _require(_box_ok(dom.min, dom.max), "domain.max", dom.max,
             f"a corner above and right of domain.min = {list(dom.min)}", source)

    solids: list[tuple[str, tuple, tuple]] = []
    if cfg.tank is not None:
        t = cfg.tank
        _require(_box_ok(t.min, t.max), "tank.max", t.max,
                 f"a corner above and right of tank.min = {list(t.min)}", source)
        _require(t.layers >= 0, "tank.layers", t.layers, "an integer ≥ 0", source)
        solids += tank_wall_boxes(cfg)
    for i, wc in enumerate(cfg.walls):
        _require(_box_ok(wc.min, wc.max), f"walls[{i}].max", wc.max,
                 f"a corner above and right of walls[{i}].min = {list(wc.min)}", source)
        solids.append((f"walls[{i}] ({wc.name})", wc.min, wc.max))
        _require(wc.lift_speed >= 0 and math.isfinite(wc.lift_speed), f"walls[{i}].lift_speed",
                 wc.lift_speed, "a speed ≥ 0 in m/s (0: a fixed wall)", source)
        _require(wc.lift_height >= 0, f"walls[{i}].lift_height", wc.lift_height,
                 "a height ≥ 0 in m (0: until the box's bottom reaches the domain's top)",
                 source)
        _require(wc.lift_height == 0 or wc.lift_speed > 0, f"walls[{i}].lift_height",
                 wc.lift_height, "0 for a fixed wall (lift_speed = 0): only a lifted box rises",
                 source)
    # Ghost layers may reach past the domain (their depth follows Δx): the neighbour grid
    # covers them anyway, and the domain only bounds where water may go.

    _require(len(cfg.bodies) > 0 or len(cfg.inflows) > 0, "bodies", [],
             "at least one [[bodies]] or [[inflows]] table", source)
    _require(r.max_particles >= 0, "run.max_particles", r.max_particles,
             "an integer ≥ 0 (0: room for everything the inflows inject)", source)
    _unique([f.name for f in cfg.inflows], "inflows", source)
    for i, f in enumerate(cfg.inflows):
        key = f"inflows[{i}]"
        _require(cfg.materials.water is not None, f"{key}", f.name,
                 "a [materials.water] table: an inflow injects water", source)
        _require(math.isfinite(f.speed) and f.speed > 0, f"{key}.speed", f.speed,
                 "a jet speed > 0 in m/s", source)
        _require(f.width >= n.dx * (1 - 1e-9), f"{key}.width", f.width,
                 f"a width of at least one spacing, numerics.dx = {n.dx} m", source)
        _require(math.isfinite(f.angle), f"{key}.angle", f.angle, "an angle in degrees", source)
        _require(f.layers >= 0, f"{key}.layers", f.layers,
                 "an integer ≥ 0 (0: enough to fill the kernel support)", source)
        _require(_inside(f.position, f.position, dom.min, dom.max), f"{key}.position",
                 f.position, "the exit's centre inside the domain", source)
        corners = inflow_buffer_corners(cfg, f)
        _require(all(_inside(c, c, dom.min, dom.max) for c in corners), f"{key}.position",
                 f.position, "a nozzle whose buffer (width × layers·Δx behind the exit, "
                 f"corners {[[round(v, 6) for v in c] for c in corners]}) lies inside the domain",
                 source)
    _unique([b.name for b in cfg.bodies], "bodies", source)
    porous = cfg.materials.soil is not None and cfg.materials.soil.skeleton == "rigid_porous"
    _unique([wc.name for wc in cfg.walls], "walls", source)
    for i, b in enumerate(cfg.bodies):
        key = f"bodies[{i}]"
        _require(_box_ok(b.min, b.max), f"{key}.max", b.max,
                 f"a corner above and right of {key}.min = {list(b.min)}", source)
        _require(b.max[0] - b.min[0] >= n.dx - 1e-12 and b.max[1] - b.min[1] >= n.dx - 1e-12,
                 f"{key}.max", b.max, f"a body at least one spacing Δx = {n.dx} wide and tall",
                 source)
        _require(_inside(b.min, b.max, dom.min, dom.max), key, [list(b.min), list(b.max)],
                 f"a body inside the domain {list(dom.min)}–{list(dom.max)}", source)
        for name, lo, hi in solids:
            _require(not _overlap(b.min, b.max, lo, hi), key, [list(b.min), list(b.max)],
                     f"a body clear of the wall {name} {list(lo)}–{list(hi)}", source)
        for j, other in enumerate(cfg.bodies[:i]):
            if porous and {b.phase, other.phase} == {"water", "soil"}:
                continue                  # water fills the pores of a rigid porous skeleton
            _require(not _overlap(b.min, b.max, other.min, other.max), key,
                     [list(b.min), list(b.max)],
                     f"a body clear of bodies[{j}] ({other.name}) "
                     f"{list(other.min)}–{list(other.max)}", source)

    _unique([p.name for p in cfg.probes], "probes", source)
    has_water = "water" in phases or bool(cfg.inflows)
    for i, p in enumerate(cfg.probes):
        if p.reads_soil:
            _require("soil" in phases, f"probes[{i}].quantity", p.quantity,
                     "\"pressure\" or \"wall_force\": the scene has no soil", source)
            _require(p.extent == (0.0, 0.0), f"probes[{i}].extent", list(p.extent),
                     "[0, 0]: a soil_vertical_stress probe reads one point", source)
        else:
            _require(has_water, f"probes[{i}].quantity", p.quantity,
                     "\"soil_vertical_stress\": the scene has no water, whose pressure "
                     f"\"{p.quantity}\" reads", source)
        _require(_inside(p.position, p.position, dom.min, dom.max), f"probes[{i}].position",
                 p.position, "a point inside the domain", source)
        _require(p.samples >= 1, f"probes[{i}].samples", p.samples, "an integer ≥ 1", source)
        far = tuple(p.position[k] + p.extent[k] for k in range(2))
        _require(_inside(far, far, dom.min, dom.max), f"probes[{i}].extent", p.extent,
                 "a face whose far end, position + extent, is inside the domain", source)
        if p.quantity == "wall_force":
            _require(math.hypot(*p.extent) >= cfg.numerics.dx * (1 - 1e-9), f"probes[{i}].extent",
                     p.extent, "for quantity = \"wall_force\", a face on a wall at least one "
                     f"particle spacing long (numerics.dx = {cfg.numerics.dx})", source)
            _require(face_into_wall(cfg, p) is not None, f"probes[{i}].position",
                     p.position, "for quantity = \"wall_force\", a face (position to position "
                     "+ extent) lying on the face of a wall, with the solid on one side", source)
        if p.quantity != "pressure":
            _require(p.interpolation == "shepard", f"probes[{i}].interpolation",
                     p.interpolation, "the default: interpolation applies to quantity = "
                     "\"pressure\" only", source)
    _check_validation(cfg, source)
    _check_render(cfg, source)


def _check_soil(cfg: SceneConfig, phases: set, source) -> None:
    s = cfg.materials.soil
    if "soil" in phases:
        _require(s is not None, "materials.soil", None,
                 "a [materials.soil] table: the scene has soil bodies", source)
    if s is None:
        return
    key = "materials.soil"
    _require(s.density > 0, f"{key}.density", s.density, "a density > 0 in kg/m³", source)
    _require(s.youngs_modulus > 0, f"{key}.youngs_modulus", s.youngs_modulus,
             "a Young's modulus > 0 in Pa", source)
    _require(0 <= s.poisson_ratio < 0.5, f"{key}.poisson_ratio", s.poisson_ratio,
             "a Poisson's ratio in [0, 0.5) (at 0.5 the bulk modulus is infinite)", source)
    _require(0 <= s.friction_angle < 90, f"{key}.friction_angle", s.friction_angle,
             "a friction angle in degrees, in [0, 90)", source)
    _require(s.cohesion >= 0, f"{key}.cohesion", s.cohesion, "a cohesion ≥ 0 in Pa", source)
    _require(s.friction_angle > 0 or s.cohesion > 0, f"{key}.cohesion", s.cohesion,
             "a cohesion > 0 when friction_angle = 0: with neither the soil has no strength",
             source)
    _require(0 <= s.dilatancy_angle <= s.friction_angle, f"{key}.dilatancy_angle",
             s.dilatancy_angle, f"an angle in degrees in [0, friction_angle = {s.friction_angle}]",
             source)
    for name in ("artificial_alpha", "artificial_beta"):
        v = getattr(s, name)
        _require(v >= 0, f"{key}.{name}", v, "a coefficient ≥ 0", source)
    if "soil" in phases and "water" in phases:
        _require(0 < s.porosity < 1, f"{key}.porosity", s.porosity,
                 "a porosity n in (0, 1): the scene couples water and soil (seepage, E28)",
                 source)
        _require(s.permeability > 0, f"{key}.permeability", s.permeability,
                 "a permeability k > 0 in m/s: the scene couples water and soil (seepage, E28)",
                 source)
    _require(0 <= s.porosity < 1, f"{key}.porosity", s.porosity, "a porosity n in [0, 1)",
             source)
    _require(s.permeability >= 0, f"{key}.permeability", s.permeability,
             "a permeability k ≥ 0 in m/s", source)


def _check_render(cfg: SceneConfig, source) -> None:
    v = cfg.render
    _require(16 <= v.width <= 8192, "render.width", v.width, "a width of 16 to 8192 px", source)
    _require(v.height == 0 or 16 <= v.height <= 8192, "render.height", v.height,
             "0 (follow the region's aspect) or a height of 16 to 8192 px", source)
    _require(0 < v.fps <= 240, "render.fps", v.fps, "frames per second in (0, 240]", source)
    _require(v.frame_interval >= 0, "render.frame_interval", v.frame_interval,
             "a time interval ≥ 0 in s (0 takes run.output_interval)", source)
    _require(v.range[1] >= v.range[0], "render.range", list(v.range),
             "[low, high] with high ≥ low ([0, 0] for the default)", source)
    if tuple(v.region_min) != tuple(v.region_max):
        _require(_box_ok(v.region_min, v.region_max), "render.region_max", list(v.region_max),
                 f"a corner above and right of render.region_min = {list(v.region_min)}", source)
    _require(0 < v.particle_radius <= 5, "render.particle_radius", v.particle_radius,
             "a radius in Δx, in (0, 5]", source)
    _require(16 <= v.gif_width <= 4096, "render.gif_width", v.gif_width,
             "a width of 16 to 4096 px", source)
    phases = {b.phase for b in cfg.bodies}
    if v.color_by in ("sqrt_j2", "plastic_strain"):
        _require("soil" in phases, "render.color_by", v.color_by,
                 "a field the scene has: sqrt_j2 and plastic_strain need soil bodies; this "
                 "scene has " + ", ".join(sorted(phases)), source)


def _check_validation(cfg: SceneConfig, source) -> None:
    from ..validation.reference import reference_path  # no taichi there either

    v = cfg.validation
    probe_names = [p.name for p in cfg.probes if not p.reads_soil]
    if v.probes:
        _require(v.reference_height > 0, "validation.reference_height", v.reference_height,
                 "the normalisation height H > 0 in m when probes are compared", source)
    _require(v.pressure_filter_T >= 0, "validation.pressure_filter_T", v.pressure_filter_T,
             "a filter width ≥ 0 (0 compares the raw record)", source)
    for i, pr in enumerate(v.probes):
        _require(pr.probe in probe_names, f"validation.probes[{i}].probe", pr.probe,
                 f"one of the probes that read water: {probe_names}", source)
        _check_reference(pr.reference, f"validation.probes[{i}].reference", source, reference_path)
        if pr.column:
            header = _reference_header(reference_path(pr.reference))
            _require(pr.column in header, f"validation.probes[{i}].column", pr.column,
                     f"a column of {pr.reference}: {header}", source)
    keys = [pr.key for pr in v.probes]
    for i, pr in enumerate(v.probes):
        _require(keys.count(pr.key) == 1, f"validation.probes[{i}].name", pr.name,
                 f"a name no other comparison has ({pr.key!r} is taken twice: name the "
                 "second comparison of a probe)", source)
        _require(pr.rmse_interval[1] > pr.rmse_interval[0], f"validation.probes[{i}].rmse_interval",
                 list(pr.rmse_interval), "[T_start, T_end] with T_end > T_start", source)
    for i, fr in enumerate(v.front_records):
        key = f"validation.front_records[{i}]"
        _require(v.reference_height > 0, "validation.reference_height", v.reference_height,
                 "the normalisation height H > 0 in m when fronts are compared", source)
        _check_reference(fr.reference, f"{key}.reference", source, reference_path)
        if fr.column:
            header = _reference_header(reference_path(fr.reference))
            _require(fr.column in header, f"{key}.column", fr.column,
                     f"a column of {fr.reference}: {header}", source)
        _require(fr.interval[1] > fr.interval[0], f"{key}.interval", list(fr.interval),
                 "[T_start, T_end] with T_end > T_start", source)
    if v.front is not None:
        _require(v.front.column_width > 0, "validation.front.column_width", v.front.column_width,
                 "a column width a > 0 in m", source)
        _require(v.front.gate_time_shift_T >= 0, "validation.front.gate_time_shift_T",
                 v.front.gate_time_shift_T, "a delay ≥ 0 in units of sqrt(a/2g)", source)
        for i, ref in enumerate(v.front.references):
            _check_reference(ref, f"validation.front.references[{i}]", source, reference_path)
    phases = {b.phase for b in cfg.bodies}
    if v.geostatic is not None:
        g = v.geostatic
        _require("soil" in phases, "validation.geostatic", "(table)",
                 "a scene with soil bodies", source)
        _require(g.depth > 0, "validation.geostatic.depth", g.depth, "a layer thickness > 0 in m",
                 source)
        _require(g.wall_margin >= 0, "validation.geostatic.wall_margin", g.wall_margin,
                 "a distance ≥ 0 in m", source)
        _require(g.skip_top_layers >= 0, "validation.geostatic.skip_top_layers",
                 g.skip_top_layers, "an integer ≥ 0", source)
    if v.interfaces is not None:
        it = v.interfaces
        _require(len(it.times) > 0 and all(0 <= t <= cfg.run.end_time for t in it.times),
                 "validation.interfaces.times", list(it.times),
                 f"one or more times in [0, run.end_time = {cfg.run.end_time}] s", source)
        _require(it.bin_width >= 0, "validation.interfaces.bin_width", it.bin_width,
                 "a width ≥ 0 in m (0 takes Δx)", source)
        _require(cfg.domain.min[0] <= it.gate_x <= cfg.domain.max[0],
                 "validation.interfaces.gate_x", it.gate_x,
                 f"an x inside the domain, {cfg.domain.min[0]}–{cfg.domain.max[0]} m", source)
        for i, ref in enumerate(it.references):
            key = f"validation.interfaces.references[{i}]"
            _require(any(abs(ref.time - t) < 1e-9 for t in it.times), f"{key}.time", ref.time,
                     f"one of validation.interfaces.times = {list(it.times)}", source)
            _check_reference(ref.file, f"{key}.file", source, reference_path)
    if v.darcy is not None:
        soil = cfg.materials.soil
        _require("water" in phases and "soil" in phases and soil is not None
                 and soil.skeleton == "rigid_porous", "validation.darcy", "(table)",
                 "a scene of water and soil with materials.soil.skeleton = \"rigid_porous\"",
                 source)
        _require(0 <= v.darcy.settle_time < cfg.run.end_time, "validation.darcy.settle_time",
                 v.darcy.settle_time, f"a time in [0, run.end_time = {cfg.run.end_time}) s",
                 source)
        _require(v.darcy.margin >= 0, "validation.darcy.margin", v.darcy.margin,
                 "a distance ≥ 0 in m (0: two h)", source)
    if v.scour is not None:
        _require("soil" in phases, "validation.scour", "(table)", "a scene with soil bodies",
                 source)
        _require(v.scour.axis_x != 0.0 or len(cfg.inflows) > 0, "validation.scour.axis_x",
                 v.scour.axis_x, "the x of the jet's axis at the bed: the scene has no inflow "
                 "to take it from", source)
        _require(0 < v.scour.stress_fraction < 1, "validation.scour.stress_fraction",
                 v.scour.stress_fraction, "a fraction in (0, 1)", source)
    for name in schema.FRAME_CHECKS:
        if getattr(v, name) is not None:
            _require(cfg.run.output_interval > 0, "run.output_interval", cfg.run.output_interval,
                     f"an interval > 0: validation.{name} reads the run's frames", source)
    if v.soil_collapse is not None:
        sc = v.soil_collapse
        _require("soil" in phases, "validation.soil_collapse", "(table)",
                 "a scene with soil bodies", source)
        _check_reference(sc.surface, "validation.soil_collapse.surface", source, reference_path)
        _check_reference(sc.failure_line, "validation.soil_collapse.failure_line", source,
                         reference_path)
        _require(sc.plastic_strain_threshold > 0,
                 "validation.soil_collapse.plastic_strain_threshold",
                 sc.plastic_strain_threshold, "a plastic strain > 0", source)
    if v.hydrostatic is not None:
        _require(v.hydrostatic.depth > 0, "validation.hydrostatic.depth", v.hydrostatic.depth,
                 "a water depth > 0 in m", source)
        _require(v.hydrostatic.skip_top_layers >= 0, "validation.hydrostatic.skip_top_layers",
                 v.hydrostatic.skip_top_layers, "an integer ≥ 0", source)


def _reference_header(path) -> list[str]:
    """The column names of a reference CSV's header line."""
    from ..io.run_folder import RunFolderError, read_text
    try:
        text = read_text(path)
    except RunFolderError as err:
        raise ConfigError("(reference file)", str(path), f"a readable CSV ({err.reason})") from None
    return [name.strip() for name in (text.splitlines() or [""])[0].split(",")]


def _check_reference(rel: str, key: str, source, reference_path) -> None:
    try:
        reference_path(rel)
    except FileNotFoundError as err:
        raise ConfigError(key, rel, f"a file inside taichi_sph/reference/ ({err})", source) from None


def _unique(names: list[str], key: str, source) -> None:
    seen = set()
    for i, name in enumerate(names):
        _require(name not in seen, f"{key}[{i}].name", name, f"a name not used by another of {key}",
                 source)
        seen.add(name)


# ---------------------------------------------------------------- entry points
def config_from_dict(raw: dict, source: str | None = None) -> SceneConfig:
    """Build and check a SceneConfig from a plain dict (as tomllib returns)."""
    cfg = _from_dict(SceneConfig, raw, "", source)
    check_meaning(cfg, source)
    return cfg


def load_config(path: str | Path, overrides: Iterable[str] = ()) -> SceneConfig:
    """Read a TOML scene (with the config it ``extends``, if any), apply ``--set``
    overrides, and check it all. An error names the file that holds the key it is about:
    this one, the base it extends, or ``--set``."""
    path = Path(path)
    layers = _read_chain(path, [])                  # this file first, then its bases
    raw = _merged_chain(layers)
    overrides = list(overrides)
    apply_overrides(raw, overrides)
    try:
        return config_from_dict(raw, source=path.name)
    except ConfigError as err:
        where = _key_source(err.key, [p.name for p, _ in layers], [d for _, d in layers],
                            [parse_override(text)[0] for text in overrides])
        if where == "--set":
            where = f"{path.name} --set"
        if where is None or where == err.source:
            raise
        raise ConfigError(err.key, err.value, err.expected, where) from None


def raw_config(path: str | Path) -> dict:
    """A config's TOML with the configs it extends merged in, unchecked."""
    return _merged_chain(_read_chain(Path(path), []))


def _merged_chain(layers: list[tuple[Path, dict]]) -> dict:
    raw: dict = {}
    for _, data in reversed(layers):
        raw = _merged(raw, data)
    return raw


def _key_source(key: str, names: list[str], layers: list[dict],
                overridden: list[list[str]]) -> str | None:
    """Where the dotted ``key`` (indices such as ``bodies[2].min`` name the array that
    holds it) is set: "--set" if an override sets it or a table above or below it, else the
    first of the files (``names``, their raw TOML ``layers``, this one first) that sets it;
    None if none does."""
    parts = [p for p in re.split(r"[.\[\]]", key) if p]
    for set_parts in overridden:
        n = min(len(parts), len(set_parts))
        if parts[:n] == set_parts[:n]:
            return "--set"   # resolved by load_config
    for name, data in zip(names, layers):
        node = data
        for part in parts:
            if isinstance(node, dict) and part in node:
                node = node[part]
            elif isinstance(node, list) and part.isdigit():
                break                                # an array is replaced whole: it's here
            else:
                node = None
                break
        if node is not None:
            return name
    return None


def _read_toml(path: Path, key: str) -> dict:
    """One TOML file as a dict, or ConfigError naming it (missing, not UTF-8 with the byte's
    offset, not TOML)."""
    from ..io.run_folder import RunFolderError, read_text
    if not path.is_file():
        raise ConfigError(key, str(path), "an existing TOML file")
    try:
        text = read_text(path)
    except RunFolderError as err:
        raise ConfigError(key, str(path), f"a readable UTF-8 TOML file ({err.reason})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError("(file)", str(path), f"valid TOML: {err}") from None


def _read_chain(path: Path, chain: list[Path]) -> list[tuple[Path, dict]]:
    """A TOML file and the configs it ``extends``, each as (path, dict), this one first. A
    top-level ``extends = "other.toml"`` (a path relative to this file) starts from that
    config: this file's tables are merged into it key by key, and any other value, arrays
    of tables included, replaces the base's."""
    raw = _read_toml(path, f"extends (in {chain[-1].name})" if chain else "CONFIG")
    base = raw.pop("extends", None)
    if base is None:
        return [(path, raw)]
    if not isinstance(base, str):
        raise ConfigError("extends", base, "a path to the TOML config this one builds on",
                          path.name)
    here = path.resolve()
    target = (here.parent / base).resolve()
    if target in chain + [here]:
        raise ConfigError("extends", base, "a config that does not extend this one again "
                          f"(the chain: {' -> '.join(p.name for p in chain + [here, target])})",
                          path.name)
    return [(path, raw)] + _read_chain(target, chain + [here])


def _merged(base: dict, top: dict) -> dict:
    out = dict(base)
    for key, value in top.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merged(out[key], value)
        else:
            out[key] = value
    return out


def config_to_dict(cfg) -> dict:
    """The resolved config as plain TOML-ready data (tuples as lists, unset tables left out)."""
    out = {}
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        if value is None:
            continue
        out[f.name] = _plain(value)
    return out


def _plain(value):
    if dataclasses.is_dataclass(value):
        return config_to_dict(value)
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


__all__ = ["ConfigError", "load_config", "config_from_dict", "config_to_dict", "apply_overrides",
           "parse_override", "check_meaning", "tank_wall_boxes", "wall_layers", "schema"]
