"""A small synthetic scene for the renderer tests (imported by them and, for the GGUI back-end,
run as a script in a fresh process): water on the left, an immobile bed with an erodible layer on
the right, a wall column at the far right, in a 1 m × 0.5 m region drawn 400 × 200 px.

    python tests/unit/render_scene.py BACKEND OUT.npy [COLOR_BY]
"""
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from taichi_sph.config import load_config  # noqa: E402
from taichi_sph.render.snapshot import Snapshot  # noqa: E402
from taichi_sph.scene.lattice import fill_box  # noqa: E402
from taichi_sph.validation.interfaces import SOIL, WATER  # noqa: E402

DX = 0.01
BLOCKS = {"water": ((0.05, 0.05), (0.35, 0.35)),
          "immobile sediment": ((0.5, 0.0), (0.9, 0.1)),
          "erodible sediment": ((0.5, 0.1), (0.9, 0.2))}
WALL = ((0.95, 0.0), (0.99, 0.4))


def config(backend: str, color_by: str = "phase", **render):
    """The dam break's config with the test's picture settings. A soil-only field is set
    after loading: the loader refuses it for a scene without soil bodies, and the synthetic
    frame brings its own sediment."""
    soil_field = color_by in ("sqrt_j2", "plastic_strain")
    sets = [f"numerics.dx={DX}", f'render.backend="{backend}"',
            f'render.color_by="{"phase" if soil_field else color_by}"',
            "render.width=400", "render.view=[0.0, 0.0, 1.0, 0.5]",
            "render.clock=false", "render.scale_bar=false", "render.markers=false"]
    sets += [f"render.{k}={v}" for k, v in render.items()]
    cfg = load_config(ROOT / "configs" / "dam_break.toml", sets)
    if soil_field:
        cfg = replace(cfg, render=replace(cfg.render, color_by=color_by))
    return cfg


def scene():
    """(snapshot, walls, positions by palette name)."""
    parts = {name: fill_box(lo, hi, DX)[0] for name, (lo, hi) in BLOCKS.items()}
    x = np.concatenate(list(parts.values()))
    n_w = len(parts["water"])
    n_i, n_e = len(parts["immobile sediment"]), len(parts["erodible sediment"])
    phase = np.concatenate([np.full(n_w, WATER), np.full(n_i + n_e, SOIL)])
    erodible = np.concatenate([np.zeros(n_w + n_i, bool), np.ones(n_e, bool)])
    p = np.concatenate([np.linspace(0.0, 4000.0, n_w), np.zeros(n_i + n_e)])
    sigma = np.zeros((len(x), 2, 2))
    sigma[n_w:, 1, 1] = -2000.0
    arrays = {"x": x, "v": np.zeros_like(x), "p": p, "sigma": sigma, "erodible": erodible,
              "sqrt_j2": np.concatenate([np.full(n_w, np.nan), np.full(n_i + n_e, 500.0)])}
    snap = Snapshot.from_arrays(0.5, phase, arrays)
    walls = fill_box(*WALL, DX)[0]
    return snap, walls, parts


def render(backend: str, color_by: str = "phase", **render):
    from taichi_sph.render import FrameRenderer
    snap, walls, parts = scene()
    r = FrameRenderer(config(backend, color_by, **render), walls, snap, log=lambda *_: None)
    try:
        return r.render(snap), r, parts, walls
    finally:
        r.close()


if __name__ == "__main__":
    image, renderer, *_ = render(sys.argv[1], *(sys.argv[3:4] or ["phase"]))
    np.save(sys.argv[2], image)
    print(renderer.backend)
