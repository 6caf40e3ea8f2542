"""The run folder: everything a run leaves behind, written as it goes.

Layout::

    RUN/config.toml      the resolved config (after --set), loadable as it is
    RUN/run.json         derived values, pass list, device and versions (at start)
    RUN/summary.json     counts, steps, times, rates, status and error metrics (at end)
    RUN/series.csv       energy, front, max speed against time
    RUN/probes.csv       probe samples (cases with probes)
    RUN/walls.vtp, .npy  the ghost particles (they never move)
    RUN/<case>_<colour>.mp4, .png, .gif   the video, its last picture (run --video, render)
    RUN/frames/frame_NNNNN.npz and .vtp, RUN/frames.pvd (open it in ParaView)

CSV rows are flushed as they are written and frames are complete files, so a run
that fails keeps everything up to its last step.
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from . import toml_writer
from .vtk import write_pvd, write_vtp


class CsvLog:
    """A CSV file written row by row and flushed, so a crash keeps what was logged."""

    def __init__(self, path: Path, columns: list[str]):
        self.path = path
        self.columns = columns
        self._file = open(path, "w", newline="", encoding="utf-8")
        self._writer = csv.writer(self._file)
        self._writer.writerow(columns)

    def write(self, values) -> None:
        self.write_rows([values])

    def write_rows(self, rows) -> None:
        self._writer.writerows([[f"{float(v):.9g}" for v in row] for row in rows])
        self._file.flush()

    def close(self) -> None:
        if not self._file.closed:
            self._file.close()


class RunFolder:
    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.frames_dir = self.path / "frames"
        self.frames_dir.mkdir(parents=True, exist_ok=True)
        self._pvd_entries: list[tuple[float, str]] = []
        self.frame_count = 0

    def write_config(self, config_dict: dict) -> None:
        toml_writer.dump(config_dict, self.path / "config.toml")

    def write_json(self, name: str, data: dict) -> Path:
        path = self.path / name
        path.write_text(json.dumps(_jsonable(data), indent=2) + "\n", encoding="utf-8")
        return path

    def csv(self, name: str, columns: list[str]) -> CsvLog:
        return CsvLog(self.path / name, columns)

    def write_walls(self, x: np.ndarray) -> None:
        write_vtp(self.path / "walls.vtp", x)
        np.save(self.path / "walls.npy", x)

    def write_frame(self, time: float, phase: str, state: dict[str, np.ndarray],
                    suffix: str = "") -> Path:
        """One frame: npz with every array of ``state`` plus the time, and a VTK copy."""
        stem = f"frame_{self.frame_count:05d}{suffix}"
        npz = self.frames_dir / f"{stem}.npz"
        np.savez_compressed(npz, time=np.float64(time), phase=phase, **state)
        point_data = {k: v for k, v in state.items() if k not in ("x", "walls_x")}
        write_vtp(self.frames_dir / f"{stem}.vtp", state["x"], point_data, {"TIME": time})
        self._pvd_entries.append((time, f"frames/{stem}.vtp"))
        write_pvd(self.path / "frames.pvd", self._pvd_entries)
        self.frame_count += 1
        return npz


def _jsonable(value):
    """JSON-safe copies: numpy scalars to Python, NaN/inf to None (JSON has neither)."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
