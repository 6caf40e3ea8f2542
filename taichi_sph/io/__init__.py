"""Output helpers for taichi-sph: VTK snapshots, TOML config dumps and progress display.

The submodules are plain Python + numpy and are deliberately not imported here, so
that importing one of them never pulls in the others.
"""
