"""Whole-scene diagnostics computed on the host (float64): the energy of each phase.

numpy only, from the arrays ``Simulation.water_state`` and ``soil_state`` return (or a
frame's): for a script that reads a run's frames. series.csv holds the same sums, taken on
the device (solver/series.py) and checked against these (tests/physics/test_series_sums.py).
"""
from __future__ import annotations

import numpy as np


def internal_energy_per_mass(rho: np.ndarray, rho0: float, c0: float) -> np.ndarray:
    """e(ρ) = ∫ p/ρ² dρ for the linear EOS (E8): c_f0² [ln(ρ/ρ_0) + ρ_0/ρ - 1] ≥ 0."""
    return c0 * c0 * (np.log(rho / rho0) + rho0 / rho - 1.0)


def water_energy(state: dict, gravity, rho0: float, c0: float) -> dict[str, float]:
    """Kinetic, potential (zero at y = 0) and compressional energy of the water, J per m
    of depth. v is at the half step of leap-frog, so the sum oscillates slightly."""
    m = state["mass"]
    kinetic = 0.5 * float(np.sum(m * np.sum(state["v"] ** 2, axis=1)))
    potential = -float(np.sum(m * (state["x"] @ np.asarray(gravity, dtype=np.float64))))
    internal = float(np.sum(m * internal_energy_per_mass(state["rho"], rho0, c0)))
    return {"kinetic": kinetic, "potential": potential, "internal": internal,
            "total": kinetic + potential + internal}


def soil_energy(state: dict, gravity, shear_modulus: float, bulk_modulus: float) -> dict[str, float]:
    """Kinetic, potential (zero at y = 0) and elastic strain energy of the soil, J per m of
    depth: the elastic part per volume is s:s/(4G) + (I1/3)²/(2K) = J2/(2G) + (I1/3)²/(2K)
    (isotropic Hooke's law, s the deviatoric stress; J2 and I1/3 as ``SoilPhase.state``
    gives them), over V = m/ρ. Plastic flow dissipates, so the total falls in a collapse."""
    m = state["mass"]
    kinetic = 0.5 * float(np.sum(m * np.sum(state["v"] ** 2, axis=1)))
    potential = -float(np.sum(m * (state["x"] @ np.asarray(gravity, dtype=np.float64))))
    mean, j2 = state["mean_stress"], state["sqrt_j2"] ** 2
    volume = m / state["rho"]
    elastic = float(np.sum(volume * (j2 / (2.0 * shear_modulus)
                                     + mean ** 2 / (2.0 * bulk_modulus))))
    return {"kinetic": kinetic, "potential": potential, "internal": elastic,
            "total": kinetic + potential + elastic}
