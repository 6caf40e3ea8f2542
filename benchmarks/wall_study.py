"""The dam break's P1 against the wall treatment's knobs (the questions the foundation issue
left: an impact time that did not converge at the point y = 0.16 m, walls that leak when the
artificial viscosity is weakened), and the sliding slab that shows what the wall normal does.

    python benchmarks/wall_study.py            # H/Δx = 40, fourteen variants, about 6 min
    python benchmarks/wall_study.py --dx 0.0075 --only 0 1 6 7 9 11 12   # H/Δx = 80, seven
    python benchmarks/wall_study.py --slab     # a thin slab sliding on the floor, 20 s

Variant 0 is the default walls (dummy particles); the others study the mirror ghosts, the
default until 2026-12-19 (numerics.water_wall = "mirror_ghosts").

Prints, per variant: status (a run that lets a particle past the first ghost layer stops),
P1 (the 90 mm sensor) impact ΔT, first-peak and plateau errors, RMSE, P2 RMSE, the largest
energy rise, and the impact ΔT of the point at y = 0.16 m.
Run folders go to benchmarks/out/wall_study/ (ignored by git).
"""
import argparse
import sys
from datetime import date
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from taichi_sph.config import load_config  # noqa: E402
from taichi_sph.driver import run_case  # noqa: E402
from taichi_sph.io.run_folder import frame_files, read_frame  # noqa: E402
from taichi_sph.scene.derived import gravity_magnitude  # noqa: E402
from taichi_sph.solver.simulation import InstabilityError  # noqa: E402
from taichi_sph.validation import metrics  # noqa: E402
from taichi_sph.validation.cases import evaluate_run  # noqa: E402

OWN = "numerics.ghost_sampling=ghost_position"
# The mirror ghosts' study (numerics.water_wall = "mirror_ghosts", the default until 2026-12-19,
# named in every variant but the dummies'), and the dummy particles that are the default now.
MIRROR = "numerics.water_wall=mirror_ghosts"
DUMMIES = "dummy particles (the default: Adami et al. 2012, holds tension off its face)"
VARIANTS = {
    DUMMIES: [],
    "mirror ghosts (mirror points, α 0.1, β 1, wall AV, holds tension off its face)": [],
    "β = 0": ["materials.water.artificial_beta=0.0"],
    "α = 0.02, β = 0": ["materials.water.artificial_alpha=0.02",
                         "materials.water.artificial_beta=0.0"],
    "α = 0.05, β = 0": ["materials.water.artificial_alpha=0.05",
                         "materials.water.artificial_beta=0.0"],
    "no wall AV": ["numerics.wall_artificial_viscosity=false"],
    "ghosts at their own position (kernel-gradient normal)": [OWN],
    "capped wall gradient": ["numerics.wall_gradient=capped"],
    "capped wall gradient, no wall AV": ["numerics.wall_gradient=capped",
                                         "numerics.wall_artificial_viscosity=false"],
    "ghosts at their own position, geometric normal": [OWN, "numerics.wall_normal=geometric"],
    "ghosts at their own position, geometric normal, capped gradient": [
        OWN, "numerics.wall_normal=geometric", "numerics.wall_gradient=capped"],
    "δ-SPH term with ghosts": ["numerics.wall_density_diffusion=true"],
    "walls push only": ["numerics.wall_tension=push_only"],
    "capped gradient, α = 0.02, β = 0": ["numerics.wall_gradient=capped",
                                         "materials.water.artificial_alpha=0.02",
                                         "materials.water.artificial_beta=0.0"],
}


# The sliding slab (configs/checks/sliding_slab.toml) under the wall normals: does the
# free-slip wall brake or lift a thin fast sheet of water?
SLAB_VARIANTS = {
    DUMMIES: [],
    "mirror ghosts (mirror points: the wall's own normal)": [],
    "ghosts at their own position, kernel-gradient normal": [OWN],
    "ghosts at their own position, geometric normal": [OWN, "numerics.wall_normal=geometric"],
    "no wall AV": ["numerics.wall_artificial_viscosity=false"],
    "ghosts at their own position, no wall AV": [OWN, "numerics.wall_artificial_viscosity=false"],
    "capped wall gradient": ["numerics.wall_gradient=capped"],
    "walls push only": ["numerics.wall_tension=push_only"],
    "ghosts at their own position, walls push only": [OWN, "numerics.wall_tension=push_only"],
    "renormalised wall continuity, shifting with R = 0": [
        "numerics.wall_continuity=renormalised", "numerics.particle_shifting=sun2017",
        "numerics.shifting_anti_clustering=0.0"],
}

TABLE_BEGIN, TABLE_END = "<!-- table:begin -->", "<!-- table:end -->"
HEADER = ("| variant | status | P1 impact ΔT | peak error | plateau error | P1 RMSE | P2 RMSE | "
          "energy rise / E0 | point 0.16 m: impact ΔT |")
RULE = "|---|---|---|---|---|---|---|---|---|"
SLAB_HEADER = ("| variant | speed loss | bottom row height / (Δx/2) | bottom row pressure / "
               "ρg(depth - y) | depth change |")
SLAB_RULE = "|---|---|---|---|---|"


def write_section(key: str, title: str, header: str, rule: str, rows: dict[str, str],
                  order: dict) -> Path:
    """Put rows into WALL_STUDY.md's table ``key`` (between its markers), keeping the rows
    of variants not run this time and the written notes around it."""
    path = ROOT / "benchmarks" / "WALL_STUDY.md"
    text = path.read_text(encoding="utf-8") if path.exists() else "# Wall treatment study\n\n"
    begin, end = f"{TABLE_BEGIN} {key}", f"{TABLE_END} {key}"
    kept = {}
    if begin in text and end in text:
        for line in text[text.index(begin):text.index(end)].splitlines():
            label = line.split("|")[1].strip() if line.startswith("| ") else None
            if label in order:
                kept[label] = line
    kept.update(rows)
    block = "\n".join([begin, title, "", header, rule, *[kept[k] for k in order if k in kept],
                       end])
    if begin in text and end in text:
        text = text[:text.index(begin)] + block + text[text.index(end) + len(end):]
    else:
        text = text.rstrip("\n") + "\n\n" + block + "\n"
    path.write_text(text, encoding="utf-8")
    return path


def _options(label: str, extra: list[str]) -> list[str]:
    """A variant's overrides: the mirror ghosts' study names its wall, the dummies' row not."""
    return extra if label == DUMMIES else [MIRROR, *extra]


def dam_break_rows(dx: float, only) -> dict[str, str]:
    rows = {}
    for k, (label, extra) in enumerate(VARIANTS.items()):
        extra = _options(label, extra)
        if only is not None and k not in only:
            continue
        cfg = load_config(ROOT / "configs" / "dam_break.toml",
                          [f"numerics.dx={dx!r}", "run.output_interval=0.25"] + extra)
        out = ROOT / "benchmarks" / "out" / "wall_study" / f"{k}_{dx}"
        try:
            run_case(cfg, out, progress=False, overwrite=True)
            status = "completed"
        except InstabilityError as err:
            status = f"unstable at t = {err.time:.2f} s"
        m = evaluate_run(cfg, out)
        p1, p2 = m["probes"]["P1"], m["probes"]["P2"]
        rows[label] = (f"| {label} | {status} | {p1['impact_time_error']:+.2f} | "
                       f"{p1['first_peak_error']:+.0%} | {p1['plateau_error']:+.0%} | "
                       f"{p1['rmse_window']:.3f} | {p2['rmse_window']:.3f} | "
                       f"{m['energy']['largest_rise_over_initial']:.1e} | "
                       f"{m['probes']['P1_point']['impact_time_error']:+.2f} |")
        print(rows[label], flush=True)
    return rows


def slab_rows() -> dict[str, str]:
    rows = {}
    for k, (label, extra) in enumerate(SLAB_VARIANTS.items()):
        extra = _options(label, extra)
        cfg = load_config(ROOT / "configs" / "checks" / "sliding_slab.toml", extra)
        out = ROOT / "benchmarks" / "out" / "wall_study" / f"slab_{k}"
        try:
            run_case(cfg, out, progress=False, overwrite=True)
        except InstabilityError as err:
            rows[label] = (f"| {label} | unstable at t = {err.time:.3f} s: a particle through "
                           "the floor | – | – | – |")
            print(rows[label], flush=True)
            continue
        frames = frame_files(out)
        states = []
        for f in (frames[0], frames[-1]):
            d = read_frame(f, ("x", "v", "p"))
            states.append(metrics.slab_middle(d["x"], d["v"], d["p"], half_width=0.2))
        first, last = states
        dx, rho0 = cfg.numerics.dx, cfg.materials.water.density
        hydro = rho0 * gravity_magnitude(cfg) * (last["depth"] - last["bottom_y"])
        rows[label] = (f"| {label} | {1 - last['speed_x'] / first['speed_x']:.1%} | "
                       f"{last['bottom_y'] / (0.5 * dx):.2f} | {last['bottom_p'] / hydro:.2f} | "
                       f"{last['depth'] - first['depth']:+.4f} m |")
        print(rows[label], flush=True)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dx", type=float, default=0.015)
    ap.add_argument("--only", type=int, nargs="+", metavar="K",
                    help="run only these variants (0-based, in the table's order)")
    ap.add_argument("--slab", action="store_true",
                    help="run the sliding-slab check of the wall normals instead (20 s)")
    args = ap.parse_args()
    if args.slab:
        print(SLAB_HEADER)
        print(SLAB_RULE)
        title = ("Sliding slab (`configs/checks/sliding_slab.toml`: 1 m × 0.06 m at 4 m/s, "
                 "Δx = 0.0075 m, t = 0.3 s; the middle 0.4 m), written by "
                 f"`python benchmarks/wall_study.py --slab` (last on {date.today()}).")
        path = write_section("slab", title, SLAB_HEADER, SLAB_RULE, slab_rows(), SLAB_VARIANTS)
    else:
        print(f"dam break, dx = {args.dx} m")
        print(HEADER)
        print(RULE)
        title = (f"Dam break, Δx = {args.dx} m (H/Δx = {0.6 / args.dx:.0f}), written by "
                 f"`python benchmarks/wall_study.py --dx {args.dx}` (last on {date.today()}).")
        path = write_section(f"dx={args.dx!r}", title, HEADER, RULE,
                             dam_break_rows(args.dx, args.only), VARIANTS)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
