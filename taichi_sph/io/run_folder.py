"""The run folder: everything a run leaves behind, written as it goes.

Layout::

    RUN/.taichi_sph_run  marks the folder as a run's (what --overwrite may empty)
    RUN/config.toml      the resolved config (after --set), loadable as it is
    RUN/run.json         derived values, pass list, device and versions (at start)
    RUN/summary.json     counts, steps, times, rates, status and error metrics (at end)
    RUN/series.csv       energy, front, max speed against time
    RUN/probes.csv       probe samples (cases with probes)
    RUN/walls.vtu, .npy  the ghost particles (they never move)
    RUN/<case>_<colour>.mp4, .png, .gif   the video, its last picture (run --video, render)
    RUN/frames/frame_NNNNN.npz and .vtu, RUN/frames.pvd (open it in ParaView)
    RUN/checkpoint.npz   the whole state, for run --resume (driver/checkpoint.py)

A folder holds one run: a non-empty ``--out`` is refused unless it is a run's folder and
the caller asks to empty it (``overwrite``). Every whole file is written to a hidden
temporary name beside it and renamed into place (``atomic_write``), so a full disk or a
kill never leaves a truncated file under a real name; CSV rows are flushed as they are
written, and a row that cannot be written in full is cut back off. A write that fails
raises ``RunFolderError`` naming the path and the reason.
"""
from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import shutil
import zipfile
from pathlib import Path

import numpy as np
import tomli_w

from .vtk import write_pvd, write_vtu

MARKER = ".taichi_sph_run"


class RunFolderError(OSError):
    """A run folder (or a file in it) that cannot be made, written or read: the path and
    the reason, in one line."""

    def __init__(self, path: str | Path, reason: str):
        self.path, self.reason = Path(path), reason
        super().__init__(f"{path}: {reason}")

    def __str__(self) -> str:
        return f"{self.path}: {self.reason}"


def _reason(err: OSError) -> str:
    return err.strerror or str(err) or type(err).__name__


def temporary_name(path: Path) -> Path:
    """Where ``path`` is written before it is renamed into place: hidden, so no listing of
    frames or outputs ever picks it up."""
    return path.with_name(f".{path.name}.tmp")


@contextlib.contextmanager
def atomic_write(path: str | Path):
    """Yield a temporary path beside ``path`` to write the whole file to; on success it is
    renamed onto ``path`` (an atomic replace), on any failure removed, an OSError raised
    as RunFolderError naming ``path``."""
    path = Path(path)
    tmp = temporary_name(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException as err:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(err, OSError) and not isinstance(err, RunFolderError):
            raise RunFolderError(path, _reason(err)) from None
        raise


def refusal(path: str | Path, overwrite: bool = False) -> RunFolderError | None:
    """Why ``prepare`` would refuse ``path`` without touching it (None: it would not): a
    path that is a file or lies under one, or a non-empty folder, unless ``overwrite`` and
    it is a run's folder (it holds the marker, or the run.json of a run from before it)."""
    path = Path(path)
    for above in [path, *path.parents]:
        if above.exists():
            if not above.is_dir():
                return RunFolderError(path, "exists and is not a folder" if above == path
                                      else f"lies under {above}, which is a file")
            break
    if not path.is_dir():
        return None
    try:
        entries = sorted(p.name for p in path.iterdir())
    except OSError as err:
        return RunFolderError(path, f"cannot be read: {_reason(err)}")
    if not entries:
        return None
    visible = [e for e in entries if not e.startswith(".")] or entries
    shown = ", ".join(visible[:4]) + (", ..." if len(visible) > 4 else "")
    ours = MARKER in entries or "run.json" in entries
    if not overwrite:
        what = "another run" if ours else "files"
        return RunFolderError(path, f"is not empty: it holds {what} ({shown}); choose another "
                              "--out" + (", or --overwrite to empty it first" if ours else ""))
    if not ours:
        return RunFolderError(path, f"is not empty and is not a run's folder (no {MARKER} or "
                              f"run.json among {shown}): --overwrite empties run folders only")
    return None


def prepare(path: str | Path, overwrite: bool = False) -> Path:
    """Make ``path`` an empty run folder, marked as a run's, or raise RunFolderError: the
    folders ``refusal`` refuses, or one this process cannot write. With ``overwrite`` a
    run's folder is emptied first."""
    path = Path(path)
    refused = refusal(path, overwrite)
    if refused is not None:
        raise refused
    if path.is_dir():
        try:
            for entry in path.iterdir():
                if entry.is_dir() and not entry.is_symlink():
                    shutil.rmtree(entry)
                else:
                    entry.unlink()
        except OSError as err:
            raise RunFolderError(path, f"cannot be emptied: {_reason(err)}") from None
    try:
        (path / "frames").mkdir(parents=True, exist_ok=True)
        (path / MARKER).write_text("a taichi-sph run folder\n", encoding="utf-8")
    except OSError as err:
        raise RunFolderError(path, f"cannot be made or written: {_reason(err)}") from None
    return path


class CsvLog:
    """A CSV file written row by row and flushed, so a crash keeps what was logged; a batch
    of rows that cannot be written in full is cut back off (the file ends at its last whole
    row) and raises RunFolderError."""

    def __init__(self, path: Path, columns: list[str], at: int | None = None):
        """A new file with its header, or (``at``: a length in bytes, a resumed run's) the
        file as it was then, cut back to it, to append to."""
        self.path = path
        self.columns = columns
        try:
            if at is None:
                self._file = open(path, "w", newline="", encoding="utf-8")
            else:
                self._file = open(path, "r+", newline="", encoding="utf-8")
                self._file.truncate(at)
                self._file.seek(at)
        except OSError as err:
            raise RunFolderError(path, _reason(err)) from None
        self._writer = csv.writer(self._file)
        self._good = 0 if at is None else at
        if at is None:
            self.write_rows([columns], numbers=False)

    @property
    def length(self) -> int:
        """The file's length in bytes up to its last whole row."""
        return self._good

    def write(self, values) -> None:
        self.write_rows([values])

    def write_rows(self, rows, numbers: bool = True) -> None:
        if self._file.closed:
            return
        try:
            self._writer.writerows([[f"{float(v):.9g}" for v in row] for row in rows]
                                   if numbers else rows)
            self._file.flush()
            self._good = self._file.tell()
        except OSError as err:
            self._cut_back()
            raise RunFolderError(self.path, _reason(err)) from None

    def _cut_back(self) -> None:
        """Drop what was buffered or half-written after the last whole row, and close."""
        with contextlib.suppress(OSError, ValueError):
            os.truncate(self.path, self._good)
        with contextlib.suppress(OSError, ValueError):
            self._file.close()
        with contextlib.suppress(OSError, ValueError):
            os.truncate(self.path, self._good)

    def close(self) -> None:
        if not self._file.closed:
            try:
                self._file.close()
            except OSError:
                self._cut_back()


class RunFolder:
    """The writer of one run's folder (``prepare`` made it): each method writes whole
    files atomically and raises RunFolderError on failure."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.frames_dir = self.path / "frames"
        self._pvd_entries: list[tuple[float, str]] = []
        self.frame_count = 0

    def write_config(self, config_dict: dict) -> None:
        with atomic_write(self.path / "config.toml") as tmp, open(tmp, "wb") as fh:
            tomli_w.dump(config_dict, fh)

    def write_json(self, name: str, data: dict) -> Path:
        path = self.path / name
        write_json(path, data)
        return path

    def csv(self, name: str, columns: list[str], at: int | None = None) -> CsvLog:
        return CsvLog(self.path / name, columns, at)

    def state(self) -> dict:
        """Where the frames stand, for a checkpoint."""
        return {"frame_count": self.frame_count,
                "pvd": [[t, name] for t, name in self._pvd_entries]}

    def resume(self, state: dict) -> None:
        """The frames as a checkpoint left them: those written after it (and a stopped run's
        last-state frames) removed, the index back to its entries."""
        self.frame_count = int(state["frame_count"])
        self._pvd_entries = [(float(t), str(name)) for t, name in state["pvd"]]
        kept = {Path(name).stem for _, name in self._pvd_entries}
        for path in sorted(self.frames_dir.glob("frame_*")):
            if path.name.split(".")[0] not in kept:
                path.unlink()
        with atomic_write(self.path / "frames.pvd") as tmp:
            write_pvd(tmp, self._pvd_entries)

    def write_walls(self, x: np.ndarray) -> None:
        with atomic_write(self.path / "walls.vtu") as tmp:
            write_vtu(tmp, x)
        with atomic_write(self.path / "walls.npy") as tmp, open(tmp, "wb") as f:
            np.save(f, x)

    def write_frame(self, time: float, phase: str, state: dict[str, np.ndarray],
                    suffix: str = "") -> Path:
        """One frame: npz with every array of ``state`` plus the time, and a VTK copy, then
        the pvd index listing it. The frame is whole or absent: if any of its files fails,
        those already written are removed and the index is left as it was."""
        stem = f"frame_{self.frame_count:05d}{suffix}"
        npz, vtu = self.frames_dir / f"{stem}.npz", self.frames_dir / f"{stem}.vtu"
        try:
            with atomic_write(npz) as tmp, open(tmp, "wb") as f:
                write_npz(f, time=np.float64(time), phase=phase, **state)
            point_data = {k: v for k, v in state.items() if k not in ("x", "walls_x")}
            with atomic_write(vtu) as tmp:
                write_vtu(tmp, state["x"], point_data)
            entries = self._pvd_entries + [(time, f"frames/{stem}.vtu")]
            with atomic_write(self.path / "frames.pvd") as tmp:
                write_pvd(tmp, entries)
        except BaseException:
            for p in (npz, vtu):
                with contextlib.suppress(OSError):
                    p.unlink()
            raise
        self._pvd_entries = entries
        self.frame_count += 1
        return npz

    def listing(self) -> str:
        """What the folder holds, in a few words (for the message of a run that stops)."""
        names = sorted(p.name for p in self.path.iterdir()
                       if p.is_file() and not p.name.startswith(".")) if self.path.is_dir() else []
        frames = self.frame_count
        last = f", the last frames/{self._pvd_entries[-1][1].split('/')[-1][:-4]}.*" \
            if frames else ""
        return (", ".join(names) or "nothing") + f"; {frames} frame{'s' * (frames != 1)}{last}"


# zlib's level for the frames' npz: a frame of the 3D dam break's 203k water particles (x, v,
# ρ, p, m in float64) takes 0.3 s and 6.1 MB at level 1, 1.0 s and 5.7 MB through numpy's
# savez_compressed (level 6): over the 50 frames of its second of flow, a minute less
NPZ_LEVEL = 1


def write_npz(f, **arrays: np.ndarray) -> None:
    """``arrays`` into the open binary file ``f`` as an npz that ``np.load`` reads, each a
    ``NAME.npy`` member deflated at NPZ_LEVEL (numpy's savez_compressed has no level)."""
    with zipfile.ZipFile(f, "w", compression=zipfile.ZIP_DEFLATED,
                         compresslevel=NPZ_LEVEL) as archive:
        for name, value in arrays.items():
            with archive.open(f"{name}.npy", "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)


def write_json(path: str | Path, data: dict) -> None:
    """``data`` as indented JSON at ``path``, atomically (NaN and inf as null)."""
    with atomic_write(path) as tmp:
        tmp.write_text(json.dumps(_jsonable(data), indent=2) + "\n", encoding="utf-8")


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


# ---------------------------------------------------------------- reading a run folder
def frame_files(run_dir: str | Path, missing_ok: bool = False) -> list[Path]:
    """The run's frames (npz) in the order written, the last state of a run that stopped
    included; RunFolderError if it has none (an empty list with ``missing_ok``)."""
    files = sorted(Path(run_dir, "frames").glob("frame_*.npz"))
    if not files and not missing_ok:
        raise RunFolderError(Path(run_dir, "frames"), "holds no frame_*.npz: the run wrote no "
                             "frame (run.output_interval = 0, or it stopped before the first)")
    return files


def read_frame(path: str | Path, keys: tuple[str, ...] | None = None) -> dict[str, np.ndarray]:
    """The arrays ``keys`` (default: every one) of one frame's npz, or RunFolderError naming
    it and why it cannot be read."""
    try:
        with np.load(path, allow_pickle=False) as f:
            return {k: f[k] for k in (f.files if keys is None else keys)}
    except FileNotFoundError:
        raise RunFolderError(path, "missing") from None
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as err:
        raise RunFolderError(path, f"not a readable frame ({type(err).__name__}: {err})") from None


def read_text(path: str | Path) -> str:
    """A text file of a run folder (or a config), or RunFolderError naming it and, for bytes
    that are not UTF-8, the offset of the first."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise RunFolderError(path, "missing") from None
    except OSError as err:
        raise RunFolderError(path, _reason(err)) from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise RunFolderError(path, f"not UTF-8 text: byte 0x{data[err.start]:02x} at offset "
                             f"{err.start}") from None
