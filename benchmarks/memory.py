"""The memory a run needs, estimated before it starts (taichi_sph.scene.budget, what
``taichi-sph check`` prints and ``run.max_memory_GiB`` bounds) against the peak resident memory
it reached (summary.json's peak_memory_MiB), for shipped cases at two resolutions each.

Each run is ``taichi-sph run`` in its own process (so the peak is its own) stopped after
run.max_steps = 20: every field is allocated, the scene built, frames and the metrics written,
which is where the peak of a run lies (a longer run adds rows, not memory).

    python benchmarks/memory.py              # about 10 minutes here
    python benchmarks/memory.py --table-only # rewrite RESULTS_memory.md from results_memory.json
"""
from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from taichi_sph.bench.harness import OUT, run_process  # noqa: E402

STEPS = 20
CASES = [  # (label, config, overrides)
    ("dam_break H/dx=40", "configs/dam_break.toml", ["numerics.dx=0.015"]),
    ("dam_break H/dx=160", "configs/dam_break.toml", ["numerics.dx=0.00375"]),
    ("dam_break H/dx=400", "configs/dam_break.toml", ["numerics.dx=0.0015"]),
    ("soil_collapse dx=5mm", "configs/soil_collapse.toml", ["numerics.dx=0.005"]),
    ("soil_collapse dx=1.25mm", "configs/soil_collapse.toml", ["numerics.dx=0.00125"]),
    ("erodible_dam_break H/dx=35", "configs/erodible_dam_break.toml", []),
    ("erodible_dam_break H/dx=140", "configs/erodible_dam_break.toml", ["numerics.dx=0.0025"]),
    ("jet_vertical dx=5mm", "configs/jet_vertical.toml", []),
    ("jet_vertical dx=2.5mm", "configs/jet_vertical.toml", ["numerics.dx=0.0025"]),
    ("dam_break H/dx=160 f64", "configs/dam_break.toml",
     ["numerics.dx=0.00375", 'run.precision="f64"']),
]


def measure(label, config, overrides) -> dict:
    out = OUT / ("memory_" + label.replace(" ", "_").replace("/", ""))
    summary, wall, _ = run_process(config, overrides + [f"run.max_steps={STEPS}"], out)
    estimate = json.loads((out / "run.json").read_text())["memory"]
    print(f"{label}: peak {summary['peak_memory_MiB']:.0f} MiB, estimate "
          f"{estimate['estimate_MiB']:.0f} MiB", flush=True)
    return {"case": label, "config": config, "overrides": overrides,
            "counts": estimate["counts"], "estimate_MiB": estimate["estimate_MiB"],
            "peak_MiB": summary["peak_memory_MiB"], "status": summary["status"],
            "wall_s": wall}


def write_table(rows, path: Path, day: str, taichi: str) -> None:
    ratios = [r["estimate_MiB"] / r["peak_MiB"] for r in rows]
    lines = ["# Benchmark results: the memory a run needs", "",
             f"Written by `python benchmarks/memory.py` on {day}, {platform.machine()}, "
             f"taichi {taichi} `ti.cpu`, f32 unless the case says f64. "
             f"Each run stopped after {STEPS} steps (every field allocated, frames and "
             "metrics written). Estimate: taichi_sph.scene.budget, printed by `taichi-sph "
             "check` before any particle is made; peak: the run's resident memory "
             "(summary.json `peak_memory_MiB`, the process's ru_maxrss).", "",
             "| case | water slots / soil / walls / cells | estimate, MiB | peak, MiB | "
             "estimate / peak |", "|---|---|---|---|---|"]
    for r, ratio in zip(rows, ratios):
        c = r["counts"]
        lines.append(f"| {r['case']} | {c['water']} / {c['soil']} / {c['walls']} / "
                     f"{c['cells']} | {r['estimate_MiB']:.0f} | {r['peak_MiB']:.0f} | "
                     f"{ratio:.2f} |")
    if rows:
        lines += ["", f"Estimate over peak: {min(ratios):.2f} to {max(ratios):.2f} over the "
                  f"{len(rows)} runs (the acceptance of issue 24: within a factor of 1.5)."]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--table-only", action="store_true",
                    help="rewrite RESULTS_memory.md from results_memory.json without running")
    args = ap.parse_args()
    results = ROOT / "benchmarks" / "results_memory.json"
    if args.table_only:
        data = json.loads(results.read_text())
    else:
        import taichi
        data = {"day": time.strftime("%Y-%m-%d"),
                "taichi": ".".join(str(v) for v in taichi.__version__),
                "rows": [measure(*c) for c in CASES]}
        results.write_text(json.dumps(data, indent=2) + "\n")
    write_table(data["rows"], ROOT / "benchmarks" / "RESULTS_memory.md", data["day"],
                data["taichi"])
    print((ROOT / "benchmarks" / "RESULTS_memory.md").read_text())


if __name__ == "__main__":
    main()
