"""benchmarks/stability.judge on made-up run folders: what counts as a pass of the stress
suite (bounded to the end, or a clear stop with the last frame kept) and what does not."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from taichi_sph.bench import stress as stability

ROW = stability.Stress("dam_break test", "violent", "configs/dam_break.toml",
                       ("numerics.dx=0.06",))
MESSAGE = ("unstable at step 12, t = 0.0034 s: water particle 7 (a particle through a wall "
           "(past its first ghost layer)) at x = (1, 2) m, v = (3, 4) m/s")
INSTABILITY = {"step": 12, "time_s": 0.0034, "phase": "water", "particle": 7,
               "reason": "a particle through a wall (past its first ghost layer)"}


def _folder(tmp_path: Path, speeds=(0.0, 1.0), frame_time=None) -> Path:
    (tmp_path / "frames").mkdir()
    rows = "\n".join(f"{0.001 * k},1,1,1,3,1,{v},10" for k, v in enumerate(speeds))
    (tmp_path / "series.csv").write_text(
        "time_s,kinetic_J,potential_J,internal_J,total_J,front_x_m,max_speed_m_s,n_water\n"
        + rows + "\n")
    if frame_time is not None:
        np.savez(tmp_path / "frames" / "frame_00003_unstable.npz", time=frame_time)
    return tmp_path


def _completed(rise: float) -> dict:
    return {"status": "completed", "steps": 100, "simulated_time_s": 1.2,
            "wall_time_s": {"run": 1.0}, "mean_dt_s": 0.01,
            "metrics": {"energy": {"largest_rise_over_initial": rise}}}


def _unstable(with_fields=True) -> dict:
    return {"status": "unstable", "steps": 12, "simulated_time_s": 0.0034,
            "wall_time_s": {"run": 0.1}, "message": MESSAGE, "metrics": {},
            **({"instability": INSTABILITY} if with_fields else {})}


def test_a_run_that_ends_with_its_energy_bounded_passes(tmp_path):
    assert stability.judge(ROW, _folder(tmp_path), _completed(0.0))["ok"]


def test_a_run_whose_energy_grew_fails_though_it_ended(tmp_path):
    out = stability.judge(ROW, _folder(tmp_path), _completed(0.2))
    assert not out["ok"] and "energy rise" in out["why"]


def test_a_silent_nan_in_the_record_fails(tmp_path):
    assert not stability.judge(ROW, _folder(tmp_path, speeds=(0.0, float("nan"))),
                               _completed(0.0))["ok"]


def test_a_clear_stop_with_its_last_frame_passes(tmp_path):
    out = stability.judge(ROW, _folder(tmp_path, frame_time=0.0034), _unstable())
    assert out["ok"], out["why"]
    assert out["last_frame_time_s"] == 0.0034


def test_a_stop_without_its_last_frame_or_its_fields_fails(tmp_path):
    assert not stability.judge(ROW, _folder(tmp_path), _unstable())["ok"]
    other = tmp_path / "b"
    other.mkdir()
    assert not stability.judge(ROW, _folder(other, frame_time=0.0034),
                               _unstable(with_fields=False))["ok"]


def test_a_hang_fails():
    out = stability.judge(ROW, Path("/nonexistent"), None, hang=True)
    assert out["status"] == "hang" and not out["ok"]


def test_the_sweep_margin_is_the_largest_stable_factor():
    rows = [{"name": "a dt×1", "factor": 1.0, "status": "completed", "ok": True},
            {"name": "a dt×2", "factor": 2.0, "status": "completed", "ok": True},
            {"name": "a dt×3", "factor": 3.0, "status": "unstable", "ok": True}]
    assert list(stability.sweep_margins(rows)) == [("a", 2.0, 3.0)]
