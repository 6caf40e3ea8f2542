"""Faults a run meets, from the command line: a reused --out, a kill, a full disk, Ctrl-C in
the compile, a folder that cannot be made, a backend that is absent, too many threads. Each
ends with one line and exit != 0, no traceback, and a folder whose every listed file is
whole, which validate reads or says in one line why it cannot."""
import contextlib
import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import meshio
from conftest import signalled_run

pytestmark = pytest.mark.physics
REPO = Path(__file__).resolve().parents[2]
TINY = ["--quiet", "--set", "numerics.dx=0.05", "--set", "run.end_time=0.05",
        "--set", "run.output_interval=0.025"]


def _one_line_no_traceback(proc):
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.stderr.strip(), "no message"


def _listed_frames_are_whole(out: Path) -> list[Path]:
    """Every frame frames.pvd lists exists and parses, with its npz; no temporary is left."""
    import xml.etree.ElementTree as ET
    listed = [out / d.get("file") for d in ET.parse(out / "frames.pvd").iter("DataSet")]
    for vtu in listed:
        meshio.read(vtu)
        with np.load(vtu.with_suffix(".npz")) as f:
            assert f["x"].shape[1] == 2
    assert not list(out.rglob("*.tmp"))
    return listed


def test_a_second_run_into_the_same_folder_is_refused_unless_overwrite(tmp_path, cli):
    out = tmp_path / "db"
    assert cli("run", "configs/dam_break.toml", "--out", str(out),
               *TINY[:-2], "--set", "run.output_interval=0.01").returncode == 0
    first = json.loads((out / "summary.json").read_text())
    start = time.perf_counter()
    again = cli("run", "configs/dam_break.toml", "--out", str(out), *TINY)
    assert again.returncode == 2 and time.perf_counter() - start < 30
    _one_line_no_traceback(again)
    assert str(out) in again.stderr and "not empty" in again.stderr
    assert "--overwrite" in again.stderr and "[Taichi]" not in again.stdout + again.stderr
    assert json.loads((out / "summary.json").read_text()) == first      # untouched

    over = cli("run", "configs/dam_break.toml", "--out", str(out), "--overwrite", *TINY,
               "--set", "run.end_time=0.02")
    assert over.returncode == 0, over.stderr
    summary = json.loads((out / "summary.json").read_text())
    listed = _listed_frames_are_whole(out)
    frames = sorted((out / "frames").glob("frame_*.npz"))
    assert len(frames) == len(listed) == summary["frames"] < first["frames"]
    times = [float(np.load(f)["time"]) for f in frames]
    assert max(times) <= summary["simulated_time_s"] + 1e-12 < 0.05   # none of the first run's


@pytest.mark.parametrize("where", ["a file", "under a file", "read-only"])
def test_an_out_that_cannot_be_a_folder_is_refused_in_one_line(tmp_path, cli, where):
    f = tmp_path / "file"
    f.write_text("x")
    out = {"a file": f, "under a file": f / "run",
           "read-only": Path("/proc/taichi_sph_no_such_run")}[where]
    proc = cli("run", "configs/dam_break.toml", "--out", str(out), *TINY)
    assert proc.returncode == 2
    _one_line_no_traceback(proc)
    assert str(out) in proc.stderr and f.read_text() == "x"


def test_a_refused_backend_leaves_no_folder(tmp_path, cli):
    import taichi as ti
    with contextlib.suppress(Exception):
        ti.init(arch=ti.cuda)
        if ti.lang.impl.current_cfg().arch == ti.cuda:
            pytest.skip("this machine has CUDA")
    out = tmp_path / "cuda"
    proc = cli("run", "configs/dam_break.toml", "--out", str(out), "--arch", "cuda", *TINY)
    assert proc.returncode == 2
    _one_line_no_traceback(proc)
    assert not out.exists()


def test_more_threads_than_cores_are_refused_before_any_thread_starts(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "taichi_sph", "run", "configs/dam_break.toml",
                           "--out", str(tmp_path / "t"), "--set", "run.cpu_threads=100000",
                           *TINY], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    _one_line_no_traceback(proc)
    assert "run.cpu_threads = 100000" in proc.stderr and not (tmp_path / "t").exists()


def test_sigterm_stops_the_run_as_ctrl_c_does_and_keeps_what_it_wrote(tmp_path, cli):
    out = tmp_path / "term"
    code, err, took = signalled_run(out, signal.SIGTERM, "run.output_interval=0.01")
    assert code == 128 + signal.SIGTERM, err
    # within 10 s, a checkpoint included: the first one compiles its copy kernels (47 fields
    # of the dam break, 1.7 s on an idle machine; 6 s with the suite beside it)
    assert took < 10 and "Traceback" not in err
    assert (out / "checkpoint.npz").is_file()
    assert "terminated by SIGTERM" in err and f"the run folder {out} keeps" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "terminated" and summary["steps"] > 0
    listed = _listed_frames_are_whole(out)
    assert listed[-1].name.endswith("_terminated.vtu") and len(listed) == summary["frames"]
    assert cli("validate", str(out)).returncode == 0


def test_a_write_that_fails_stops_the_run_with_a_failed_summary(tmp_path, monkeypatch):
    """The third frame's npz meets a full disk: the run stops naming the path and the
    reason, its summary says failed, and the index lists the two whole frames."""
    from taichi_sph.config import load_config
    from taichi_sph.driver import run_case
    from taichi_sph.io import run_folder
    from taichi_sph.io.run_folder import RunFolderError

    real, calls = run_folder.write_npz, []

    def fills_up(f, **arrays):
        calls.append(1)
        if len(calls) == 3:
            f.write(b"PK\x03\x04 half a frame")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(f, **arrays)
    monkeypatch.setattr(run_folder, "write_npz", fills_up)
    cfg = load_config(REPO / "configs/dam_break.toml", ["numerics.dx=0.05", "run.end_time=0.1",
                                                        "run.output_interval=0.02"])
    out = tmp_path / "full"
    with pytest.raises(RunFolderError) as info:
        run_case(cfg, out, progress=False)
    assert info.value.path == out / "frames" / "frame_00002.npz"
    assert "No space left on device" in str(info.value) and info.value.summary_written
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["failure"]["path"].endswith("00002.npz")
    assert summary["frames"] == 2 and len(_listed_frames_are_whole(out)) == 2
    assert not (out / "frames" / "frame_00002.npz").exists()
    assert "2 frames" in info.value.kept


@pytest.mark.parametrize("where", ["__init__", "step"])
def test_ctrl_c_in_the_compile_says_what_it_kept(tmp_path, monkeypatch, capsys, where):
    """Ctrl-C while the fields are made (``__init__``) or the first step compiles."""
    from taichi_sph import cli
    from taichi_sph.solver.simulation import Simulation

    def interrupted(self, *args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(Simulation, where, interrupted)
    out = tmp_path / "early"
    from taichi_sph.io.run_folder import RunFolder
    write_frame, summary_first = RunFolder.write_frame, []

    def last_state(self, time, phase, state, suffix=""):
        if suffix:          # a kill during this write would still find the summary
            summary_first.append((out / "summary.json").is_file())
        return write_frame(self, time, phase, state, suffix)
    monkeypatch.setattr(RunFolder, "write_frame", last_state)
    code = cli.main(["run", "configs/dam_break.toml", "--out", str(out), *TINY])
    err = capsys.readouterr().err
    assert code == 130 and "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["steps"] == 0
    kept = err.split("keeps ", 1)[1]
    for name in ("config.toml", "run.json", "summary.json") + (("series.csv",) if where == "step"
                                                               else ()):
        assert name in kept and (out / name).is_file()
    promised = [w.rstrip(".*,;") for w in kept.split() if w.startswith("frames/")]
    for stem in promised:
        assert list(out.glob(stem + ".*")), stem
    assert summary_first == ([True] if where == "step" else [])
    if summary["frames"]:
        assert summary["frames"] == len(_listed_frames_are_whole(out))
    else:
        assert not (out / "frames.pvd").exists() and "0 frames" in kept
    assert cli.main(["validate", str(out)]) in (0, 2)          # read, or one line why not
    assert "Traceback" not in capsys.readouterr().err


def _mount_tmpfs(where: Path, size: str) -> bool:
    where.mkdir()
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)],
                          capture_output=True)
    return proc.returncode == 0


def test_a_full_disk_ends_in_one_line_and_a_folder_validate_can_read(tmp_path, cli):
    disk = tmp_path / "disk"
    if not _mount_tmpfs(disk, "400k"):
        pytest.skip("cannot mount a small tmpfs here (the in-process test above covers it)")
    try:
        out = disk / "run"
        proc = cli("run", "configs/dam_break.toml", "--out", str(out), "--quiet",
                   "--set", "numerics.dx=0.05", "--set", "run.end_time=2.0",
                   "--set", "run.output_interval=0.002")
        assert proc.returncode == 4, proc.stderr
        _one_line_no_traceback(proc)
        assert "No space left on device" in proc.stderr and str(out) in proc.stderr
        _listed_frames_are_whole(out)
        summary = out / "summary.json"
        assert (summary.is_file() and json.loads(summary.read_text())["status"] == "failed") \
            or "summary.json could not be written either" in proc.stderr
        for command in ("validate", "render"):
            again = cli(command, str(out))
            assert again.returncode in (0, 2, 4) and "Traceback" not in again.stderr, command
    finally:
        subprocess.run(["umount", str(disk)], capture_output=True)
