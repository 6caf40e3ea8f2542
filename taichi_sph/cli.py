"""Command line: ``taichi-sph run | check | validate``.

``check`` reads and checks a config and prints what the run would do without
starting Taichi. ``run`` runs it into a run folder. ``validate`` runs it (or takes
an existing run folder) and writes the comparison with the reference data: the
metrics (``metrics.json``) and overlay plots (PNG).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from .config import ConfigError, load_config

EXIT_CONFIG, EXIT_UNSTABLE = 2, 3


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="taichi-sph",
        description="δ-SPH water (and, later, soil) in Taichi: check, run and validate scenes "
                    "described by TOML configs (see configs/).")
    sub = p.add_subparsers(dest="command", required=True)

    def scene_args(sp):
        sp.add_argument("config", help="scene TOML file (see configs/)")
        sp.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE",
                        help="override a config key, dotted, value in TOML syntax "
                             "(e.g. --set run.end_time=0.5 --set numerics.dx=0.0075)")

    def run_args(sp):
        sp.add_argument("--out", help="run folder (default: runs/<case>-<date-time>)")
        sp.add_argument("--arch", choices=["cpu", "cuda", "vulkan", "auto"],
                        help="Taichi backend (overrides run.arch)")
        sp.add_argument("--quiet", action="store_true", help="no progress bar")

    sp = sub.add_parser("run", help="run a scene and write its run folder")
    scene_args(sp)
    run_args(sp)
    sp = sub.add_parser("check", help="print counts, h, c0, dt limits and passes; no Taichi")
    scene_args(sp)
    sp.add_argument("--json", action="store_true", help="print as JSON")
    sp = sub.add_parser("validate",
                        help="run a scene (or re-read a run folder) and compare with its "
                             "reference data: metrics.json and PNG plots")
    sp.add_argument("config", help="scene TOML file, or a run folder to evaluate again")
    sp.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="override a config key (as for run)")
    run_args(sp)
    return p


def _default_out(cfg) -> Path:
    return Path("runs") / f"{cfg.case.name}-{time.strftime('%Y%m%d-%H%M%S')}"


def _print_check(info: dict) -> None:
    c = info["counts"]
    print(f"case            {info['case']}")
    print(f"particles       water {c['water']}, walls {c['walls']}")
    print(f"spacing         dx = {info['dx']:g} m, h = {info['h']:g} m, "
          f"support 2h = {info['support_radius']:g} m, kernel {info['kernel']}")
    if "sound_speed" in info:
        s = info["sound_speed"]
        how = "from E9" if s["derived_from_e9"] else "configured"
        print(f"sound speed     c_f0 = {s['value']:.4g} m/s ({how}; E9 minimum "
              f"{s['e9_minimum']:.4g} m/s with u_max = {s['u_max']:.3g} m/s)")
        if s["value"] < s["e9_minimum"]:
            print("                warning: below the E9 minimum, density errors may exceed 1%")
    lim = info["time_step_limits"]
    print("time step       " + ", ".join(f"{k} {v:.4g} s" for k, v in lim.items()
                                         if k != "chosen"))
    print(f"                chosen dt = {lim['chosen']:.4g} s, about {info['estimated_steps']} "
          "steps (later steps also honour max|v| and max|a|)")
    print("passes per step:")
    for k, p in enumerate(info["passes"], 1):
        print(f"  {k}. {p}")


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "validate" and Path(args.config).is_dir():
            return _validate_existing(Path(args.config))
        overrides = list(args.overrides)
        if getattr(args, "arch", None):       # --arch is run.arch, checked like the file
            overrides.append(f"run.arch={args.arch}")
        cfg = load_config(args.config, overrides)
    except ConfigError as err:
        print(f"taichi-sph: {err}", file=sys.stderr)
        return EXIT_CONFIG

    from .driver import describe
    if args.command == "check":
        info = describe(cfg)[0]
        if args.json:
            print(json.dumps(info, indent=2))
        else:
            _print_check(info)
        return 0

    from .core.backend import BackendError
    from .driver import run_case
    from .solver.simulation import InstabilityError
    out = Path(args.out) if args.out else _default_out(cfg)
    try:
        result = run_case(cfg, out, progress=not args.quiet)
    except BackendError as err:
        print(f"taichi-sph: {err}", file=sys.stderr)
        return EXIT_CONFIG
    except KeyboardInterrupt:
        print(f"taichi-sph: interrupted; the run folder {out} keeps what was written, with the "
              "last state as frames/*_interrupted.*", file=sys.stderr)
        return 130
    except InstabilityError as err:
        print(f"taichi-sph: {err}\n  the run folder {out} keeps what was written, with the "
              "last state as frames/*_unstable.*", file=sys.stderr)
        return EXIT_UNSTABLE
    s = result.summary
    rate = s["particle_steps_per_s"]
    print(f"{s['case']}: {s['status']}, {s['steps']} steps to t = {s['simulated_time_s']:.4g} s "
          f"in {s['wall_time_s']['run']:.1f} s (+{s['wall_time_s']['compile_and_first_step']:.1f} s "
          f"compile), {rate / 1e6 if rate else 0:.2f} M particle-steps/s -> {result.run_dir}")
    if args.command == "validate":
        _write_validation(cfg, result.run_dir)
    return 0


def _validate_existing(run_dir: Path) -> int:
    cfg = load_config(run_dir / "config.toml")
    _write_validation(cfg, run_dir)
    return 0


def _write_validation(cfg, run_dir: Path) -> None:
    from .io.run_folder import RunFolder
    from .validation.cases import evaluate_run, write_plots
    metrics = evaluate_run(cfg, run_dir)
    RunFolder(run_dir).write_json("metrics.json", metrics)
    plots = write_plots(cfg, run_dir)
    print(json.dumps(metrics, indent=2, default=float))
    for p in plots:
        print(f"plot: {p}")


if __name__ == "__main__":
    sys.exit(main())
