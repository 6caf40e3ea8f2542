"""What every benchmark script (benchmarks/) shares: a case run by ``taichi-sph run`` in a
child of its own, through the sweep's runner (``run_row`` gives its results-table row,
``run_process`` its summary), a run folder per
case under benchmarks/out/ (ignored by git), a run that goes unstable a row of its own (its
summary says so) rather than the end of the benchmark, ``--only`` rows merged into the
results, the day's yardstick, and the command line every script takes (``arguments``)."""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..config import SceneConfig, load_config

ROOT = Path(__file__).resolve().parents[2]     # the repository: configs/, benchmarks/

OUT = ROOT / "benchmarks" / "out"


def run_row(label: str, config: str, overrides: list[str],
            tree: Path = ROOT) -> tuple[SceneConfig, dict]:
    """Run ``config`` with ``overrides`` into benchmarks/out/<label>; returns its config and
    the row every results table starts from (counts, steps, compile and run time,
    particle-steps/s, status, the metrics, the run folder). ``tree``: the checkout whose
    package runs it (``worktree``'s, for an earlier commit's row)."""
    cfg = load_config(ROOT / config, overrides)       # a bad row stops here, named
    out = OUT / label.replace(" ", "_").replace("/", "").replace(",", "")
    until_unstable = None
    s, wall, _ = run_process(tree / config, overrides, out, tree=tree)   # the one runner
    if s["status"] == "unstable":          # a row of its own, not the end of the benchmark
        print(f"{label}: {s.get('message', '')}", flush=True)
        until_unstable = metrics_until_unstable(cfg, out)
    row = {"case": label, "config": config, "overrides": overrides, "dx": cfg.numerics.dx,
           "counts": s["counts"], "steps": s["steps"], "simulated_s": s["simulated_time_s"],
           "compile_s": s["wall_time_s"]["compile_and_first_step"],
           "run_s": s["wall_time_s"]["run"], "total_s": wall,
           "particle_steps_per_s": s["particle_steps_per_s"], "status": s["status"],
           "message": s.get("message", ""), "metrics": s["metrics"],
           "run_dir": str(out.relative_to(ROOT))}
    if until_unstable is not None:
        row["metrics_until_unstable"] = until_unstable
    print(f"{label}: {row['run_s']:.1f} s, {row['particle_steps_per_s'] / 1e6:.2f} M p-steps/s",
          flush=True)
    return cfg, row


def metrics_until_unstable(cfg: SceneConfig, out: Path) -> dict | None:
    """The case's metrics over what a run that went unstable wrote before it did (what
    ``taichi-sph validate RUN_FOLDER`` reads), None where that is too little to read. Kept
    apart from the row's ``metrics``, which stay empty for such a run."""
    from ..validation.cases import evaluate_run
    try:
        return evaluate_run(cfg, out)
    except (ValueError, IndexError, KeyError, FileNotFoundError):
        return None


def folder_name(text: str) -> str:
    """A run folder's name for a row's label: letters, digits and ._=- kept, the rest _."""
    return "".join(c if c.isalnum() or c in "._=-" else "_" for c in text)


def run_process(config: str | Path, overrides: list[str], out: Path,
                timeout: float | None = None, tree: Path = ROOT) -> tuple[dict, float, str]:
    """``taichi-sph run CONFIG --set ... --out OUT --quiet`` in a child process, so that its
    compile time and peak memory are its own (the sweep's runner, ``sweep.pool.run_child``);
    returns its summary.json, the child's wall time and its output (kept as OUT/run.log). A
    run that goes unstable has a summary too; a child that writes none (a crash, a bad
    config) is an error with its output. ``timeout``: seconds before the child is killed
    (subprocess.TimeoutExpired). ``tree``: the checkout whose package runs (an earlier commit's
    ``worktree`` for a side-by-side row)."""
    from ..sweep.pool import run_child
    (out / "summary.json").unlink(missing_ok=True)       # never read a stale one back
    log_path = out.parent / f".{out.name}.log"            # run's folder is emptied first
    code, wall = run_child("run", config, overrides, out, log=log_path, timeout=timeout,
                           cwd=tree)
    log = log_path.read_text()
    out.mkdir(parents=True, exist_ok=True)
    (out / "run.log").write_text(log)
    log_path.unlink(missing_ok=True)
    if not (out / "summary.json").exists():
        raise RuntimeError(f"{config} {overrides}: no summary.json (exit {code})\n"
                           f"{log[-2000:]}")
    return json.loads((out / "summary.json").read_text()), wall, log


def commit(rev: str = "HEAD") -> str:
    """The short hash of ``rev`` in the repository (what a results table says it measured)."""
    import subprocess
    return subprocess.run(["git", "rev-parse", "--short", rev], cwd=ROOT, check=True,
                          capture_output=True, text=True).stdout.strip()


def worktree(rev: str, under: Path) -> Path:
    """A checkout of ``rev`` at ``under``/base-<hash>, made once: the earlier tree a
    benchmark runs side by side with this one."""
    import subprocess
    sha = commit(rev)
    path = under / f"base-{sha}"
    if not path.exists():
        under.mkdir(parents=True, exist_ok=True)
        subprocess.run(["git", "worktree", "add", "--detach", str(path), sha], cwd=ROOT,
                       check=True, capture_output=True)
    return path


def merge_rows(results: Path, fresh: list[dict], order: list[str]) -> list[dict]:
    """``--only``: the rows of ``results`` (a results JSON) with ``fresh`` in place of, or
    beside, the rows of the same case, in the benchmark's ``order`` of cases; written back."""
    old = {r["case"]: r for r in json.loads(results.read_text())} if results.exists() else {}
    old.update({r["case"]: r for r in fresh})
    rows = sorted(old.values(), key=lambda r: order.index(r["case"])
                  if r["case"] in order else len(order))
    results.write_text(json.dumps(rows, indent=2, default=float))
    return rows


# The machine's speed on the day is read off the water dam break at H/Δx = 20, which every
# results file's day can run beside its own cases: this is its row in results_water.json.
CALIBRATION_CASE = "dam_break H/dx=20"


def _water_calibration_row() -> dict | None:
    """The water dam break at H/Δx = 20 in results_water.json, every day's yardstick."""
    water = json.loads((ROOT / "benchmarks" / "results_water.json").read_text())
    return next((r for r in water if r["case"] == CALIBRATION_CASE), None)


def calibration_factor(calibration: dict | None) -> float | None:
    """The day's run time of the water dam break at H/Δx = 20 over its row in
    results_water.json (``calibration_line``'s factor), None without either."""
    ref = _water_calibration_row() if calibration else None
    return calibration["run_s"] / ref["run_s"] if ref else None


def calibration_line(calibration: dict | None) -> list[str]:
    """How fast this machine ran the water dam break at H/Δx = 20 (``calibration``: a row
    with steps, run_s and particle_steps_per_s) against its row in results_water.json: the
    factor that puts a table measured on a slower or faster day beside the others."""
    ref = _water_calibration_row() if calibration else None
    if ref is None:
        return []
    return ["", f"The machine on the day: the water dam break at H/Δx = 20 ran "
            f"{calibration['steps']} steps in {calibration['run_s']:.1f} s here "
            f"({calibration['particle_steps_per_s'] / 1e6:.2f} M p-steps/s), against "
            f"{ref['run_s']:.1f} s ({ref['particle_steps_per_s'] / 1e6:.2f} M) in "
            "benchmarks/RESULTS_water.md: divide this table's times by "
            f"{calibration['run_s'] / ref['run_s']:.2f} to compare them with that table."]


def arguments(description: str, *, quick: str | None = None, only: str | None = None,
              extra=None) -> argparse.Namespace:
    """The command line every benchmark takes: ``--table-only`` (rewrite the tables from the
    stored results), ``--only TEXT`` (the rows whose case holds TEXT, merged into the stored
    ones) and ``--quick`` where the script has them (``quick``, ``only``: their help), and
    what ``extra`` (a function of the parser) adds."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--table-only", action="store_true",
                    help="rewrite the tables and figures from the stored results")
    if quick:
        ap.add_argument("--quick", action="store_true", help=quick)
    if only:
        ap.add_argument("--only", action="append", default=None, metavar="TEXT", help=only)
    if extra is not None:
        extra(ap)
    return ap.parse_args()


def markdown_table(header: list[str], rows: list[list]) -> list[str]:
    """A Markdown table's lines: the header, its rule, one line a row (cells as given)."""
    return (["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
            + ["| " + " | ".join(str(c) for c in row) + " |" for row in rows])
