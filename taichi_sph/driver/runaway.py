"""A blow-up that no particle check trips, read at every row of series.csv."""
from __future__ import annotations

import math

import numpy as np

from ..config.schema import SceneConfig


def inflow_speed_limit(cfg: SceneConfig) -> float | None:
    """With an inflow, the fastest a particle may go before the run counts as blown up:
    twice the fastest jet plus free fall over the domain's height (None without one)."""
    if not cfg.inflows:
        return None
    fall = math.sqrt(2.0 * math.hypot(*cfg.numerics.gravity)
                     * (cfg.domain.max[1] - cfg.domain.min[1]))
    return 2.0 * (max(f.speed for f in cfg.inflows) + fall)


class Runaway:
    """The energy rising above its start by more than run.max_energy_rise of |E0| (a scene
    without inflow can only lose energy), or, with an inflow, a particle faster than
    inflow_speed_limit. Raises the solver's InstabilityError naming the fastest particle,
    so the run stops as any unstable run does."""

    def __init__(self, cfg: SceneConfig, sim):
        self.sim = sim
        self.fraction = cfg.run.max_energy_rise
        self.start = None
        self.speed_limit = inflow_speed_limit(cfg)

    def check(self, energy: float, states: dict[str, dict]) -> None:
        if self.start is None:
            self.start = energy
            return
        if self.speed_limit is not None:
            speed, phase, k = self._fastest(states)
            if speed > self.speed_limit:
                self._stop(states, phase, k, "a particle faster than twice the jet plus free "
                           f"fall over the domain, {self.speed_limit:.3g} m/s")
        elif self.fraction > 0 and energy - self.start > self.fraction * abs(self.start):
            _, phase, k = self._fastest(states)
            self._stop(states, phase, k,
                       f"the energy rose {(energy - self.start) / abs(self.start):.1%} above "
                       f"its start (run.max_energy_rise = {self.fraction:g})")

    @staticmethod
    def _fastest(states: dict[str, dict]) -> tuple[float, str, int]:
        """(speed, phase, index) of the fastest particle of any phase."""
        best = (-1.0, "", 0)
        for phase, st in states.items():
            if st["v"].shape[0]:
                speed = np.hypot(*st["v"].T)
                k = int(np.argmax(speed))
                best = max(best, (float(speed[k]), phase, k))
        return best

    def _stop(self, states, phase: str, k: int, reason: str):
        from ..solver.checks import InstabilityError
        st = states[phase]
        raise InstabilityError(self.sim.steps, self.sim.time, k, reason, st["x"][k],
                               st["v"][k], phase)
