"""Sweeps of constants: ``taichi-sph sweep CONFIG --vary KEY=V1,V2,... --out DIR`` runs every
combination (or, ``--zip``, the paired values), each a ``validate`` in a process of its own
and a run folder of its own under DIR, on a local pool (a run per core, each with its share
of the threads) or a Dask ``distributed`` cluster; it writes the table (sweep.csv,
sweep.md) and figures. Started again, it runs only what is missing."""
from __future__ import annotations

import json
import time
from pathlib import Path

from ..config import ConfigError, load_config
from ..config.parse import config_to_dict
from .plan import SweepRun, Varied, describe, parse_vary, plan_runs, same_sweep
from .pool import cores, run_tasks
from .report import choose_metrics, write_figures, write_tables

__all__ = ["SweepRun", "Varied", "parse_vary", "plan_runs", "run_sweep"]


def _toml(cfg) -> str:
    import tomli_w
    return tomli_w.dumps(config_to_dict(cfg))


def run_sweep(config: str | Path, varied: list[Varied], out: str | Path, *,
              fixed: list[str] = (), paired: bool = False, workers: int = 0,
              threads: int = 0, scheduler: str | None = None, metrics: list[str] = (),
              command: str = "taichi-sph sweep", log=print) -> list[dict]:
    """Run the sweep into ``out``; returns its rows in the plan's order. ``workers``: runs at
    once (0: a run per core); ``threads``: Taichi threads of each (0: the cores shared
    among the workers); ``scheduler``: None for the local pool, ``local-cluster`` or a Dask
    scheduler's address."""
    out = Path(out)
    runs = plan_runs(config, varied, list(fixed), paired)
    plan = describe(config, runs, paired)
    record = out / "sweep.json"
    if record.exists() and not same_sweep(record, plan):
        raise ConfigError("--out", str(out), "a new folder, or this same sweep's folder to "
                          "go on with it: it holds another sweep (its sweep.json)")
    out.mkdir(parents=True, exist_ok=True)
    record.write_text(json.dumps(plan, indent=2))
    n = cores()
    workers = workers or n
    threads = threads or max(1, n // workers)
    tasks = [{"label": r.label, "values": r.values, "threads": threads,
              "config_toml": _toml(load_config(config, list(r.overrides))),
              "out": str(out / r.label)} for r in runs]
    log(f"sweep: {len(tasks)} runs, {workers} at once with {threads} thread(s) each"
        + (f", on Dask ({scheduler})" if scheduler else "") + f" -> {out}")
    rows: dict[str, dict] = {}
    start = time.perf_counter()

    def on_row(row: dict) -> None:
        rows[row["label"]] = row
        how = "done before" if row["skipped"] else f"{row['wall_s']:.1f} s"
        log(f"  [{len(rows)}/{len(tasks)}] {row['label']}: {row['status']} ({how})")

    run_tasks(tasks, workers, on_row, scheduler)
    ordered = [rows[r.label] for r in runs]
    keys = [v.key for v in varied]
    chosen = choose_metrics(ordered, list(metrics))
    csv_path, md_path = write_tables(ordered, keys, chosen, out, command)
    figures = write_figures(ordered, keys, chosen, out)
    log(f"sweep: {sum(not r['skipped'] for r in ordered)} run, "
        f"{sum(r['skipped'] for r in ordered)} done before, in "
        f"{time.perf_counter() - start:.1f} s -> {csv_path}, {md_path}"
        + (f", {len(figures)} figures" if figures else ""))
    return ordered
