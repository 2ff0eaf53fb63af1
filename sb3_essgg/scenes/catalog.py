"""Named scenes and splits shipped with the package, and :func:`load_scene`."""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from functools import lru_cache
from pathlib import Path

from sb3_essgg.scenes.scene import Scene, read_scene_file

DATA_DIR = Path(__file__).parent / "data"
SUFFIX = ".scene.npz"

#: The thesis's splits (section 7.2): ten training kitchens, three unseen test kitchens.
SPLITS: dict[str, tuple[str, ...]] = {
    "train": tuple(f"FloorPlan{i}" for i in (1, 2, 3, 4, 5, 7, 9, 10, 11, 12)),
    "test": ("FloorPlan13", "FloorPlan14", "FloorPlan15"),
}
SPLITS["all"] = SPLITS["train"] + SPLITS["test"]


def list_scenes() -> list[str]:
    """Names of the scenes shipped in the package, in natural order."""
    names = [p.name[: -len(SUFFIX)] for p in DATA_DIR.glob(f"*{SUFFIX}")]
    return sorted(names, key=lambda n: (len(n), n))


@lru_cache(maxsize=64)
def _load_cached(path: str) -> Scene:
    return read_scene_file(path)


def load_scene(name_or_path: str | os.PathLike) -> Scene:
    """Load a shipped scene by name (``"FloorPlan1"``) or any ``.scene.npz`` file by path.

    Scenes are immutable, so repeated loads of the same file return the same object.
    """
    text = os.fspath(name_or_path)
    if text.endswith(".npz") or os.sep in text or Path(text).is_file():
        return _load_cached(str(Path(text).resolve()))
    path = DATA_DIR / f"{text}{SUFFIX}"
    if not path.is_file():
        raise ValueError(
            f"unknown scene {text!r}: available scenes are {', '.join(list_scenes())} "
            f"(or pass a path to a {SUFFIX} file)"
        )
    return _load_cached(str(path))


def resolve_scenes(spec: str | os.PathLike | Iterable[str | os.PathLike]) -> list[Scene]:
    """Scenes for a split name (``"train"``, ``"test"``, ``"all"``), a scene name, a path, or a
    list of names/paths; order is kept, duplicates are an error."""
    if isinstance(spec, (str, os.PathLike)):
        text = os.fspath(spec)
        items: Sequence[str | os.PathLike] = SPLITS[text] if text in SPLITS else [text]
    else:
        items = list(spec)
    if not items:
        raise ValueError("no scenes given: expected a split name, a scene name or a list")
    scenes = [load_scene(s) for s in items]
    names = [s.name for s in scenes]
    if len(set(names)) != len(names):
        raise ValueError(f"scene list {names} names a scene twice")
    return scenes
