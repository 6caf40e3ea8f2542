"""The sweep's plan and bookkeeping, no run: values split and parsed as --set reads them,
products and zips, every run's config checked before any starts, a finished run known by its
folder, the table's metrics and the Pareto front."""
import json

import pytest

from taichi_sph.config import ConfigError
from taichi_sph.sweep import parse_vary, plan_runs
from taichi_sph.sweep.plan import split_values
from taichi_sph.sweep.pool import books, finished_row
from taichi_sph.sweep.report import choose_metrics, flatten, pareto

DAM = "configs/dam_break.toml"


def test_values_split_at_top_level_commas_and_parse_as_toml():
    assert split_values('1,2, [3, 4],"a,b"') == ["1", "2", "[3, 4]", '"a,b"']
    v = parse_vary("numerics.dx=0.02, 0.01")
    assert v.key == "numerics.dx" and v.values == (0.02, 0.01) and v.texts == ("0.02", "0.01")
    assert parse_vary("numerics.kernel=wendland_c2,cubic_spline").values == \
        ("wendland_c2", "cubic_spline")


@pytest.mark.parametrize("text, phrase", [
    ("numerics.dx", "--vary KEY=V1,V2"),
    ("numerics.dx=", "one value or more"),
    ("numerics..dx=1", "a dotted key"),
])
def test_a_malformed_vary_is_refused(text, phrase):
    with pytest.raises(ConfigError) as info:
        parse_vary(text)
    assert phrase in str(info.value)


def test_the_product_and_the_zip_of_the_lists():
    delta, alpha = parse_vary("numerics.delta=0.1,0.2"), \
        parse_vary("materials.water.artificial_alpha=0.02,0.05")
    runs = plan_runs(DAM, [delta, alpha], ["numerics.dx=0.05"])
    assert len(runs) == 4 and len({r.label for r in runs}) == 4
    assert runs[1].label == "delta=0.1+artificial_alpha=0.05"
    assert runs[1].overrides == ("numerics.dx=0.05", "numerics.delta=0.1",
                                 "materials.water.artificial_alpha=0.05")
    paired = plan_runs(DAM, [delta, alpha], paired=True)
    assert [r.values for r in paired] == [
        {"numerics.delta": 0.1, "materials.water.artificial_alpha": 0.02},
        {"numerics.delta": 0.2, "materials.water.artificial_alpha": 0.05}]
    with pytest.raises(ConfigError) as info:
        plan_runs(DAM, [delta, parse_vary("numerics.dx=0.05,0.04,0.03")], paired=True)
    assert info.value.key == "--zip"


def test_a_bad_value_stops_the_sweep_before_any_run_naming_its_key():
    with pytest.raises(ConfigError) as info:
        plan_runs(DAM, [parse_vary("numerics.dx=0.05,-0.01")])
    assert info.value.key == "numerics.dx" and info.value.value == -0.01


def _folder(tmp_path, status, metrics=True, task=None):
    out = tmp_path / "run"
    out.mkdir()
    task = task or {"label": "run", "values": {"numerics.delta": 0.1}, "config_toml": "x"}
    books(out, "").parent.mkdir()
    books(out, ".json").write_text(json.dumps({"task": task, "wall_s": 12.5}))
    (out / "summary.json").write_text(json.dumps({
        "status": status, "steps": 10, "counts": {"water": 5}, "particle_steps_per_s": 1.0,
        "wall_time_s": {"run": 1.0, "compile_and_first_step": 2.0}}))
    if metrics:
        (out / "metrics.json").write_text(json.dumps({"front": {"rmse": 0.1}}))
    return out, task


def test_a_finished_run_is_known_by_its_folder_and_an_unfinished_one_is_not(tmp_path):
    out, task = _folder(tmp_path, "completed")
    row = finished_row(out, task)
    assert row["skipped"] and row["wall_s"] == 12.5 and row["metrics"] == {"front": {"rmse": 0.1}}
    assert finished_row(out, dict(task, config_toml="y")) is None    # another task's folder
    for status, metrics in (("terminated", True), ("interrupted", True), ("completed", False)):
        other = tmp_path / status / str(metrics)
        other.mkdir(parents=True)
        folder, task = _folder(other, status, metrics)
        assert finished_row(folder, task) is None, (status, metrics)


def test_metrics_flatten_to_dotted_keys_and_the_default_takes_errors():
    m = {"probes": {"P1": {"first_peak_error": 0.1, "sim": {"first_peak": 2.0}}},
         "front": {"rmse": 0.2, "n_points": 30, "ok": True}}
    assert flatten(m) == {"probes.P1.first_peak_error": 0.1, "probes.P1.sim.first_peak": 2.0,
                          "front.rmse": 0.2, "front.n_points": 30.0}
    rows = [{"metrics": m}]
    assert choose_metrics(rows, []) == ["probes.P1.first_peak_error", "front.rmse"]
    assert choose_metrics(rows, ["probes.P1"]) == ["probes.P1.first_peak_error",
                                                   "probes.P1.sim.first_peak"]


def test_the_pareto_front_keeps_what_nothing_beats_in_cost_and_error():
    points = [(1.0, 0.5), (2.0, 0.3), (3.0, 0.4), (4.0, 0.1), (5.0, 0.1)]
    assert pareto(points) == [0, 1, 3]
