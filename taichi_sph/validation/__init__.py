"""Validation against reference data: loaders for the shipped files, metrics, figures.

``reference`` reads the experiment and analytic files in ``taichi_sph/reference`` (their origin
in ``reference/PROVENANCE.md``), ``metrics`` reduces simulated histories to comparable numbers
with numpy only, and ``plots`` draws the comparison figures headless. Nothing here imports
taichi, so validation runs on any machine from saved results.
"""
