"""Scene configs: the schema (frozen dataclasses) and its strict TOML loader.

Neither imports taichi: configs are read and checked before any kernel compiles.
"""
from .loader import (ConfigError, apply_overrides, config_from_dict, config_to_dict,
                     load_config, tank_wall_boxes, wall_layers)
from .schema import SceneConfig

__all__ = ["ConfigError", "SceneConfig", "load_config", "config_from_dict", "config_to_dict",
           "apply_overrides", "tank_wall_boxes", "wall_layers"]
