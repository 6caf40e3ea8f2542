"""The run folder's guarantees without a run: one run per folder, whole files or none, rows
cut back to the last whole one, and reading errors that name the file."""
import errno
import os
import signal

import numpy as np
import pytest

from taichi_sph.io import run_folder
from taichi_sph.io.run_folder import (MARKER, CsvLog, RunFolder, RunFolderError, atomic_write,
                                      prepare, read_frame, read_text)


def test_a_new_folder_is_made_and_marked(tmp_path):
    out = prepare(tmp_path / "a" / "b")
    assert (out / MARKER).is_file() and (out / "frames").is_dir()


def test_a_non_empty_folder_is_refused_and_left_as_it_was(tmp_path):
    out = prepare(tmp_path / "run")
    (out / "summary.json").write_text("{}")
    with pytest.raises(RunFolderError) as info:
        prepare(out)
    assert "is not empty" in str(info.value) and "--overwrite" in str(info.value)
    assert str(out) in str(info.value)
    assert (out / "summary.json").read_text() == "{}"


def test_overwrite_empties_a_runs_folder_only(tmp_path):
    out = prepare(tmp_path / "run")
    (out / "frames" / "frame_00000.npz").write_bytes(b"old")
    (out / "summary.json").write_text("{}")
    prepare(out, overwrite=True)
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "frames"]
    assert not any((out / "frames").iterdir())

    mine = tmp_path / "notes"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious")
    with pytest.raises(RunFolderError) as info:
        prepare(mine, overwrite=True)
    assert "not a run's folder" in str(info.value)
    assert (mine / "thesis.tex").read_text() == "precious"


def test_a_file_or_a_path_under_one_is_refused(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    for path in (f, f / "under"):
        with pytest.raises(RunFolderError) as info:
            prepare(path)
        assert str(path) in str(info.value)


def test_an_unwritable_place_is_refused_in_one_line():
    with pytest.raises(RunFolderError) as info:     # read-only even for root
        prepare("/proc/taichi_sph_no_such_run")
    assert "cannot be made or written" in str(info.value)
    assert "\n" not in str(info.value)


def test_atomic_write_leaves_the_old_file_or_the_new_one(tmp_path):
    path = tmp_path / "summary.json"
    path.write_text("old")
    with pytest.raises(RunFolderError) as info:
        with atomic_write(path) as tmp:
            tmp.write_text("half")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert info.value.path == path and "No space left" in info.value.reason
    assert path.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]   # no temporary left
    with atomic_write(path) as tmp:
        tmp.write_text("new")
    assert path.read_text() == "new"


def test_a_frame_that_fails_is_not_listed_and_leaves_no_file(tmp_path, monkeypatch):
    folder = RunFolder(prepare(tmp_path / "run"))
    state = {"x": np.zeros((3, 2)), "p": np.ones(3)}
    folder.write_frame(0.0, "water", state)
    pvd = (tmp_path / "run" / "frames.pvd").read_text()

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    monkeypatch.setattr(run_folder, "write_vtu", full)
    with pytest.raises(RunFolderError):
        folder.write_frame(0.1, "water", state)
    assert (tmp_path / "run" / "frames.pvd").read_text() == pvd
    assert sorted(p.name for p in (tmp_path / "run" / "frames").iterdir()) == [
        "frame_00000.npz", "frame_00000.vtu"]
    assert folder.frame_count == 1 and "1 frame" in folder.listing()


def test_a_frame_reads_back_exactly_and_is_deflated(tmp_path):
    """write_npz's frame (zlib level 1, not numpy's savez_compressed) is an npz as np.load
    reads it: every array back bit for bit with its dtype and shape, the phase's name and
    the time among them, in less room than the raw arrays."""
    folder = RunFolder(prepare(tmp_path / "run"))
    rng = np.random.default_rng(5)
    state = {"x": np.round(rng.random((5000, 3)), 3), "v": np.zeros((5000, 3)),
             "rho": np.full(5000, 1000.0), "phase_code": np.arange(5000, dtype=np.int8) % 2,
             "erodible": np.arange(5000) % 3 == 0}
    path = folder.write_frame(0.25, "water", state)
    frame = read_frame(path)
    assert float(frame["time"]) == 0.25 and str(frame["phase"]) == "water"
    for name, value in state.items():
        assert frame[name].dtype == value.dtype and np.array_equal(frame[name], value), name
    raw = sum(v.nbytes for v in state.values())
    assert path.stat().st_size < 0.5 * raw


def test_a_csv_row_that_cannot_be_written_is_cut_back(tmp_path):
    log = CsvLog(tmp_path / "series.csv", ["time_s", "total_J"])
    log.write([0.0, 1.0])
    whole = (tmp_path / "series.csv").read_text()

    class Full:                          # a file whose disk fills in the middle of a row
        def __init__(self, f):
            self.f, self.closed = f, False

        def write(self, text):
            self.f.write(text[: len(text) // 2])
            self.f.flush()
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

        def __getattr__(self, name):
            return getattr(self.f, name)

    import csv
    log._file = Full(log._file)
    log._writer = csv.writer(log._file)
    with pytest.raises(RunFolderError):
        log.write([0.1, 2.0])
    log.close()
    assert (tmp_path / "series.csv").read_text() == whole


def test_reading_names_the_file_and_the_offset(tmp_path):
    bad = tmp_path / "config.toml"
    bad.write_bytes(b"# comment \xff\n")
    with pytest.raises(RunFolderError) as info:
        read_text(bad)
    assert str(bad) in str(info.value) and "offset 10" in str(info.value)

    frame = tmp_path / "frame_00000.npz"
    frame.write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(RunFolderError) as info:
        read_frame(frame)
    assert str(frame) in str(info.value) and "not a readable frame" in str(info.value)


def test_sigterm_and_sighup_raise_terminated_once_and_handlers_come_back():
    from taichi_sph.driver import Terminated, handle_termination
    before = signal.getsignal(signal.SIGTERM)
    for signum in (signal.SIGTERM, signal.SIGHUP):
        with pytest.raises(Terminated) as info:
            with handle_termination():
                os.kill(os.getpid(), signum)     # handled at the next bytecode
                for _ in range(10 ** 6):
                    pass
        assert info.value.signum == signum and isinstance(info.value, KeyboardInterrupt)
        assert str(info.value) == f"terminated by {signal.Signals(signum).name}"
    assert signal.getsignal(signal.SIGTERM) is before


def test_validate_on_a_folder_with_an_undecodable_file_says_which_in_one_line(tmp_path, capsys):
    """A run folder whose probes.csv holds a byte that is not UTF-8 (a disk error, an editor):
    exit 2 and one line naming the file and the byte's offset, no traceback."""
    from pathlib import Path

    from taichi_sph import cli
    repo = Path(__file__).resolve().parents[2]
    folder = prepare(tmp_path / "run")
    (folder / "config.toml").write_bytes((repo / "configs/dam_break.toml").read_bytes())
    (folder / "series.csv").write_text("time_s,total_J\n0,1\n")
    (folder / "probes.csv").write_bytes(b"time_s,P1_p_Pa\n0,1\n\xff,2\n")
    assert cli.main(["validate", str(folder)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert str(folder / "probes.csv") in err and "byte 0xff at offset 19" in err

    (folder / "config.toml").write_bytes(b"\x00\xff")
    assert cli.main(["validate", str(folder)]) == 2
    err = capsys.readouterr().err.strip()
    assert str(folder / "config.toml") in err and "offset 1" in err
