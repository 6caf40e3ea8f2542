"""Scene configs: the schema (frozen dataclasses), its strict TOML loader and the checks
of a config's meaning, and the shapes a config describes.

None of it imports taichi: configs are read and checked before any kernel compiles.
"""
from .errors import ConfigError
from .geometry import tank_wall_boxes, wall_layers
from .loader import config_from_dict, load_config
from .parse import apply_overrides, config_to_dict, parse_override, raw_config
from . import variants
from .schema import SceneConfig

__all__ = ["ConfigError", "SceneConfig", "load_config", "config_from_dict", "config_to_dict",
           "apply_overrides", "parse_override", "raw_config", "tank_wall_boxes", "wall_layers"]
