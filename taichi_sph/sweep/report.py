"""A sweep's results: a table of every run (sweep.csv, sweep.md) with its settings, status,
wall time, particle-steps per second and chosen metrics, and figures of each metric against
the varied key (and, where the spacing is varied, error against run time with its Pareto
front)."""
from __future__ import annotations

import csv
import math
from pathlib import Path

from ..io.run_folder import atomic_write

# what a table holds of a run besides its values and metrics
COLUMNS = ("label", "status", "steps", "particles", "wall_s", "compile_s", "run_s",
           "particle_steps_per_s")
MARKDOWN_METRICS = 6          # the Markdown table's metric columns at most (the CSV has all)


def flatten(metrics: dict, prefix: str = "") -> dict[str, float]:
    """The numeric leaves of a metrics dict by dotted key (``probes.P1.first_peak_error``)."""
    out = {}
    for key, value in metrics.items():
        name = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, dict):
            out.update(flatten(value, name))
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            out[name] = float(value)
    return out


def choose_metrics(rows: list[dict], wanted: list[str]) -> list[str]:
    """The metric keys a table shows: those ``wanted`` names (a key, or a prefix that takes
    every key under it), or by default every error and RMSE the runs measured."""
    seen: list[str] = []
    for row in rows:
        for key in flatten(row.get("metrics") or {}):
            if key not in seen:
                seen.append(key)
    if wanted:
        return [k for k in seen
                if any(k == w or k.startswith(w.rstrip(".") + ".") for w in wanted)]
    last = lambda k: k.rsplit(".", 1)[-1]
    return [k for k in seen if "error" in last(k) or last(k) == "rmse"]


def _cell(value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def write_tables(rows: list[dict], keys: list[str], metrics: list[str], out: Path,
                 command: str) -> tuple[Path, Path]:
    """sweep.csv (every metric chosen) and sweep.md (the first MARKDOWN_METRICS) in ``out``,
    a line a run in the sweep's order."""
    header = ["label"] + keys + list(COLUMNS[1:]) + metrics
    lines = []
    for row in rows:
        flat = flatten(row.get("metrics") or {})
        lines.append([row["label"]] + [row["values"][k] for k in keys]
                     + [row.get(c) for c in COLUMNS[1:]] + [flat.get(m) for m in metrics])
    path_csv = out / "sweep.csv"
    with atomic_write(path_csv) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for line in lines:
            w.writerow([_cell(c) for c in line])
    shown = header[:len(header) - len(metrics) + MARKDOWN_METRICS]
    md = [f"# Sweep: {len(rows)} runs", "", f"Made by `{command}`.", "",
          "| " + " | ".join(shown) + " |", "|" + "---|" * len(shown)]
    md += ["| " + " | ".join(_cell(c) for c in line[:len(shown)]) + " |" for line in lines]
    if len(metrics) > MARKDOWN_METRICS:
        md += ["", f"{len(metrics) - MARKDOWN_METRICS} more metrics in sweep.csv."]
    path_md = out / "sweep.md"
    with atomic_write(path_md) as tmp:
        Path(tmp).write_text("\n".join(md) + "\n", encoding="utf-8")
    return path_csv, path_md


def _file_part(text: str) -> str:
    """A metric's key as part of a file name: letters, digits, - and _ kept, the rest _."""
    return "".join(c if (c.isascii() and c.isalnum()) or c in "-_" else "_" for c in text)[:120]


def pareto(points: list[tuple[float, float]]) -> list[int]:
    """The indices of the points (cost, error) that no other point beats in both."""
    best = []
    for i, (c, e) in enumerate(points):
        if not any((c2 <= c and e2 <= e) and (c2 < c or e2 < e) for c2, e2 in points):
            best.append(i)
    return best


def write_figures(rows: list[dict], keys: list[str], metrics: list[str], out: Path,
                  most: int = 6) -> list[Path]:
    """sweep_<metric>.png: each of the first ``most`` metrics against the first varied key, a
    line for each setting of the others; and where numerics.dx is varied,
    sweep_cost.png: each metric's error against the run's wall time, the Pareto front
    joined."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    done = [r for r in rows if r.get("status") in ("completed", "unstable")]
    if not done or not keys:
        return []
    flat = [flatten(r.get("metrics") or {}) for r in done]      # once a run
    x_key, others = keys[0], keys[1:]
    written = []
    for metric in metrics[:most]:
        fig = Figure(figsize=(6.4, 4.0))
        FigureCanvasAgg(fig)
        ax = fig.add_subplot(1, 1, 1)
        groups: dict[tuple, list] = {}
        for r, m in zip(done, flat):
            y = m.get(metric)
            if y is not None and isinstance(r["values"][x_key], (int, float)):
                groups.setdefault(tuple(r["values"][k] for k in others), []).append(
                    (r["values"][x_key], y))
        if not groups:
            continue
        for other, pts in groups.items():
            pts.sort()
            label = ", ".join(f"{k.rsplit('.', 1)[-1]} = {v}" for k, v in zip(others, other))
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=label or None)
        ax.set_xlabel(x_key)
        ax.set_ylabel(metric)
        ax.grid(True, alpha=0.3)
        if others:
            ax.legend(fontsize="small")
        fig.tight_layout()
        path = out / f"sweep_{_file_part(metric)}.png"
        with atomic_write(path) as tmp:
            fig.savefig(tmp, format="png", dpi=110)
        written.append(path)
    if "numerics.dx" in keys and metrics:
        fig = Figure(figsize=(6.4, 4.0))
        FigureCanvasAgg(fig)
        ax = fig.add_subplot(1, 1, 1)
        for metric in metrics[:most]:
            pts = [(r["wall_s"], abs(m[metric])) for r, m in zip(done, flat)
                   if r.get("wall_s") and metric in m]
            if not pts:
                continue
            line, = ax.plot([p[0] for p in pts], [p[1] for p in pts], "o", label=metric)
            front = sorted(pts[i] for i in pareto(pts))
            ax.plot([p[0] for p in front], [p[1] for p in front], "-", color=line.get_color())
        ax.set_xscale("log")
        ax.set_xlabel("wall time of the run, s")
        ax.set_ylabel("|error|")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small")
        fig.tight_layout()
        path = out / "sweep_cost.png"
        with atomic_write(path) as tmp:
            fig.savefig(tmp, format="png", dpi=110)
        written.append(path)
    return written
