"""What a newcomer meets first: ``taichi-sph`` alone lists the shipped cases, and
``validate`` prints a short verdict (measure, value, reference, error), naming the
measures a short run could not take, while metrics.json keeps them all."""
import tomllib

from conftest import CONFIGS
from taichi_sph.cli import main
from taichi_sph.validation.verdict import not_measured, rows, table


def test_taichi_sph_alone_lists_every_shipped_case(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    shipped = sorted(CONFIGS.rglob("*.toml"))
    assert len(shipped) >= 14
    for path in shipped:
        description = tomllib.loads(path.read_text(encoding="utf-8"))["case"]["description"]
        line = next(l for l in out.splitlines() if str(path.relative_to(CONFIGS.parent)) in l)
        assert description in line
    assert "taichi-sph run configs/dam_break.toml" in out


PROBE = {"sim": {"impact_time": 2.41, "first_peak": 1.10, "first_peak_time": 2.5,
                 "plateau_mean": 0.62, "plateau_std": 0.1},
         "ref": {"impact_time": 2.45, "first_peak": 1.0, "first_peak_time": 2.5,
                 "plateau_mean": 0.5, "plateau_std": 0.1},
         "impact_time_error": -0.04, "first_peak_error": 0.1, "plateau_error": 0.24,
         "rmse_window": 0.1, "rmse_n_points": 40}


def test_the_verdict_has_a_row_a_headline_measure():
    metrics = {"probes": {"P1": PROBE},
               "energy": {"initial_J": 1.0, "final_J": 0.9, "largest_rise_over_initial": 0.0,
                          "largest_step_rise_over_initial": 0.0}}
    dry = {**PROBE, "sim": {**PROBE["sim"], "impact_time": float("nan")}}
    metrics["probes"]["P2"] = dry                       # a short run: the flow never got there
    got = {r.measure: r for r in rows(metrics)}
    assert got["P1: first peak · plateau (p/ρgH) · impact (T)"][1:] == (
        "1.1 · 0.62 · 2.41", "1 · 0.5 · 2.45", "+10.0% · +24.0% · -0.04")
    assert "P2" not in " ".join(got)
    assert not_measured(metrics) == [("probes P2", "no impact before the run's end")]
    assert got["energy: largest rise over |E0|"].value == "+0.0%"
    assert "energy: largest rise over |E0|" not in {r.measure for r in rows(metrics, inflow=True)}
    text = table(metrics)
    assert text.splitlines()[0].split() == ["measure", "value", "reference", "error"]
    assert len(text.splitlines()) == 2 + 2 + 1       # header, rule, 2 rows, 1 not measured
    assert text.splitlines()[-1] == "not measured: probes P2 (no impact before the run's end)"


def test_a_measure_the_run_could_not_take_is_named_with_why():
    metrics = {"interfaces": {
        "0.25": {"frame_time_s": 0.25, "water_front_x_m": 3.9, "eroded_depth_m": 0.01,
                 "erodible_depth_m": 0.01},
        "0.5": {"not_measured": "the run's last frame is at 0.3 s"}},
        "darcy": {"not_measured": "no frame from validation.darcy.settle_time = 0.1 s on"}}
    assert not_measured(metrics) == [
        ("interfaces.0.5", "the run's last frame is at 0.3 s"),
        ("darcy", "no frame from validation.darcy.settle_time = 0.1 s on")]
    text = table(metrics)
    assert "t = 0.25 s: water front" in text
    assert "not measured: interfaces.0.5 (the run's last frame is at 0.3 s)" in text
    assert "pore velocity" not in text


def test_every_shipped_case_has_a_lecture_still_in_docs():
    """docs/stills/ holds a 1920 × 1080 PNG of every shipped config (scripts/make_stills.py),
    named in its index, and each config's bed view (where it has an erodible bed) too."""
    import sys
    from pathlib import Path
    from PIL import Image
    root = Path(__file__).resolve().parents[2]
    sys.path.insert(0, str(root / "scripts"))
    from make_stills import HEIGHT, STILLS, WIDTH
    shipped = {str(p.relative_to(CONFIGS)) for p in CONFIGS.rglob("*.toml")}
    assert {s.config for s in STILLS} == shipped
    index = (root / "docs" / "stills" / "README.md").read_text()
    for s in STILLS:
        png = root / "docs" / "stills" / f"{s.name}.png"
        assert f"[{s.name}]({s.name}.png)" in index
        assert Image.open(png).size == (WIDTH, HEIGHT), png
    beds = [line for line in index.splitlines() if "| bed |" in line]
    assert len(beds) == 2 and all(int(line.rstrip(" |").split("|")[-1]) >= 40 for line in beds)
    assert all(int(line.split("|")[7]) >= 24 for line in index.splitlines()
               if line.startswith("| [")), "text under 24 px"
