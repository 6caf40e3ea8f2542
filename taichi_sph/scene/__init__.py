"""Initial particle sets built from a config with numpy alone (no taichi)."""
from .build import Scene, build_scene

__all__ = ["Scene", "build_scene"]
