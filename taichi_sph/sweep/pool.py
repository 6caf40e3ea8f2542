"""Running a sweep's runs: each a ``taichi-sph validate`` in a process of its own, into its own
run folder, on a local pool (``workers`` at once, each run with ``threads`` Taichi threads) or
as tasks of a Dask ``distributed`` cluster (a LocalCluster, or a scheduler's address). A run
whose folder already holds its finished result is not run again."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path
from typing import Callable, Iterable

# statuses of a run that ended by itself: its row stands; any other (interrupted,
# terminated, failed, none) is run again
FINISHED = ("completed", "unstable")
BOOKS = ".sweep"          # beside the run folders: each run's task, config and log, <label>.*


_RUNNING: set = set()        # the children running now (a stopped sweep stops them)


def cores() -> int:
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:              # not Linux
        return os.cpu_count() or 1


def books(out: Path, suffix: str) -> Path:
    """A run's bookkeeping file, kept out of its run folder (which ``--overwrite`` empties
    only when it holds a run's files alone): <sweep>/.sweep/<label><suffix>."""
    return out.parent / BOOKS / f"{out.name}{suffix}"


def finished_row(out: Path, task: dict) -> dict | None:
    """The row of a run already done in ``out`` for this same task (its summary finished and
    its metrics written), or None: it is to be run."""
    try:
        record = json.loads(books(out, ".json").read_text())
        if record.get("task") != task:
            return None
        summary = json.loads((out / "summary.json").read_text())
        metrics = json.loads((out / "metrics.json").read_text()) \
            if (out / "metrics.json").exists() else {}
    except (OSError, ValueError):
        return None
    if summary.get("status") not in FINISHED:
        return None
    if summary.get("status") == "completed" and not (out / "metrics.json").exists():
        return None
    return _row(task, summary, metrics, record.get("wall_s"), out, skipped=True)


def _row(task: dict, summary: dict, metrics: dict, wall: float | None, out: Path,
         skipped: bool = False) -> dict:
    wall_s = summary.get("wall_time_s", {})
    return {"label": task["label"], "values": task["values"], "status": summary.get("status"),
            "message": summary.get("message", ""), "steps": summary.get("steps"),
            "simulated_s": summary.get("simulated_time_s"),
            "particles": sum(summary.get("counts", {}).get(k, 0) for k in ("water", "soil")),
            "compile_s": wall_s.get("compile_and_first_step"), "run_s": wall_s.get("run"),
            "wall_s": wall,
            "particle_steps_per_s": summary.get("particle_steps_per_s"),
            "metrics": metrics, "run_dir": str(out), "skipped": skipped}


def run_child(command: str, config: str | Path, overrides: Iterable[str], out: Path, *,
              log: Path, timeout: float | None = None, cwd: Path | None = None) -> tuple[int, float]:
    """``python -m taichi_sph COMMAND CONFIG --out OUT --quiet --overwrite --set ...`` in a
    child process of its own (its compile time, threads and memory its own), its output into
    ``log``; returns its exit code and wall time. The one runner of the package: the sweep's
    runs and the benchmarks' rows (bench.harness.run_process) go through it. A sweep that is
    stopped stops the children running (``_RUNNING``)."""
    cmd = [sys.executable, "-m", "taichi_sph", command, str(config), "--out", str(out),
           "--quiet", "--overwrite"]
    for o in overrides:
        cmd += ["--set", o]
    log.parent.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    with open(log, "w") as fh:
        child = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, text=True, cwd=cwd)
        _RUNNING.add(child)
        try:
            returncode = child.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
            raise
        finally:
            _RUNNING.discard(child)
    return returncode, time.perf_counter() - start


def run_one(task: dict) -> dict:
    """One run: ``task`` holds its label, values, the config's TOML text (resolved, so that a
    worker on another machine needs no file of ours), the folder and the threads. Runs
    ``python -m taichi_sph validate`` in a child process and returns the row; a folder that
    holds this task finished already is read, not run."""
    out = Path(task["out"])
    ask = {k: task[k] for k in ("label", "values", "config_toml")}
    done = finished_row(out, ask)
    if done is not None:
        return done
    books(out, "").parent.mkdir(parents=True, exist_ok=True)
    config = books(out, ".toml")
    config.write_text(task["config_toml"])
    returncode, wall = run_child("validate", config, [f"run.cpu_threads={task['threads']}"],
                                 out, log=books(out, ".log"), timeout=task.get("timeout"))
    if returncode < 0 or returncode in (130, 143, 129):     # stopped by a signal: no record
        raise RuntimeError(f"{task['label']}: stopped (exit {returncode})")
    books(out, ".json").write_text(json.dumps({"task": ask, "wall_s": wall}))
    try:
        summary = json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        summary = {"status": "failed", "message": f"exit {returncode}: "
                   f"{books(out, '.log').read_text()[-500:]}"}
    metrics = json.loads((out / "metrics.json").read_text()) \
        if (out / "metrics.json").exists() else {}
    return _row(ask, summary, metrics, wall, out)


def run_local(tasks: list[dict], workers: int, on_row: Callable[[dict], None]) -> None:
    """The tasks ``workers`` at a time, each in a child process (the threads here only wait
    on them); ``on_row`` is called with each row as it comes. Stopped (Ctrl-C, SIGTERM), it
    starts nothing more and stops the runs going on, which keep their folders as a stopped
    run does (and run again when the sweep is started again)."""
    pool = ThreadPoolExecutor(max_workers=max(1, workers))
    try:
        for future in as_completed([pool.submit(run_one, t) for t in tasks]):
            on_row(future.result())
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        for child in list(_RUNNING):
            child.terminate()
        for child in list(_RUNNING):
            try:
                child.wait(timeout=60)
            except subprocess.TimeoutExpired:
                child.kill()
        raise
    pool.shutdown()


def run_dask(tasks: list[dict], workers: int, on_row: Callable[[dict], None],
             scheduler: str | None = None) -> None:
    """The tasks on a Dask ``distributed`` cluster: a LocalCluster of ``workers`` processes
    of one thread each, or the scheduler at ``scheduler`` (tcp://host:port); each task runs
    one run (``run_one``) where a worker takes it."""
    try:
        from distributed import Client, LocalCluster, as_completed as dask_completed
    except ImportError as err:
        raise RuntimeError("--scheduler needs Dask's distributed: pip install "
                           "'taichi-sph[cluster]'") from err
    cluster = None
    if scheduler in (None, "local-cluster"):
        cluster = LocalCluster(n_workers=max(1, workers), threads_per_worker=1,
                               processes=True, dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        futures = [client.submit(run_one, t, key=f"taichi-sph-{t['label']}", pure=False)
                   for t in tasks]
        for future in dask_completed(futures):
            on_row(future.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_tasks(tasks: Iterable[dict], workers: int, on_row, scheduler: str | None) -> None:
    """Local pool (``scheduler`` None) or Dask (``local-cluster`` or an address)."""
    tasks = list(tasks)
    if scheduler is None:
        run_local(tasks, workers, on_row)
    else:
        run_dask(tasks, workers, on_row, scheduler)
