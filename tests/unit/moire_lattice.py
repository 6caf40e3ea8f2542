"""The moiré measure: a still water block on its lattice (the renderer tests' scene, by
phase, one colour) drawn at widths that put the lattice's pitch between pixels, and the
stripe contrast inside it: (max - min) / (max + min) of the luminance averaged along each
pixel row and column. Stripes are rows or columns where the background shows between the
discs and the others where it does not. Imported by the tests and, for GGUI, run as a script
in a fresh process:

    python tests/unit/moire_lattice.py BACKEND OUT.json
"""
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from render_scene import BLOCKS, DX, config, scene  # noqa: E402

WIDTHS = (236, 310, 446, 670, 930, 1104)   # the 1 m region at Δx = 1 cm: pitches 2.36 to 11.04 px


def stripe_contrast(image: np.ndarray, view, lo, hi) -> float:
    """The stripe contrast inside the world box [lo, hi] less two pitches at each side."""
    pitch = DX * view.scale
    (x0, x1), (y1, y0) = (view.to_pixels(np.array([lo, hi], dtype=float)))
    c0, c1 = int(np.ceil(x0 + 2 * pitch)), int(np.floor(x1 - 2 * pitch))
    r0, r1 = int(np.ceil(y0 + 2 * pitch)), int(np.floor(y1 - 2 * pitch))
    lum = image[r0:r1, c0:c1].astype(float).mean(axis=2)
    profile = np.concatenate([lum.mean(axis=0), lum.mean(axis=1)])
    return float((profile.max() - profile.min()) / (profile.max() + profile.min()))


def measure(backend: str) -> dict:
    """Per width: the lattice's pitch in px, the drawn radius, the contrast as drawn, and the
    contrast with discs of 0.6 Δx (the old radius, which left every cell's centre open)."""
    from taichi_sph.render import FrameRenderer
    snap, walls, _ = scene()
    out = []
    for width in WIDTHS:
        r = FrameRenderer(config(backend, width=width), walls, snap, log=lambda *_: None)
        try:
            drawn = stripe_contrast(r.render(snap), r.view, *BLOCKS["water"])
            pitch, radius = DX * r.view.scale, r.radius_px
            r.radius_px = 0.6 * pitch
            old = stripe_contrast(r.render(snap), r.view, *BLOCKS["water"])
            out.append({"width": width, "pitch_px": pitch, "radius_px": radius,
                        "contrast": drawn, "contrast_at_0.6": old, "backend": r.backend})
        finally:
            r.close()
    return {"rows": out}


if __name__ == "__main__":
    Path(sys.argv[2]).write_text(json.dumps(measure(sys.argv[1])))
