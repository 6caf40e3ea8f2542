"""The solver: the pass list built once per scene (``plan``, no taichi) and the
Taichi ``Simulation`` (``simulation``) that runs it. Import the latter explicitly:
``from taichi_sph.solver.simulation import Simulation``."""
