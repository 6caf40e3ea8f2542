"""Taichi building blocks: backend start-up, smoothing kernels, particle sets, cell lists."""
