"""Scene data: the data model (:mod:`.scene`) and the shipped kitchens (:mod:`.catalog`);
the data pipeline lives in :mod:`.pipeline`, drawing in :mod:`.drawing`."""

from sb3_essgg.scenes.catalog import (
    SPLITS,
    SYMMETRIC_SPLITS,
    list_scenes,
    load_scene,
    resolve_scenes,
)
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
    "SYMMETRIC_SPLITS",
    "Scene",
    "SceneFormatError",
    "list_scenes",
    "load_scene",
    "resolve_scenes",
]
