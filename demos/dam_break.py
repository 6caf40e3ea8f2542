"""The paper's dam break (case 3.1) from Python: load, tweak, run with its video, compare.

    python demos/dam_break.py                      # H/Δx = 40, about half a minute
    python demos/dam_break.py --dx 0.0075          # H/Δx = 80, about two minutes
    python demos/dam_break.py --color-by speed     # colour by another field (or phase)
    python demos/dam_break.py --dx 0.05 --end 0.1  # a few seconds (the test does this)

Writes runs/demo_dam_break/: the video dam_break_<colour>.mp4 (drawn as it runs) and its last
picture, frames (npz, VTK), probes, summary.json and the wall-pressure plot against Buchner's
experiment. The same as `taichi-sph validate configs/dam_break.toml --video`.
"""
import argparse
from pathlib import Path

from taichi_sph.config import load_config
from taichi_sph.driver import run_case
from taichi_sph.render import LiveVideo
from taichi_sph.validation.cases import write_plots

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dx", type=float, default=0.015, help="particle spacing, m")
    ap.add_argument("--end", type=float, default=None, help="end time, s (default: config's)")
    ap.add_argument("--color-by", default="pressure", help="pressure, phase or speed")
    ap.add_argument("--backend", default="auto", help="auto, ggui or headless")
    ap.add_argument("--out", default=str(ROOT / "runs" / "demo_dam_break"))
    args = ap.parse_args(argv)

    overrides = [f"numerics.dx={args.dx!r}",
                 f'render.color_by="{args.color_by}"', f'render.backend="{args.backend}"']
    if args.end is not None:
        overrides.append(f"run.end_time={args.end!r}")
    cfg = load_config(ROOT / "configs" / "dam_break.toml", overrides)
    result = run_case(cfg, args.out, video=LiveVideo, overwrite=True)   # the demo's own folder
    s = result.summary
    p1 = s["metrics"]["probes"]["P1"]
    print(f"P1 plateau {p1['sim']['plateau_mean']:.3f} (experiment {p1['ref']['plateau_mean']:.3f}), "
          f"{s['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s, "
          f"{s['wall_time_s']['total']:.1f} s")
    print(f"video: {s['video']['path']} ({s['video']['frames']} frames, {s['video']['backend']}, "
          f"{s['video']['ms_per_frame']:.0f} ms a frame)")
    for plot in write_plots(cfg, result.run_dir):
        print("plot:", plot)
    return result


if __name__ == "__main__":
    main()
