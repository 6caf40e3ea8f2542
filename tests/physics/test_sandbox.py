"""The live sandbox (run --gui) on a virtual display: its controls do what they say, its
constants change the running solver, and its window shows the scene."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.physics
ROOT = Path(__file__).resolve().parents[2]

DRIVE = """
import numpy as np
from taichi_sph.config import load_config
from taichi_sph.render.sandbox import Sandbox

cfg = load_config('configs/dam_break.toml', ['numerics.dx=0.05', 'render.width=480',
                                             'render.color_by="phase"'])
box = Sandbox(cfg)
x0 = box.sim.water_state()['x']
for _ in range(10):
    box.frame(wall_dt=0.004); box.show()
# 10 frames of 4 ms at time scale 0.25 move the clock 0.01 s: a small scene keeps up with
# it, to within a step (about 4e-4 s here)
assert 0.0099 < box.sim.time < 0.0115, box.sim.time
assert box.step_s > 0 and box.steps_per_s > 0 and box.fps > 0
# a frame that asks for more than its budget: it takes the steps the budget allows, from the
# measured cost of one, and says it is behind; the next frame's clock has not run away
import taichi_sph.render.sandbox as sb
box.time_scale = 2.0
room = max(sb.FRAME_BUDGET_S - box.overhead_s, 0.2 * sb.FRAME_BUDGET_S)
cap = max(1, int(room / box.step_s))
s0, t0 = box.sim.steps, box.sim.time
box.frame(wall_dt=0.1); box.show()                 # 0.2 s of simulated time asked for
taken = box.sim.steps - s0
assert 1 <= taken <= cap, (taken, cap)
assert box.behind == (box.sim.time < box.target_time - 1e-12)
assert box.target_time <= box.sim.time + 2.0 * sb.MAX_LAG_S + 1e-9
box.time_scale = 0.25
box.set_constant('delta', 0.3)
assert abs(box.sim.params[None].delta - 0.3) < 1e-6
box.set_constant('alpha', 9.0)                    # clamped to the slider's range
assert abs(box.sim.params[None].alpha - 0.5) < 1e-6
box.toggle_pause()
t, steps = box.sim.time, box.sim.steps
for _ in range(3):
    box.frame(wall_dt=0.04); box.show()
assert box.sim.time == t                          # paused: no time passes
box.step_once()
assert box.sim.steps == steps + 1 and box.sim.time > t
box.reset()
assert box.sim.time == 0.0 and box.sim.steps == 0
assert np.allclose(box.sim.water_state()['x'], x0)
assert abs(box.sim.params[None].delta - 0.3) < 1e-6   # constants survive a reset
box.toggle_pause()
box.frame(wall_dt=0.04)
box.screenshot(SHOT)
box.show()
print('driven')
"""


def _xvfb():
    path = shutil.which("xvfb-run")
    assert path, "xvfb-run is needed for the sandbox test (scripts/setup.sh installs xvfb)"
    return path


def _drive(script: Path, text: str) -> None:
    """Run a script that drives a Sandbox on a virtual display; it must end with 'driven'."""
    script.write_text(text)
    proc = subprocess.run([_xvfb(), "-a", "-s", "-screen 0 1400x900x24", sys.executable,
                           str(script)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "driven" in proc.stdout


def test_sandbox_controls_and_screenshot_on_a_virtual_display(tmp_path):
    shot = tmp_path / "sandbox.png"
    _drive(tmp_path / "drive.py", f"SHOT = {str(shot)!r}\n" + DRIVE)
    from PIL import Image
    image = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    water = np.array([0.17, 0.43, 0.84]) * 255
    is_water = np.all(np.abs(image - water) <= 30, axis=2)
    assert is_water.mean() > 0.01                    # the column is on the screen
    assert np.all(image == 255, axis=2).mean() > 0.2  # and the background around it
    assert image.std() > 10                            # not one flat colour


def test_gui_command_runs_frames_and_saves_a_screenshot(tmp_path):
    shot = tmp_path / "gui.png"
    proc = subprocess.run([_xvfb(), "-a", "-s", "-screen 0 800x600x24", sys.executable, "-m",
                           "taichi_sph", "run", "configs/dam_break.toml", "--gui",
                           "--gui-frames", "5", "--screenshot", str(shot),
                           "--set", "numerics.dx=0.05", "--width", "480"],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert shot.stat().st_size > 1000


def test_gui_without_a_display_says_so():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.run([sys.executable, "-m", "taichi_sph", "run", "configs/dam_break.toml",
                           "--gui", "--set", "numerics.dx=0.05"], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "needs a display" in proc.stdout + proc.stderr


SOIL_DRIVE = """
import math
from taichi_sph.config import load_config
from taichi_sph.render.sandbox import Sandbox
from taichi_sph.scene.derived import drucker_prager_constants

cfg = load_config('configs/soil_collapse.toml', ['numerics.dx=0.01', 'render.width=480'])
box = Sandbox(cfg)
assert box.phase == 'soil' and [k.param for k in box.knobs][0] == 'zeta'
box.frame(wall_dt=0.04); box.show()
assert box.sim.time > 0.0
box.set_constant('zeta', 0.2)
assert abs(box.sim.soil.params[None].zeta - 0.2) < 1e-6
box.set_constant('friction_angle', 30.0)
box.set_constant('cohesion', 1000.0)
a, kc = drucker_prager_constants(30.0, 1000.0)
assert abs(box.sim.soil.params[None].alpha_phi - a) < 1e-6 * a
assert abs(box.sim.soil.params[None].k_c - kc) < 1e-5 * kc
assert box.constant('friction_angle') == 30.0 and box.constant('cohesion') == 1000.0
box.frame(wall_dt=0.04); box.show()
print('driven')
"""


def test_sandbox_drives_a_soil_scene_with_its_own_constants(tmp_path):
    _drive(tmp_path / "drive_soil.py", SOIL_DRIVE)


COUPLED_DRIVE = """
import numpy as np
from taichi_sph.config import load_config
from taichi_sph.render.sandbox import Sandbox

cfg = load_config('configs/erodible_dam_break_lifted_gate.toml',
                  ['numerics.dx=0.04', 'render.width=480'])
box = Sandbox(cfg)
assert box.phases == ['water', 'soil'] and box.knobs[-1].param == 'permeability'
snap = box._snapshot()
assert set(np.unique(snap.phase)) == {0, 1} and snap.walls is not None   # both, and the gate
box.set_constant('permeability', 0.01)
assert abs(box.sim.soil.params[None].permeability - 0.01) < 1e-9
for _ in range(2):
    box.frame(wall_dt=0.04); box.show()
gate = box.sim.scene.wall_box == box.sim.scene.wall_box.max()
rise = box._snapshot().walls[gate, 1] - snap.walls[gate, 1]
assert box.sim.time > 0.0 and np.allclose(rise, 2.0 * box.sim.time, atol=1e-5), rise
print('driven')
"""


def test_sandbox_drives_a_coupled_scene_with_its_gate(tmp_path):
    """A scene of water and soil shows both phases and the gate where it has risen to, with
    the soil's knobs and the permeability."""
    _drive(tmp_path / "drive_coupled.py", COUPLED_DRIVE)


CLICK_DRIVE = """
import time
import numpy as np
from Xlib import X, XK, display
from Xlib.ext import xtest
from taichi_sph.config import load_config
from taichi_sph.render.sandbox import Sandbox

cfg = load_config('configs/dam_break.toml', ['numerics.dx=0.015'])    # 3200 particles
box = Sandbox(cfg)
for _ in range(3):
    box.frame(); box.show()
x = display.Display()

def window(w):
    for child in w.query_tree().children:
        if (child.get_wm_name() or '').startswith('taichi-sph sandbox'):
            return child
        found = window(child)
        if found:
            return found

win = window(x.screen().root)
assert win is not None
x0, y0, x1, y1 = box.panel.boxes['pause']
win.warp_pointer(box.renderer.view.width + (x0 + x1) // 2, (y0 + y1) // 2)
x.sync()
# a click while a frame is being drawn: both halves of it land before the next frame
box.frame()
xtest.fake_input(x, X.ButtonPress, 1); xtest.fake_input(x, X.ButtonRelease, 1); x.sync()
time.sleep(0.05)
assert not box.paused
box.show()                      # the window takes in what happened since the last frame
box.frame()                     # and the next frame does it
assert box.paused, 'the click on pause was lost'
t = box.sim.time
box.show(); box.frame(); box.show()
assert box.sim.time == t        # paused: no time passes
# the keys: c the colour, n a step, space runs again
for name, check in (('c', lambda: box.color_by == 'speed'),
                    ('n', lambda: box.sim.time > t),
                    ('space', lambda: not box.paused)):
    code = x.keysym_to_keycode(XK.string_to_keysym(name))
    xtest.fake_input(x, X.KeyPress, code); xtest.fake_input(x, X.KeyRelease, code); x.sync()
    time.sleep(0.05)
    box.show(); box.frame()
    assert check(), name
# a click beside the buttons does nothing
win.warp_pointer(box.renderer.view.width // 2, box.height // 2); x.sync()
xtest.fake_input(x, X.ButtonPress, 1); xtest.fake_input(x, X.ButtonRelease, 1); x.sync()
time.sleep(0.05)
box.show(); box.frame()
assert not box.paused and box.color_by == 'speed'
box.show()
print('driven')
"""


def test_a_click_on_pause_takes_effect_on_the_next_frame_at_3200_particles(tmp_path):
    """A real click (XTest, on Xvfb) on the docked panel's pause button between two frames
    of the 3200-particle dam break pauses it on the next frame; its keys (c, n, space) do
    what the buttons do; a click on the scene does nothing."""
    _drive(tmp_path / "drive_click.py", CLICK_DRIVE)


def test_the_panel_is_docked_beside_the_scene_and_the_colour_switch_cycles(tmp_path):
    script = tmp_path / "drive_panel.py"
    _drive(script, """
from taichi_sph.config import load_config
from taichi_sph.render.sandbox import PANEL_WIDTH, Sandbox, MIN_HEIGHT
cfg = load_config('configs/erodible_dam_break.toml', ['numerics.dx=0.04', 'render.width=480'])
box = Sandbox(cfg)
# the scene keeps its whole width, the panel is beside it, and a wide scene is letterboxed
# to a height the panel fits in
assert box.width == box.renderer.view.width + PANEL_WIDTH and box.renderer.view.width == 480
assert box.height == MIN_HEIGHT >= box.panel.sliders_top + 30 * (len(box.knobs) + 1)
seen = [box.color_by]
for _ in range(len(box.colours)):
    seen.append(box.cycle_colour())
assert seen[0] == seen[-1] == 'phase' and set(seen) == set(box.colours)
assert {'sqrt_j2', 'plastic_strain'} <= set(box.colours)
box.frame(wall_dt=0.04); box.show()
print('driven')
""")
