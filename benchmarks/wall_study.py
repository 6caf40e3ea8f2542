"""The dam break's P1 against the wall treatment's knobs: what the open questions of the
foundation issue rest on (impact time that does not converge, walls that leak when the
artificial viscosity is weakened).

    python benchmarks/wall_study.py            # H/Δx = 40, six variants, about 3 min
    python benchmarks/wall_study.py --dx 0.0075

Prints, per variant: status (a run that lets a particle past the first ghost layer stops),
P1 impact ΔT, first-peak and plateau errors, RMSE, P2 RMSE, and the largest energy rise.
Run folders go to benchmarks/out/wall_study/ (ignored by git).
"""
import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from taichi_sph.config import load_config  # noqa: E402
from taichi_sph.driver import run_case  # noqa: E402
from taichi_sph.solver.simulation import InstabilityError  # noqa: E402
from taichi_sph.validation.cases import evaluate_run  # noqa: E402

VARIANTS = {
    "default (α 0.1, β 1, wall AV)": [],
    "β = 0": ["materials.water.artificial_beta=0.0"],
    "α = 0.02, β = 0": ["materials.water.artificial_alpha=0.02",
                         "materials.water.artificial_beta=0.0"],
    "α = 0.05, β = 0": ["materials.water.artificial_alpha=0.05",
                         "materials.water.artificial_beta=0.0"],
    "no wall AV": ["numerics.wall_artificial_viscosity=false"],
    "mirror-point ghosts": ["numerics.ghost_sampling=mirror_point"],
}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dx", type=float, default=0.015)
    args = ap.parse_args()
    print(f"dam break, dx = {args.dx} m")
    print("| variant | status | impact ΔT | peak error | plateau error | P1 RMSE | P2 RMSE | "
          "energy rise / E0 |")
    print("|---|---|---|---|---|---|---|---|")
    for k, (label, extra) in enumerate(VARIANTS.items()):
        cfg = load_config(ROOT / "configs" / "dam_break.toml",
                          [f"numerics.dx={args.dx!r}", "run.output_interval=0.25"] + extra)
        out = ROOT / "benchmarks" / "out" / "wall_study" / f"{k}_{args.dx}"
        try:
            run_case(cfg, out, progress=False)
            status = "completed"
        except InstabilityError as err:
            status = f"unstable at t = {err.time:.2f} s"
        m = evaluate_run(cfg, out)
        p1, p2 = m["probes"]["P1"], m["probes"]["P2"]
        print(f"| {label} | {status} | {p1['impact_time_error']:+.2f} | "
              f"{p1['first_peak_error']:+.0%} | {p1['plateau_error']:+.0%} | "
              f"{p1['rmse_window']:.3f} | {p2['rmse_window']:.3f} | "
              f"{m['energy']['largest_rise_over_initial']:.1e} |", flush=True)


if __name__ == "__main__":
    main()
