"""The Python API: a scene from a config file or a dict, stepped in memory.

    import taichi_sph as ts
    sim = ts.Simulation.from_config("configs/dam_break.toml", set={"numerics.dx": 0.03})
    sim.run(until=0.5)
    water = sim.water_state()          # {"x": (N, 2), "v", "rho", "p", ...} in m, m/s, kg/m³, Pa

``ts.Scene`` is a checked config (``Scene.from_file``, ``Scene.from_dict``, ``with_values``)
and what it would run (``describe``) without Taichi; ``ts.Simulation(scene)`` starts Taichi
on the scene's backend and builds the solver. ``ts.run_case`` runs a scene to its end into a
run folder, as ``taichi-sph run`` does. docs/api.md walks through it.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .config import SceneConfig, config_from_dict, config_to_dict, load_config
from .config.parse import apply_values

__all__ = ["Scene", "Simulation"]


class Scene:
    """A scene's config, read and checked (every error names its key), before Taichi."""

    def __init__(self, config: SceneConfig, source: str | None = None):
        self.config, self.source = config, source

    @classmethod
    def from_file(cls, path: str | Path, set: Mapping[str, Any] | None = None) -> "Scene":
        """A TOML config (and the one it ``extends``), with ``set``'s values by dotted key
        (``{"numerics.dx": 0.03, "bodies[0].max": (1.0, 0.5)}``) applied over it."""
        return cls(load_config(path, values=set), str(path))

    @classmethod
    def from_dict(cls, raw: Mapping[str, Any], set: Mapping[str, Any] | None = None) -> "Scene":
        """A config as the dict its TOML would read into (tables as dicts, arrays of
        tables as lists of dicts)."""
        raw = _copy(raw)
        apply_values(raw, set or {})
        return cls(config_from_dict(raw))

    def with_values(self, values: Mapping[str, Any]) -> "Scene":
        """A copy with the dotted keys of ``values`` changed (checked again)."""
        raw = config_to_dict(self.config)
        apply_values(raw, values)
        return Scene(config_from_dict(raw, self.source), self.source)

    def to_dict(self) -> dict:
        """The config as plain data (what config.toml of its run folder holds)."""
        return config_to_dict(self.config)

    def describe(self) -> dict:
        """What ``taichi-sph check`` prints: counts, h, c_f0, the dt limits, the passes, the
        memory it needs."""
        from .driver import describe
        return describe(self.config, self.source)[0]

    def __repr__(self) -> str:
        return f"Scene({self.config.case.name!r}, dx = {self.config.numerics.dx:g} m)"


class Simulation:
    """A scene's particles on the device, stepped from the host. One Taichi runtime serves
    the process: a Simulation on another backend or precision than the last one restarts
    Taichi, which leaves the earlier Simulations unusable."""

    _backend: tuple | None = None      # ((arch, precision, threads), its runtime, its info)

    def __init__(self, scene: Scene | SceneConfig, *, probes_every_step: bool = False):
        from .driver import describe
        self.scene = scene if isinstance(scene, Scene) else Scene(scene)
        cfg = self.config = self.scene.config
        self.info, built, plan = describe(cfg, self.scene.source)
        backend = _start_taichi(cfg)
        from .solver.simulation import Simulation as Solver
        self.solver = Solver(built, plan, real=backend["real"],
                             deterministic=backend["deterministic"],
                             probes_every_step=probes_every_step)
        self.plan, self.backend = plan, backend

    @classmethod
    def from_config(cls, path: str | Path, set: Mapping[str, Any] | None = None,
                    **options) -> "Simulation":
        """``Simulation(Scene.from_file(path, set))``."""
        return cls(Scene.from_file(path, set), **options)

    @classmethod
    def from_dict(cls, raw: Mapping[str, Any], set: Mapping[str, Any] | None = None,
                  **options) -> "Simulation":
        """``Simulation(Scene.from_dict(raw, set))``."""
        return cls(Scene.from_dict(raw, set), **options)

    # ------------------------------------------------------------- stepping
    @property
    def time(self) -> float:
        """Simulated time reached, s."""
        return self.solver.time

    @property
    def steps(self) -> int:
        return self.solver.steps

    def run(self, until: float | None = None, max_steps: int | None = None) -> "Simulation":
        """Step to simulated time ``until`` (default: the config's run.end_time) or
        ``max_steps`` steps in all, whichever comes first. Raises InstabilityError (the
        step, the time and the particle) where the run goes unstable, with the state as that
        step left it. Returns self."""
        end = self.config.run.end_time if until is None else float(until)
        if not math.isfinite(end) and max_steps is None:
            raise ValueError("run(until=inf) needs max_steps")
        self.solver.advance(until=end, max_steps=max_steps)
        return self

    def step(self) -> float:
        """One leap-frog step; returns its dt, s."""
        return self.solver.step()

    def reset(self) -> None:
        """Back to t = 0 (constants set with ``set_constants`` stay)."""
        self.solver.reset()

    def set_constants(self, **values: float) -> None:
        """Change the water's run-time constants (rho0, c0, alpha, beta, delta, mu, cfl,
        force_cfl, gravity) from the next step, without a recompile."""
        self.solver.set_params(**values)

    # ------------------------------------------------------------- reading
    def water_state(self) -> dict[str, np.ndarray]:
        """The water's particles in the scene's order: x, v (m, m/s), rho (kg/m³), p (Pa),
        and the live mask where an inflow or outflow changes the count."""
        self._need("water")
        return self.solver.water_state()

    def soil_state(self) -> dict[str, np.ndarray]:
        """The soil's particles: x, v, rho, stress (Pa), plastic strain, ... (float64)."""
        self._need("soil")
        return self.solver.soil_state()

    def wall_state(self) -> dict[str, np.ndarray]:
        """The walls' ghost particles: x (m) and p (Pa)."""
        return self.solver.wall_state()

    def frame(self, backend: str = "headless") -> np.ndarray:
        """The scene now as the run's video draws it (render.* keys of the config): an
        (H, W, 3) uint8 picture, for ``matplotlib.pyplot.imshow`` or ``render.save_png``."""
        from .driver import frame_of, phase_states
        from .render import FrameRenderer, Snapshot
        phase, arrays = frame_of(phase_states(self.solver, self.plan.phases), self.solver)
        snap = Snapshot.from_arrays(self.time, phase, arrays)
        renderer = FrameRenderer(self.config, self.solver.scene.wall_x, snap, backend=backend,
                                 log=lambda *_: None)
        try:
            return renderer.render(snap)
        finally:
            renderer.close()

    def _need(self, phase: str) -> None:
        if phase not in self.plan.phases:
            raise ValueError(f"the scene {self.config.case.name!r} has no {phase}: its "
                             f"phases are {self.plan.phases}")

    def __repr__(self) -> str:
        return (f"Simulation({self.config.case.name!r}, t = {self.time:.4g} s, "
                f"{self.steps} steps)")


def _start_taichi(cfg: SceneConfig) -> dict:
    """``ti.init`` for the scene's backend, unless the runtime this module started last
    still runs (no ``ti.init`` since) on that one."""
    from taichi.lang import impl

    from .core.backend import init_taichi
    key = (cfg.run.arch, cfg.run.precision, cfg.run.cpu_threads, cfg.run.pin_threads)
    last = Simulation._backend
    if last is None or last[0] != key or last[1] is not impl.get_runtime().prog:
        info = init_taichi(*key[:3], pin_threads=key[3])
        Simulation._backend = (key, impl.get_runtime().prog, info)
    return Simulation._backend[2]


def _copy(raw):
    if isinstance(raw, Mapping):
        return {k: _copy(v) for k, v in raw.items()}
    if isinstance(raw, (list, tuple)):
        return [_copy(v) for v in raw]
    return raw
