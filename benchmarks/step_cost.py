"""The cost of a step, side by side with an earlier commit, in one run.

Runs the same rows with this tree and with ``--base`` (a commit, checked out as a git worktree
under benchmarks/out/, ignored), alternating one run of each, each ``taichi-sph run`` in a
process of its own with the Taichi offline cache off (so each compiles from scratch): the
dam break at 800, 3200 and 12 800 water particles and the erodible dam break at H/Δx = 35,
each for a stretch of simulated time. Tables the particle-steps per second (the stepping
loop), the compile time (first step included), the ratio of each, and whether the two wrote
the same probes.csv and series.csv. The ratios of particle-steps per second are what issue 25
asks of the step: at least 2.5× at 800, 1.6× at 3200, no slower at 12 800, and 1.3× on the
erodible dam break.

    python benchmarks/step_cost.py --base cb6be81           # two rounds a row (~20 min here)
    python benchmarks/step_cost.py --base cb6be81 --pairs 1 --only 800
    python benchmarks/step_cost.py --base cb6be81 --pin-base  # + base with pinned workers

Each round runs base, this tree with ``run.pin_threads = false`` (left out with
``--no-unpinned``) and this tree as it ships, in turn.

Writes benchmarks/RESULTS_step.md and benchmarks/results_step.json.
"""
from __future__ import annotations

import argparse
import datetime
import filecmp
import json
import os
import platform
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "out" / "step_cost"
sys.path.insert(0, str(ROOT))

from taichi_sph.bench.harness import commit, worktree  # noqa: E402

# label, config, overrides (each row's stretch of simulated time is its end_time)
ROWS = [
    ("dam break, 800 water", "configs/dam_break.toml",
     ["numerics.dx=0.03", "run.end_time=2.0"]),
    ("dam break, 3200 water", "configs/dam_break.toml",
     ["numerics.dx=0.015", "run.end_time=1.0"]),
    ("dam break, 12800 water", "configs/dam_break.toml",
     ["numerics.dx=0.0075", "run.end_time=0.25"]),
    ("erodible dam break, H/Δx = 35", "configs/erodible_dam_break.toml",
     ["numerics.dx=0.01", "run.end_time=0.15", "validation.interfaces.times=[0.15]",
      "run.output_interval=0.15"]),
]


# base's own ``taichi-sph run`` with its Taichi workers bound one to a core by this tree's
# core/affinity.py (loaded by path: the package imported is base's), for --pin-base
_PINNED_BASE = """
import importlib.util, sys
import taichi as ti
spec = importlib.util.spec_from_file_location("this_tree_affinity", sys.argv.pop(1))
affinity = importlib.util.module_from_spec(spec)
spec.loader.exec_module(affinity)
_init = ti.init
def init(*args, **kwargs):
    started = _init(*args, **kwargs)
    affinity.pin_workers(ti.lang.impl.current_cfg().cpu_max_num_threads)
    return started
ti.init = init
from taichi_sph.cli import main
sys.argv[0] = "taichi-sph"
main()
"""


def _run(tree: Path, label: str, config: str, overrides: list[str], tag: str,
         pin_base: bool = False) -> dict:
    out = OUT / "runs" / f"{tag}-{label.split(',')[0].replace(' ', '_')}-{len(overrides)}"
    args = ["run", config, "--out", str(out), "--overwrite", "--quiet"] + [
        a for o in overrides for a in ("--set", o)]
    cmd = [sys.executable, "-m", "taichi_sph"] + args
    if pin_base:
        cmd = [sys.executable, "-c", _PINNED_BASE,
               str(ROOT / "taichi_sph" / "core" / "affinity.py")] + args
    env = dict(os.environ, TI_OFFLINE_CACHE="0", PYTHONPATH=str(tree))
    proc = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True, timeout=3600)
    if proc.returncode != 0:
        raise RuntimeError(f"{tag} {label}: {proc.stderr[-2000:]}")
    s = json.loads((out / "summary.json").read_text())
    return {"p_steps_per_s": s["particle_steps_per_s"], "steps": s["steps"],
            "compile_s": s["wall_time_s"]["compile_and_first_step"],
            "run_s": s["wall_time_s"]["run"], "out": out}


def _same(a: Path, b: Path) -> str:
    files = [f for f in ("probes.csv", "series.csv") if (a / f).exists()]
    if all(filecmp.cmp(a / f, b / f, shallow=False) for f in files):
        return "identical " + ", ".join(files)
    return "differ: " + ", ".join(f for f in files if not filecmp.cmp(a / f, b / f, shallow=False))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", required=True, help="the commit to compare with")
    ap.add_argument("--pairs", type=int, default=2, help="alternating runs of each, a row")
    ap.add_argument("--only", action="append", help="rows whose label contains this")
    ap.add_argument("--pin-base", action="store_true",
                    help="also base with its Taichi workers bound one to a core, as this tree "
                         "binds them (run.pin_threads)")
    ap.add_argument("--no-unpinned", action="store_true",
                    help="leave out this tree with run.pin_threads = false")
    args = ap.parse_args()
    base = worktree(args.base, OUT)
    head = commit()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                           capture_output=True, text=True).stdout.strip()
    rows = []
    for label, config, overrides in ROWS:
        if args.only and not any(o in label for o in args.only):
            continue
        arms = [("base", base, overrides, False)]
        if args.pin_base:
            arms.append(("base_pinned", base, overrides, True))
        if not args.no_unpinned:
            arms.append(("new_unpinned", ROOT, overrides + ["run.pin_threads=false"], False))
        arms.append(("new", ROOT, overrides, False))
        runs = {tag: [] for tag, *_ in arms}
        for k in range(args.pairs):
            for tag, tree, sets, pin_base in arms:
                r = _run(tree, label, config, sets, f"{tag}{k}", pin_base)
                runs[tag].append(r)
                print(f"{label} {tag}: {r['p_steps_per_s'] / 1e6:.3f} M p-steps/s, compile "
                      f"{r['compile_s']:.1f} s", flush=True)
        med = {t: {q: statistics.median(r[q] for r in runs[t])
                   for q in ("p_steps_per_s", "compile_s")} for t in runs}
        rows.append({"case": label, "overrides": overrides, "steps": runs["new"][0]["steps"],
                     **med,
                     "speed_ratio": med["new"]["p_steps_per_s"] / med["base"]["p_steps_per_s"],
                     "compile_ratio": med["new"]["compile_s"] / med["base"]["compile_s"],
                     "outputs": _same(runs["base"][0]["out"], runs["new"][0]["out"]),
                     "all": {t: [{k: v for k, v in r.items() if k != "out"} for r in runs[t]]
                             for t in runs}})
    result = {"date": datetime.date.today().isoformat(), "machine": platform.machine(),
              "cores": os.cpu_count(), "base": args.base, "head": head + (" + changes"
                                                                          if dirty else ""),
              "pairs": args.pairs, "pin_base": args.pin_base, "rows": rows}
    (ROOT / "benchmarks" / "results_step.json").write_text(json.dumps(result, indent=1) + "\n")
    _write_table(result)


def _write_table(result: dict) -> None:
    lines = [
        "# Benchmark results: the cost of a step, side by side",
        "",
        f"Written by `python benchmarks/step_cost.py --base {result['base']}` on "
        f"{result['date']}, {result['machine']}, {result['cores']} cores, `ti.cpu`, f32: "
        f"{result['head']} against {result['base']}, {result['pairs']} alternating runs of "
        "each a row (the median), each `taichi-sph run` in a process of its own with Taichi's "
        "offline cache off. Particle-steps/s of the stepping loop; compile: the first step "
        "with every compile.",
        "",
        "| case | steps | p-steps/s, base | p-steps/s, new | ratio | compile s, base | "
        "compile s, new | ratio | probes.csv, series.csv |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in result["rows"]:
        lines.append(
            f"| {r['case']} | {r['steps']} | {r['base']['p_steps_per_s'] / 1e6:.3f} M | "
            f"{r['new']['p_steps_per_s'] / 1e6:.3f} M | {r['speed_ratio']:.2f} | "
            f"{r['base']['compile_s']:.1f} | {r['new']['compile_s']:.1f} | "
            f"{r['compile_ratio']:.2f} | {r['outputs']} |")
    others = [t for t in ("base_pinned", "new_unpinned") if t in result["rows"][0]]
    if others:
        lines += [
            "",
            "The same pairs, the other arms (taken in turn with the two above): this tree with "
            "`run.pin_threads = false` (its Taichi workers left to the operating system, as "
            "base's are) and, with `--pin-base`, base with its workers bound one to a core by "
            "this tree's core/affinity.py. Each ratio is new's particle-steps/s over the arm's.",
            "",
            "| case | " + " | ".join(f"p-steps/s, {t} | new / {t}" for t in others) + " |",
            "|---|" + "---|---|" * len(others),
        ]
        for r in result["rows"]:
            cells = [f"{r[t]['p_steps_per_s'] / 1e6:.3f} M | "
                     f"{r['new']['p_steps_per_s'] / r[t]['p_steps_per_s']:.2f}" for t in others]
            lines.append(f"| {r['case']} | " + " | ".join(cells) + " |")
    (ROOT / "benchmarks" / "RESULTS_step.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
