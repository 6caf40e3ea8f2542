"""What a video costs: drawing and encoding a 1000-frame MP4 of 100k particles, per back-end.

The frames are the dam break's column at 100k particles (Δx = 2.7 mm) with its walls, moved a
little each frame (a shear, so every frame differs), coloured by pressure through the colour
map with the colour bar and clock, 1280 px wide, written to H.264 as a run with --video does.
Reported per frame: the whole cost, and its parts (colours and view, the back-end's discs,
the overlays, the encoder).

    python benchmarks/render.py              # 1000 frames per back-end (about 3 min)
    python benchmarks/render.py --frames 100 # quicker
    python benchmarks/render.py --frames 200 --base c0b68c4 --rounds 3
        # against an earlier commit, side by side: each round runs the base's own script (in
        # a worktree under benchmarks/out/render/) and this one, alternating, in processes
        # of their own, and the table gives each side's median

Writes benchmarks/RENDER.md (committed) and benchmarks/results_render.json; the videos go
to benchmarks/out/render/ (ignored).
"""
from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from taichi_sph.bench.harness import commit, worktree  # noqa: E402
from taichi_sph.config import load_config  # noqa: E402
from taichi_sph.render import FrameRenderer, VideoWriter  # noqa: E402
from taichi_sph.render.snapshot import Snapshot  # noqa: E402
from taichi_sph.scene import build_scene  # noqa: E402

OUT = ROOT / "benchmarks" / "out" / "render"


def scene(n_target: int):
    dx = float(np.sqrt(1.2 * 0.6 / n_target))
    cfg = load_config(ROOT / "configs" / "dam_break.toml",
                      [f"numerics.dx={dx!r}", 'render.color_by="pressure"', "render.width=1280"])
    built = build_scene(cfg)
    return cfg, built.water.x, built.wall_x


def bench(backend: str, frames: int, cfg, x0, walls) -> dict:
    from dataclasses import replace
    cfg = replace(cfg, render=replace(cfg.render, backend=backend))
    p0 = 1000 * 9.81 * (0.6 - x0[:, 1])
    first = Snapshot.from_arrays(0.0, "water", {"x": x0, "v": np.zeros_like(x0), "p": p0})
    start = time.perf_counter()
    renderer = FrameRenderer(cfg, walls, first, log=lambda *_: None)
    setup_s = time.perf_counter() - start
    OUT.mkdir(parents=True, exist_ok=True)
    writer = VideoWriter(OUT / f"render_{backend}.mp4", 30)
    parts = {"colours and view": 0.0, "discs": 0.0, "overlays": 0.0, "encode": 0.0}
    for k in range(frames):
        shear = 0.3 * np.sin(2 * np.pi * k / frames)
        x = x0.copy()
        x[:, 0] += shear * x0[:, 1] * (1.0 - x0[:, 0] / 1.2)
        snap = Snapshot.from_arrays(k / 30.0, "water", {"x": x, "v": np.zeros_like(x), "p": p0})
        t0 = time.perf_counter()
        px, py, rgb = renderer.discs(snap)
        t1 = time.perf_counter()
        image = renderer.raster.draw(px, py, rgb, renderer.radius_px)
        t2 = time.perf_counter()
        image = renderer.overlays(image, snap)
        t3 = time.perf_counter()
        writer.append(image)
        t4 = time.perf_counter()
        for key, dt in zip(parts, (t1 - t0, t2 - t1, t3 - t2, t4 - t3)):
            parts[key] += dt
    writer.close()
    renderer.close()
    total = sum(parts.values())           # the synthetic motion itself is not counted
    return {"backend": renderer.backend, "frames": frames, "particles": int(x0.shape[0]),
            "walls": int(walls.shape[0]), "size": [renderer.view.width, renderer.view.height],
            "setup_s": setup_s, "total_s": total, "ms_per_frame": 1e3 * total / frames,
            "parts_ms": {k: 1e3 * v / frames for k, v in parts.items()}}


def write_table(rows, path: Path, command: str) -> None:
    lines = ["# Rendering cost", "",
             f"Written by `{command}` on {time.strftime('%Y-%m-%d')}, {platform.machine()}, "
             f"{len(__import__('os').sched_getaffinity(0))} cores, taichi 1.7.4 (GGUI on "
             "Mesa's lavapipe, a CPU Vulkan). The dam break's column at 100k particles with "
             "its walls, coloured by pressure with the colour bar and clock, H.264 MP4.", "",
             "| back-end | particles + walls | picture | frames | ms a frame | colours, view | "
             "discs | overlays | encode | set-up s |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        p = r["parts_ms"]
        lines.append(f"| {r['backend']} | {r['particles']} + {r['walls']} | "
                     f"{r['size'][0]}×{r['size'][1]} | {r['frames']} | {r['ms_per_frame']:.1f} | "
                     f"{p['colours and view']:.1f} | {p['discs']:.1f} | {p['overlays']:.1f} | "
                     f"{p['encode']:.1f} | {r['setup_s']:.1f} |")
    lines += ["", "A run without `--video` draws nothing and imports none of this "
              "(`tests/physics/test_video.py`).", ""]
    path.write_text("\n".join(lines), encoding="utf-8")


def _one(tree: Path, frames: int, particles: int, backend: str) -> dict:
    """One run of ``tree``'s benchmarks/render.py for one back-end, in its own process."""
    import subprocess
    proc = subprocess.run([sys.executable, str(tree / "benchmarks" / "render.py"),
                           "--frames", str(frames), "--particles", str(particles),
                           "--backends", backend], cwd=tree, capture_output=True, text=True,
                          timeout=3600)
    if proc.returncode != 0:
        raise RuntimeError(proc.stderr[-3000:])
    return json.loads((tree / "benchmarks" / "results_render.json").read_text())[0]


def compare(args) -> None:
    """Base against this tree, alternating rounds, into RENDER.md's side-by-side table."""
    import statistics
    base = worktree(args.base, OUT)
    head = commit()
    runs = {(b, side): [] for b in args.backends for side in ("base", "new")}
    saved = (ROOT / "benchmarks" / "results_render.json").read_text() \
        if (ROOT / "benchmarks" / "results_render.json").exists() else None
    for k in range(args.rounds):
        for b in args.backends:
            for side, tree in (("base", base), ("new", ROOT)) if k % 2 == 0 else \
                    (("new", ROOT), ("base", base)):
                runs[b, side].append(_one(tree, args.frames, args.particles, b))
                print(b, side, f"{runs[b, side][-1]['ms_per_frame']:.1f} ms", flush=True)
    if saved is not None:
        (ROOT / "benchmarks" / "results_render.json").write_text(saved)
    command = (f"python benchmarks/render.py --frames {args.frames} --base {args.base} "
               f"--rounds {args.rounds}")
    lines = ["", "## Against an earlier commit, side by side", "",
             f"Written by `{command}` on {time.strftime('%Y-%m-%d')}: {args.base} against "
             f"{head} (and the work tree), {args.rounds} alternating rounds, each run in a "
             "process of its own; medians.", "",
             "| back-end | commit | picture | ms a frame, each round | median | colours, view | "
             "discs | overlays | encode | new / base |", "|---|---|---|---|---|---|---|---|---|---|"]
    for b in args.backends:
        med = {side: statistics.median(r["ms_per_frame"] for r in runs[b, side])
               for side in ("base", "new")}
        for side in ("base", "new"):
            rows = runs[b, side]
            parts = {key: statistics.median(r["parts_ms"][key] for r in rows)
                     for key in rows[0]["parts_ms"]}
            ratio = f"{med['new'] / med['base']:.2f}" if side == "new" else ""
            lines.append(f"| {b} | {args.base if side == 'base' else head} | "
                         f"{rows[0]['size'][0]}×{rows[0]['size'][1]} | "
                         + ", ".join(f"{r['ms_per_frame']:.1f}" for r in rows)
                         + f" | {med[side]:.1f} | {parts['colours and view']:.1f} | "
                         f"{parts['discs']:.1f} | {parts['overlays']:.1f} | "
                         f"{parts['encode']:.1f} | {ratio} |")
    path = ROOT / "benchmarks" / "RENDER.md"
    text = path.read_text(encoding="utf-8").split("\n## Against an earlier commit")[0]
    path.write_text(text.rstrip("\n") + "\n" + "\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--particles", type=int, default=100_000)
    ap.add_argument("--backends", nargs="+", default=["headless", "ggui"])
    ap.add_argument("--base", help="a commit to compare with, side by side")
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds with --base")
    args = ap.parse_args()
    if args.base:
        return compare(args)
    cfg, x0, walls = scene(args.particles)
    rows = []
    for b in args.backends:
        r = bench(b, args.frames, cfg, x0, walls)
        print(f"{b}: {r['ms_per_frame']:.1f} ms a frame ({r['parts_ms']})", flush=True)
        rows.append(r)
    (ROOT / "benchmarks" / "results_render.json").write_text(json.dumps(rows, indent=2))
    command = "python benchmarks/render.py" + (f" --frames {args.frames}"
                                               if args.frames != 1000 else "")
    write_table(rows, ROOT / "benchmarks" / "RENDER.md", command)
    print((ROOT / "benchmarks" / "RENDER.md").read_text())


if __name__ == "__main__":
    main()
