"""Videos from the command line: run --video, render RUN_DIR, and nothing of the renderer in a
run that asks for no video."""
import json
import subprocess
import sys

import imageio.v2 as imageio
import numpy as np
import pytest

pytestmark = pytest.mark.physics

TINY = ["--set", "numerics.dx=0.05", "--set", "run.end_time=0.2",
        "--set", "run.output_interval=0.02", "--set", "render.frame_interval=0.02"]



def _frames(path):
    reader = imageio.get_reader(path)
    try:
        return [im for im in reader]
    finally:
        reader.close()


def test_run_with_video_writes_an_mp4_and_a_still_as_it_runs(tmp_path, cli):
    out = tmp_path / "db"
    proc = cli("run", "configs/dam_break.toml", "--out", str(out), "--quiet", "--video",
                "--backend", "headless", "--width", "320", *TINY)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    video = summary["video"]
    assert video["backend"] == "headless" and video["frames"] == 11      # t = 0, 0.02, ..., 0.2
    frames = _frames(out / "dam_break_pressure.mp4")
    assert len(frames) == 11 and frames[0].shape[1] == 320
    assert (out / "dam_break_pressure.png").stat().st_size > 2000
    # the water moves: the first and last pictures differ
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).mean() > 1.0


def test_render_draws_saved_frames_with_a_field_a_gif_and_the_plots(tmp_path, cli):
    out = tmp_path / "db"
    assert cli("run", "configs/dam_break.toml", "--out", str(out), "--quiet", *TINY).returncode == 0
    assert not list(out.glob("*.mp4"))            # no video asked for, none written
    proc = cli("render", str(out), "--backend", "headless", "--color-by", "speed", "--gif",
                "--width", "256", "--fps", "10")
    assert proc.returncode == 0, proc.stderr
    assert len(_frames(out / "dam_break_speed.mp4")) == 11
    assert len(imageio.mimread(out / "dam_break_speed.gif")) == 11
    assert (out / "dam_break_speed.png").is_file()
    assert (out / "pressure_P1.png").is_file()        # the comparison plots come with it
    assert "plot:" in proc.stdout


def test_render_refuses_a_folder_that_is_not_a_run_and_keys_outside_render(tmp_path, cli):
    proc = cli("render", str(tmp_path))
    assert proc.returncode == 2 and "not a run folder" in proc.stderr
    out = tmp_path / "db"
    assert cli("run", "configs/dam_break.toml", "--out", str(out), "--quiet", *TINY).returncode == 0
    proc = cli("render", str(out), "--set", "numerics.dx=0.01")
    assert proc.returncode == 2 and "render.* keys only" in proc.stderr
    proc = cli("render", str(out), "--set", "render.fps=-1")
    assert proc.returncode == 2 and "render.fps" in proc.stderr


def test_a_run_without_video_never_imports_the_renderer(tmp_path):
    code = ("import sys; from taichi_sph.config import load_config; "
            "from taichi_sph.driver import run_case; "
            "cfg = load_config('configs/dam_break.toml', ['numerics.dx=0.05', "
            "'run.end_time=0.02', 'run.output_interval=0.01']); "
            f"run_case(cfg, {str(tmp_path / 'r')!r}, progress=False); "
            "print(sorted(m for m in sys.modules if m.startswith('taichi_sph.render')))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "[]"


def test_an_unstable_run_keeps_its_video_up_to_the_failure(tmp_path, cli):
    out = tmp_path / "bad"
    proc = cli("run", "configs/dam_break.toml", "--out", str(out), "--quiet", "--video",
                "--backend", "headless", "--width", "160",
                "--set", "numerics.dx=0.05", "--set", "materials.water.sound_speed_m_s=1.0",
                "--set", "run.end_time=2.0", "--set", "run.output_interval=0.05")
    assert proc.returncode == 3
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "unstable" and summary["video"]["frames"] >= 2
    assert len(_frames(out / "dam_break_pressure.mp4")) == summary["video"]["frames"]
