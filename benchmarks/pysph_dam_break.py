"""The paper's dam break (configs/dam_break.toml) set up in PySPH, for benchmarks/peers.py.

Runs in PySPH's own environment (benchmarks/peers.py makes it; it imports no taichi_sph):
the same 1.2 m × 0.6 m column in the 3.22 m tank, the same spacing, h = 1.2 Δx and the cubic
spline (support 2h, as taichi-sph's), c0 = 10 sqrt(2 g H), PySPH's WCSPH scheme with its δ-SPH
density diffusion (δ = 0.1) and artificial viscosity α = 0.1, walls of three layers of fixed
particles (PySPH's boundary particles, an open top). PySPH's EOS is Tait's (γ = 7) and its
integrator the predictor–corrector PEC, one evaluation of the rates a step as taichi-sph's
leap-frog and as PySPH's own dam_break_2d example (EPEC, two a step, halves PySPH's rate);
taichi-sph's EOS is linear: the comparison is of the same flow at the same resolution, as
each code runs it.

After every step it samples P1, the Buchner sensor's face on the right wall (x = 3.22 m,
y = 0.070–0.160 m, ten points), as taichi-sph's probe does: the Shepard mean of the water's
pressure within 2h of each point, the ten averaged, over the particles within 2h of the wall
only (over all of them the probe took a quarter of PySPH's run time). It writes PROBE_CSV
(time, P1 in Pa) and TIMING_JSON (steps, fluid particles, the stepping loop's wall time from the end of the first
step, so that compiling is left out).

    python pysph_dam_break.py --openmp --dx 0.015 --tf 1.75 -d OUT --disable-output
"""
from __future__ import annotations

import json
import os
import time

import numpy as np
from pysph.base.kernels import CubicSpline
from pysph.base.utils import get_particle_array
from pysph.solver.application import Application
from pysph.sph.integrator import PECIntegrator
from pysph.sph.scheme import WCSPHScheme

H, WIDTH, TANK = 0.6, 1.2, 3.22      # m: the column and the tank (configs/dam_break.toml)
RHO0, G, GAMMA = 1000.0, 9.81, 7.0
C0 = 10.0 * np.sqrt(2.0 * G * H)     # E9's 10 u_max with u_max = sqrt(2 g H), as taichi-sph
HDX, LAYERS = 1.2, 3
P1_Y = np.linspace(0.160, 0.070, 10)  # the sensor's face, as taichi-sph's probe samples it


class DamBreakLikeTaichiSph(Application):
    def add_user_options(self, group):
        group.add_argument("--dx", action="store", type=float, dest="dx", default=0.015,
                           help="particle spacing, m")

    def consume_user_options(self):
        self.dx = self.options.dx
        self.h = HDX * self.dx
        self.samples: list[tuple[float, float]] = []
        self.loop_start, self.first_count = None, 0

    def create_scheme(self):
        return WCSPHScheme(["fluid"], ["boundary"], dim=2, rho0=RHO0, c0=C0, h0=0.01,
                           hdx=HDX, gy=-G, alpha=0.1, beta=0.0, delta=0.1, gamma=GAMMA,
                           hg_correction=True, delta_sph=True)

    def configure_scheme(self):
        self.scheme.configure(h0=self.h, hdx=HDX)
        self.scheme.configure_solver(kernel=CubicSpline(dim=2), integrator_cls=PECIntegrator,
                                     tf=1.75, dt=0.25 * self.h / (1.1 * C0),
                                     adaptive_timestep=True, n_damp=0, pfreq=10 ** 9)

    def create_particles(self):
        dx = self.dx
        xs = np.arange(0.5 * dx, WIDTH, dx)
        ys = np.arange(0.5 * dx, H, dx)
        xf, yf = (a.ravel() for a in np.meshgrid(xs, ys))
        # hydrostatic start, Tait's EOS inverted: p = ρ0 g (H - y)
        b = RHO0 * C0 ** 2 / GAMMA
        rho = RHO0 * (1.0 + RHO0 * G * (H - yf) / b) ** (1.0 / GAMMA)
        fluid = get_particle_array(name="fluid", x=xf, y=yf, h=self.h, m=RHO0 * dx * dx,
                                   rho=rho)
        # three layers of wall particles outside the tank's faces, the top open
        bx = np.arange(-(LAYERS - 0.5) * dx, TANK + LAYERS * dx, dx)
        by = np.arange(-(LAYERS - 0.5) * dx, 1.8, dx)
        gx, gy = (a.ravel() for a in np.meshgrid(bx, by))
        wall = (gx < 0) | (gx > TANK) | (gy < 0)
        boundary = get_particle_array(name="boundary", x=gx[wall], y=gy[wall], h=self.h,
                                      m=RHO0 * dx * dx, rho=RHO0)
        self.scheme.setup_properties([fluid, boundary])
        return [fluid, boundary]

    def post_step(self, solver):
        if self.loop_start is None:           # the first step carries the compiles; the
            # solver counts a step after its post_step, so the steps timed start at count + 1
            self.loop_start, self.first_count = time.perf_counter(), solver.count + 1
        fluid = self.particles[0]
        near = np.flatnonzero(fluid.x > TANK - 2.0 * self.h)   # the probe's reach only
        x, y = fluid.x[near], fluid.y[near]
        r2 = (x[:, None] - TANK) ** 2 + (y[:, None] - P1_Y[None, :]) ** 2
        q = np.sqrt(r2) / self.h
        w = np.where(q < 1, 1 - 1.5 * q ** 2 + 0.75 * q ** 3,
                     np.where(q < 2, 0.25 * (2 - q) ** 3, 0.0))   # the cubic spline's shape
        vol = (fluid.m[near] / fluid.rho[near])[:, None]
        weight = (w * vol).sum(axis=0)
        p = np.where(weight > 0, ((w * vol) * fluid.p[near][:, None]).sum(axis=0)
                     / np.maximum(weight, 1e-30), 0.0)
        self.samples.append((float(solver.t), float(p.mean())))

    def post_process(self, info_fname):
        out = self.output_dir
        wall = time.perf_counter() - self.loop_start if self.loop_start else None
        steps = self.solver.count - (self.first_count or 0)
        with open(os.path.join(out, "probe_P1.csv"), "w") as fh:
            fh.write("time_s,P1_Pa\n")
            fh.writelines(f"{t:.7g},{p:.7g}\n" for t, p in self.samples)
        with open(os.path.join(out, "timing.json"), "w") as fh:
            json.dump({"steps_timed": steps, "steps": self.solver.count,
                       "fluid": int(self.particles[0].get_number_of_particles()),
                       "walls": int(self.particles[1].get_number_of_particles()),
                       "loop_s": wall, "simulated_s": float(self.solver.t),
                       "threads": os.environ.get("OMP_NUM_THREADS")}, fh)


if __name__ == "__main__":
    app = DamBreakLikeTaichiSph()
    app.run()
    app.post_process(app.info_filename)
