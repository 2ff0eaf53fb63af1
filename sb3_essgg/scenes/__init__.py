"""Scene data: the shipped AI2-THOR kitchens, their loader, and rendering."""

from sb3_essgg.scenes.catalog import SPLITS, list_scenes, load_scene, resolve_scenes
from sb3_essgg.scenes.scene import (
    FLAG_NAMES,
    OBJECT_TYPES,
    RELATION_TYPES,
    Scene,
    SceneFormatError,
)

__all__ = [
    "FLAG_NAMES",
    "OBJECT_TYPES",
    "RELATION_TYPES",
    "SPLITS",
    "Scene",
    "SceneFormatError",
    "list_scenes",
    "load_scene",
    "resolve_scenes",
]
