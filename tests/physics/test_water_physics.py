"""Coarse physics of the water solver: still water stays still, the dam-break front
runs like Martin & Moyce's, energy never grows, no particle is lost."""
import math
from pathlib import Path

import numpy as np
import pytest

from taichi_sph.config import load_config
from taichi_sph.driver import run_case
from taichi_sph.validation.cases import last_frame, read_csv

REPO = Path(__file__).resolve().parents[2]
MIRROR_GHOSTS = "numerics.water_wall=mirror_ghosts"   # the earlier default walls and their options

pytestmark = pytest.mark.physics


@pytest.mark.parametrize("shifting", ["none", "sun2017"])
def test_hydrostatic_tank_stays_at_rest_with_rho_g_h_pressure(tmp_path, shifting):
    """H/Δx = 20 for t·sqrt(g/H) = 6: the issue's acceptance (H/Δx = 40, 20 time units)
    is run by the benchmark; this is its coarse, fast version with the same bounds. With
    particle shifting too: the shift scales with the largest speed, so still water is
    left alone."""
    cfg = load_config("configs/checks/hydrostatic_tank.toml",
                      ["numerics.dx=0.025", "run.end_time=1.36", "run.output_interval=0.68",
                       "run.series_interval=0.02", f"numerics.particle_shifting={shifting}"])
    result = run_case(cfg, tmp_path / "run", progress=False)
    m = result.summary["metrics"]["hydrostatic"]
    assert result.summary["status"] == "completed"
    assert m["particles_left"] == 0
    assert m["max_speed_over_sqrt_gH"] < 0.01
    assert m["layer_pressure_max_rel_error"] < 0.03
    assert m["layers_compared"] >= 15


def test_martin_moyce_front_and_energy(tmp_path):
    """a/Δx = 20: the front follows Martin & Moyce (n² = 2) within 0.5 a RMS up to T ≈ 3.3
    (at a/Δx = 40 the benchmark gets 0.29), and every particle stays. Energy: the column's
    first rarefaction, reflected by walls that push and never pull, adds at most 0.6% of
    E0 at this resolution (0.2% at a/Δx = 40); after it the energy only falls."""
    cfg = load_config("configs/martin_moyce.toml",
                      ["numerics.dx=0.01", "run.end_time=0.35", "run.output_interval=0.35"])
    result = run_case(cfg, tmp_path / "run", progress=False)
    s = result.summary
    table = s["metrics"]["front"]["dam_break_front/MM1952_n2_2_a2.25in_front_table_ocellaris.csv"]
    assert table["n_points"] >= 14
    assert table["rmse"] < 0.5
    energy = s["metrics"]["energy"]
    assert energy["largest_rise_over_initial"] < 6e-3
    assert energy["final_J"] < energy["initial_J"]
    assert energy["n_water_min"] == energy["n_water_max"] == s["counts"]["water"]

    series = read_csv(result.run_dir / "series.csv")
    front = series["front_x_m"]
    assert front[0] == pytest.approx(0.2, abs=1e-6)            # the column's edge at t = 0
    assert np.all(np.diff(front) > -1e-3)                      # the surge only advances
    speed = np.diff(front[-20:]) / np.diff(series["time_s"][-20:])
    assert 0.0 < np.mean(speed) < 2.0 * math.sqrt(9.81 * 0.4)  # below Ritter's 2 sqrt(g h0)
    frame = last_frame(result.run_dir)
    assert np.all(frame["mass"] > 0) and frame["x"].shape[0] == s["counts"]["water"]


def test_double_precision_runs_the_same_case(tmp_path):
    cfg = load_config("configs/martin_moyce.toml",
                      ["numerics.dx=0.02", "run.end_time=0.1", "run.precision=f64",
                       "run.output_interval=0.1"])
    result = run_case(cfg, tmp_path / "run", progress=False)
    assert result.summary["status"] == "completed"
    assert result.summary["backend"]["precision"] == "f64"
    with np.load(sorted((result.run_dir / "frames").glob("*.npz"))[-1]) as f:
        assert f["x"].dtype == np.float64


def test_dam_break_energy_never_grows_and_no_particle_is_lost(tmp_path):
    """The paper's dam break at H/Δx = 20 through both impacts (T = 7): kinetic + potential
    + compressional energy never rises from one 5 ms sample to the next (so never exceeds
    its initial value either), and the count stays."""
    cfg = load_config("configs/dam_break.toml", ["numerics.dx=0.03", "run.output_interval=0.875"])
    result = run_case(cfg, tmp_path / "run", progress=False)
    energy = result.summary["metrics"]["energy"]
    assert result.summary["status"] == "completed"
    assert energy["largest_step_rise_over_initial"] <= 0.0
    assert energy["largest_rise_over_initial"] <= 0.0
    assert energy["final_J"] < 0.9 * energy["initial_J"]      # the impacts dissipate
    assert energy["n_water_min"] == energy["n_water_max"] == 800


def test_particle_shifting_without_anti_clustering_keeps_the_dam_break_energy_falling(tmp_path):
    """With mirror ghosts and particle shifting at Sun et al.'s R = 0.2 the coarse dam
    break's energy rises by 3e-5 E0 between two samples early in the collapse (shifting
    moves particles without work); with R = 0 it never rises, neither above E0 nor between
    samples."""
    cfg = load_config("configs/dam_break.toml",
                      ["numerics.dx=0.03", "run.output_interval=0.875", MIRROR_GHOSTS,
                       "numerics.particle_shifting=sun2017",
                       "numerics.shifting_anti_clustering=0.0"])
    result = run_case(cfg, tmp_path / "run", progress=False)
    energy = result.summary["metrics"]["energy"]
    assert result.summary["status"] == "completed"
    assert energy["largest_step_rise_over_initial"] <= 0.0
    assert energy["largest_rise_over_initial"] <= 0.0
    assert energy["n_water_min"] == energy["n_water_max"] == 800


def test_ghosts_sampled_at_their_own_position_keep_the_dam_break_energy_below_its_start(
        tmp_path):
    """Mirror ghosts' other sampling (E30 around the ghost itself, kernel-gradient normal):
    the energy never exceeds its initial value and no particle is lost."""
    cfg = load_config("configs/dam_break.toml", ["numerics.dx=0.03", "run.output_interval=0.875",
                                                 MIRROR_GHOSTS,
                                                 "numerics.ghost_sampling=ghost_position"])
    result = run_case(cfg, tmp_path / "run", progress=False)
    energy = result.summary["metrics"]["energy"]
    assert result.summary["status"] == "completed"
    assert energy["largest_rise_over_initial"] <= 0.0
    assert energy["n_water_min"] == energy["n_water_max"] == 800


def test_mirror_point_ghosts_hold_the_martin_moyce_column_in_its_corner(tmp_path):
    """a/Δx = 40 (the config's own), to the end: when corner ghosts took the velocity
    mirrored about their diagonal (its two components swapped) instead of the reflection
    through both walls, water creeping into the bottom corner saw its ghosts move with it,
    and a particle passed the first ghost layer there at t = 0.77 s."""
    cfg = load_config("configs/martin_moyce.toml", ["run.output_interval=0.85", MIRROR_GHOSTS,
                                                    "numerics.ghost_sampling=mirror_point"])
    result = run_case(cfg, tmp_path / "run", progress=False)
    energy = result.summary["metrics"]["energy"]
    assert result.summary["status"] == "completed"
    assert energy["n_water_min"] == energy["n_water_max"] == 3200
    assert energy["largest_rise_over_initial"] <= 0.0


def test_capped_wall_gradient_holds_the_walls_without_wall_artificial_viscosity(tmp_path):
    """With the kernel's own gradient and no artificial viscosity against walls, a particle
    of the dam break at H/Δx = 40 passes the back wall's first ghost layer at t = 0.81 s
    (benchmarks/WALL_STUDY.md). Capping |dW/dr| in the wall pair of walls that only push
    keeps every particle in the tank past that time."""
    cfg = load_config("configs/dam_break.toml",
                      ["run.end_time=0.85", "run.output_interval=0.85", MIRROR_GHOSTS,
                       "numerics.wall_tension=push_only",
                       "numerics.wall_artificial_viscosity=false",
                       "numerics.wall_gradient=capped"])
    result = run_case(cfg, tmp_path / "run", progress=False)
    energy = result.summary["metrics"]["energy"]
    assert result.summary["status"] == "completed"
    assert energy["n_water_min"] == energy["n_water_max"] == 3200
    x = last_frame(tmp_path / "run")["x"]
    assert np.all((x[:, 0] > 0.0) & (x[:, 0] < 3.22) & (x[:, 1] > 0.0))


@pytest.mark.parametrize("options", [[MIRROR_GHOSTS, "numerics.ghost_sampling=ghost_position",
                                      "numerics.wall_normal=geometric"],
                                     ["numerics.wall_density_diffusion=true"]],
                         ids=["ghost_position, geometric normal", "δ-SPH term with ghosts"])
def test_wall_study_options_run_the_dam_break(tmp_path, options):
    """The study options of benchmarks/WALL_STUDY.md run the coarse dam break through its
    impact without losing a particle or gaining energy."""
    cfg = load_config("configs/dam_break.toml",
                      ["numerics.dx=0.03", "run.end_time=0.75", "run.output_interval=0.75",
                       *options])
    result = run_case(cfg, tmp_path / "run", progress=False)
    energy = result.summary["metrics"]["energy"]
    assert result.summary["status"] == "completed"
    assert energy["n_water_min"] == energy["n_water_max"] == 800
    assert energy["largest_rise_over_initial"] <= 0.0


@pytest.mark.parametrize("options", [
    [], ["numerics.wall_artificial_viscosity=true"], [MIRROR_GHOSTS],
    [MIRROR_GHOSTS, "numerics.ghost_sampling=ghost_position", "numerics.wall_normal=geometric"]],
    ids=["default", "dummy particles with the normal artificial viscosity", "mirror ghosts",
         "mirror ghosts at their own position, geometric normal"])
def test_a_free_slip_wall_leaves_a_sliding_slab_alone(tmp_path, options):
    """A free-slip floor must neither brake nor lift a thin sheet sliding over it. Dummy
    particles (the default: no viscous term with the wall, the wall's own velocity in the
    continuity; or the artificial viscosity on the velocity normal to the wall, the jets'),
    and mirror ghosts with the velocity mirrored about the wall's own normal
    (at mirror points, or at their own position with the geometric normal): the middle of
    a 0.06 m slab at 4 m/s keeps its speed, its depth, its bottom row half a spacing above
    the floor and its hydrostatic pressure for 0.3 s. (The kernel-gradient normal tilts
    near the free surface and does not: `python benchmarks/wall_study.py --slab`.)"""
    from taichi_sph.validation import metrics
    cfg = load_config("configs/checks/sliding_slab.toml", ["run.output_interval=0.3", *options])
    result = run_case(cfg, tmp_path / "run", progress=False)
    assert result.summary["status"] == "completed"
    frames = sorted((tmp_path / "run" / "frames").glob("frame_*.npz"))
    def middle(frame):
        with np.load(frame) as d:
            return metrics.slab_middle(d["x"], d["v"], d["p"], 0.2)

    first, last = middle(frames[0]), middle(frames[-1])
    dx = cfg.numerics.dx
    assert last["speed_x"] == pytest.approx(first["speed_x"], rel=0.005)
    assert last["bottom_y"] == pytest.approx(0.5 * dx, rel=0.1)
    assert abs(last["depth"] - first["depth"]) < 0.1 * dx
    hydrostatic = 1000.0 * 9.81 * (last["depth"] - last["bottom_y"])
    assert last["bottom_p"] == pytest.approx(hydrostatic, rel=0.15)


@pytest.mark.parametrize("sampling, tension, bound", [
    ("ghost_position", "hold_off_face", (None, 1e-5)),
    ("ghost_position", "push_only", (1e-4, None)),
    ("mirror_point", "hold_off_face", (None, 1e-5)),
    ("mirror_point", "push_only", (None, 1e-5))])
def test_a_wall_that_holds_water_off_its_face_cuts_the_energy_transient(tmp_path, sampling,
                                                                        tension, bound):
    """Mirror ghosts: at H/Δx = 40 the release wave's reflection off the back wall
    (t ≈ 0.04 s) puts the first column of water into tension. Sampled every 0.5 ms, with
    ghosts sampled at their
    own position a wall that only pushes lets the energy rise there by 2.7e-4 E0; holding
    the water that sits off the face (the default rule) leaves 2e-6, the leap-frog's own
    start-up wiggle (it shrinks with dt), below 1e-5. Mirror-point ghosts stay below 1e-5
    under either rule."""
    cfg = load_config("configs/dam_break.toml",
                      ["run.end_time=0.1", "run.output_interval=0.1", MIRROR_GHOSTS,
                       "run.series_interval=0.0005", f"numerics.wall_tension={tension}",
                       f"numerics.ghost_sampling={sampling}"])
    result = run_case(cfg, tmp_path / "run", progress=False)
    energy = result.summary["metrics"]["energy"]
    assert result.summary["status"] == "completed"
    low, high = bound
    if low is not None:
        assert energy["largest_rise_over_initial"] > low
    if high is not None:
        assert energy["largest_rise_over_initial"] < high
    assert energy["n_water_min"] == energy["n_water_max"] == 3200


def _wall_columns(run_dir, dx, T_window=(3.5, 4.5), band=(0.07, 0.16), wall=3.22):
    """Mean P = p/(ρgH) of the first two columns of water off the right wall (each Δx
    wide) over P1's face and the plateau window, from the run's frames."""
    H, g = 0.6, 9.81
    sums = np.zeros(2)
    counts = np.zeros(2)
    for frame in sorted((run_dir / "frames").glob("frame_*.npz")):
        with np.load(frame) as f:
            T = float(f["time"]) * math.sqrt(g / H)
            if not T_window[0] <= T <= T_window[1]:
                continue
            x, p = f["x"], f["p"]
        column = np.floor((wall - x[:, 0]) / dx).astype(int)
        on_face = (x[:, 1] >= band[0]) & (x[:, 1] < band[1])
        for k in range(2):
            sel = on_face & (column == k)
            sums[k] += p[sel].sum() / (1000.0 * g * H)
            counts[k] += sel.sum()
    assert np.all(counts > 0)
    return sums / counts


@pytest.mark.slow        # the mirror ghosts' options, four dam breaks: -m slow
def test_particle_shifting_and_the_renormalised_continuity_take_the_excess_off_the_wall(
        tmp_path):
    """The dam break at H/Δx = 20 to the end of P1's plateau window (T = 4.5), with mirror
    ghosts (the earlier default). Without shifting the column of water next to the right
    wall drifts off the ghost lattice
    under the turning flow and reads 0.24 above the column behind it over P1's face
    (P = 0.76 against 0.52), and P1's plateau is 27% high (28% at every resolution).
    Shifting (Sun et al. 2017) halves the column's excess and the plateau error (0.11 and
    +14%; with R = 0, 0.07 and +12%). The renormalised continuity, beside shifting with
    R = 0, takes the rest of the plateau error away (-2%; shifting with R = 0 alone spreads
    over 6 points with the Courant number at this resolution): the sum as written counts
    the stretching along the wall short and compresses the water that the sensor reads.
    The point at 160 mm shows it beside De Courcy et al. (2024)'s incompressible δ-SPH
    there: the paper's plateau 35% above it, the renormalised one within 5%.
    The count stays, and the energy never rises above its start."""
    dx = 0.03
    shifting_r0 = ["numerics.particle_shifting=sun2017", "numerics.shifting_anti_clustering=0.0"]
    settings = {"paper": [MIRROR_GHOSTS],
                "shifting": [MIRROR_GHOSTS, "numerics.particle_shifting=sun2017"],
                "shifting R=0": [MIRROR_GHOSTS, *shifting_r0],
                "renormalised": [MIRROR_GHOSTS, *shifting_r0,
                                 "numerics.wall_continuity=renormalised"]}
    excess, plateau, at_160mm = {}, {}, {}
    for k, (name, overrides) in enumerate(settings.items()):
        cfg = load_config("configs/dam_break.toml",
                          [f"numerics.dx={dx}", "run.end_time=1.15", "run.output_interval=0.025",
                           *overrides])
        result = run_case(cfg, tmp_path / str(k), progress=False)
        assert result.summary["status"] == "completed"
        energy = result.summary["metrics"]["energy"]
        assert energy["n_water_min"] == energy["n_water_max"] == 800
        assert energy["largest_rise_over_initial"] <= 0.0
        first, second = _wall_columns(tmp_path / str(k), dx)
        excess[name] = first - second
        plateau[name] = result.summary["metrics"]["probes"]["P1"]["plateau_error"]
        at_160mm[name] = result.summary["metrics"]["probes"]["wall_160mm"]["plateau_error"]
    assert excess["paper"] > 0.2 and plateau["paper"] > 0.2
    assert at_160mm["paper"] > 0.25 and abs(at_160mm["renormalised"]) < 0.1
    assert excess["shifting"] < 0.5 * excess["paper"]
    assert excess["renormalised"] < 0.5 * excess["paper"]
    assert plateau["shifting R=0"] < plateau["paper"] - 0.1
    assert plateau["renormalised"] < plateau["shifting R=0"] - 0.08
    assert abs(plateau["renormalised"]) < 0.08


def test_the_default_walls_leave_the_water_next_to_them_uncompressed(tmp_path):
    """The dam break at H/Δx = 40 to the end of P1's plateau window (T = 4.5) with the
    default dummy walls: over P1's face the column of water next to the right wall reads
    within 0.05 of the one behind it (0.61 and 0.58; mirror ghosts: 0.75 and 0.60, the
    excess that makes their P1 plateau 28% high), and the four wall points' plateaus are
    within 6% of De Courcy et al. (2024)'s incompressible δ-SPH (mirror ghosts at
    H/Δx = 20: 35% above it at 160 mm; test above). The count stays and the energy never
    rises, above its start or between samples."""
    dx = 0.015
    cfg = load_config("configs/dam_break.toml",
                      ["run.end_time=1.15", "run.output_interval=0.025"])
    result = run_case(cfg, tmp_path / "run", progress=False)
    assert result.summary["status"] == "completed"
    energy = result.summary["metrics"]["energy"]
    assert energy["n_water_min"] == energy["n_water_max"] == 3200
    assert energy["largest_rise_over_initial"] <= 0.0
    assert energy["largest_step_rise_over_initial"] <= 0.0
    first, second = _wall_columns(tmp_path / "run", dx)
    assert abs(first - second) < 0.05
    probes = result.summary["metrics"]["probes"]
    for point in ("wall_6mm", "wall_30mm", "wall_60mm", "wall_160mm"):
        assert abs(probes[point]["plateau_error"]) < 0.06, point


def _tank_with_probes(tmp_path, probes: dict[str, dict[str, str]]) -> Path:
    """configs/checks/hydrostatic_tank.toml with a [[probes]] table per name added, its
    keys given as TOML values; written under tmp_path, its path returned."""
    text = (REPO / "configs/checks/hydrostatic_tank.toml").read_text(encoding="utf-8")
    for name, keys in probes.items():
        text += f'\n[[probes]]\nname = "{name}"\n' + "".join(f"{k} = {v}\n"
                                                            for k, v in keys.items())
    config = tmp_path / "tank_with_probes.toml"
    config.write_text(text, encoding="utf-8")
    return config


def test_a_linear_probe_reads_the_pressure_on_the_face_itself(tmp_path):
    """Still water 0.5 m deep at H/Δx = 20. On the floor's face a Shepard probe reads the
    water at its weights' centroid, about half a spacing above the face, so it is short of
    the floor's pressure by ρg times that height. A linear (first-order MLS) probe reads
    the face itself: the water's own pressure field, fitted against height and extrapolated
    to y = 0, to within 1%. On the side wall the pressure varies only along the face, and
    both read it."""
    config = _tank_with_probes(tmp_path, {
        name: {"position": position, "interpolation": f'"{how}"'}
        for name, position, how in (("floor_shepard", "[0.5, 0.0]", "shepard"),
                                    ("floor_linear", "[0.5, 0.0]", "linear"),
                                    ("side_shepard", "[0.0, 0.25]", "shepard"),
                                    ("side_linear", "[0.0, 0.25]", "linear"))})
    dx = 0.025
    cfg = load_config(config, [f"numerics.dx={dx}", "run.end_time=0.5",
                               "run.output_interval=0.5"])
    result = run_case(cfg, tmp_path / "run", progress=False)
    assert result.summary["status"] == "completed"
    probes = read_csv(tmp_path / "run" / "probes.csv")
    frame = last_frame(tmp_path / "run")
    # the probes' sample at the frame's instant: the start's acoustic ringing is the same in
    # both (a mean over the last 0.1 s differs from the frame by it)
    now = int(np.argmin(np.abs(probes["time_s"] - float(frame["time"]))))
    assert probes["time_s"][now] == pytest.approx(float(frame["time"]), abs=1e-6)
    read = {name: float(probes[f"{name}_p_Pa"][now])
            for name in ("floor_shepard", "floor_linear", "side_shepard", "side_linear")}
    x, p = frame["x"], frame["p"]
    middle = np.abs(x[:, 0] - 0.5) < 0.2
    slope, floor_p = np.polyfit(x[middle, 1], p[middle], 1)
    rho_g = 1000.0 * 9.81
    assert slope == pytest.approx(-rho_g, rel=0.03)
    # the height a Shepard average on the floor reads: its weights' centroid above the face
    r = np.hypot(x[:, 0] - 0.5, x[:, 1])
    h = 1.2 * dx
    q = r / h
    w = np.where(q < 1, 1 - 1.5 * q**2 + 0.75 * q**3, np.where(q < 2, 0.25 * (2 - q)**3, 0.0))
    w *= frame["mass"] / frame["rho"]
    centroid = float(np.sum(w * x[:, 1]) / np.sum(w))
    assert 0.3 * dx < centroid < dx
    assert read["floor_linear"] == pytest.approx(floor_p, rel=0.01)
    assert floor_p - read["floor_shepard"] == pytest.approx(-slope * centroid, rel=0.15)
    for name in ("side_shepard", "side_linear"):
        assert read[name] == pytest.approx(floor_p + slope * 0.25, rel=0.01)


def test_a_wall_force_probe_reads_rho_g_h_on_the_tank_walls(tmp_path):
    """Still water 0.5 m deep at H/Δx = 20. A ``wall_force`` probe reads the force the
    ghosts behind its face exert on the water (the momentum equation's own wall term),
    out of the wall, per unit length. In hydrostatic balance that is the mean of
    ρg(H - y) over the face: ρg(H - 0.15 m) for the faces from y = 0.1 to 0.2 m on the
    right wall and on the left (drawn downwards there), ρgH for the floor from x = 0.3 to
    0.7 m, to within 1% once the start's acoustic ringing has settled (t > 1 s). The same
    face a tenth shorter reads the same: it holds the same four rows of ghosts, and the
    reading is per the length they stand for."""
    config = _tank_with_probes(tmp_path, {
        name: {"position": position, "extent": extent, "quantity": '"wall_force"'}
        for name, position, extent in (("right", "[1.0, 0.1]", "[0.0, 0.1]"),
                                       ("left", "[0.0, 0.2]", "[0.0, -0.1]"),
                                       ("right_short", "[1.0, 0.1]", "[0.0, 0.09]"),
                                       ("floor", "[0.3, 0.0]", "[0.4, 0.0]"))})
    cfg = load_config(config, ["numerics.dx=0.025", "run.end_time=1.5",
                               "run.output_interval=1.5"])
    result = run_case(cfg, tmp_path / "run", progress=False)
    assert result.summary["status"] == "completed"
    probes = read_csv(tmp_path / "run" / "probes.csv")
    late = probes["time_s"] > 1.0
    read = {name: float(np.mean(probes[f"{name}_p_Pa"][late]))
            for name in ("right", "left", "right_short", "floor")}
    rho_g = 1000.0 * 9.81
    assert read["right"] == pytest.approx(rho_g * (0.5 - 0.15), rel=0.01)
    assert read["left"] == pytest.approx(read["right"], rel=1e-3)
    assert read["right_short"] == pytest.approx(rho_g * (0.5 - 0.15), rel=0.01)
    assert read["floor"] == pytest.approx(rho_g * 0.5, rel=0.01)
