"""Named scenes and splits shipped with the package, and :func:`load_scene`."""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

from sb3_essgg.scenes.augment import symmetric_variant_paths
from sb3_essgg.scenes.scene import Scene, read_scene_file

DATA_DIR = Path(__file__).parent / "data"
SUFFIX = ".scene.npz"

#: The thesis's splits (section 7.2): ten training kitchens, three unseen test kitchens.
SPLITS: dict[str, tuple[str, ...]] = {
    "train": tuple(f"FloorPlan{i}" for i in (1, 2, 3, 4, 5, 7, 9, 10, 11, 12)),
    "test": ("FloorPlan13", "FloorPlan14", "FloorPlan15"),
}
SPLITS["all"] = SPLITS["train"] + SPLITS["test"]
#: Evaluation splits of layouts never trained on: every kitchen of the base split under the 8
#: symmetries of its grid (:mod:`sb3_essgg.scenes.augment`; ``test-d4`` = 3 × 8 = 24 layouts,
#: the originals included), written once to the augmentation cache.
SYMMETRIC_SPLITS: dict[str, str] = {"train-d4": "train", "test-d4": "test"}

_EXPECTED = (f"expected a split name ({', '.join([*SPLITS, *SYMMETRIC_SPLITS])}), a scene "
             f"name, a path to a {SUFFIX} file, or a list of these")


def list_scenes() -> list[str]:
    """Names of the scenes shipped in the package, in natural order."""
    names = [p.name[: -len(SUFFIX)] for p in DATA_DIR.glob(f"*{SUFFIX}")]
    return sorted(names, key=lambda n: (len(n), n))


@lru_cache(maxsize=64)
def _read_version(path: str, inode: int, mtime_ns: int, size: int) -> Scene:
    """One version of the file at ``path``: a file replaced on disk (a new inode, as with
    ``os.replace``, or another modification time or size) has another key."""
    return read_scene_file(path)


def _load_cached(path: str) -> Scene:
    try:
        st = os.stat(path)
    except OSError:
        return read_scene_file(path)  # raises SceneFormatError naming the missing file
    return _read_version(path, st.st_ino, st.st_mtime_ns, st.st_size)


def load_scene(name_or_path: str | os.PathLike) -> Scene:
    """Load a shipped scene by name (``"FloorPlan1"``) or any ``.scene.npz`` file by path.

    Scenes are immutable, so repeated loads of an unchanged file return the same object; a file
    replaced on disk (other modification time or size) is read again.
    """
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise ValueError(f"scene {name_or_path!r}: expected a scene name or a path to a "
                         f"{SUFFIX} file")
    text = os.fspath(name_or_path)
    if Path(text).is_dir():
        raise ValueError(f"scene {text!r} is a folder: expected a scene name or a path to a "
                         f"{SUFFIX} file (list the folder's files to use them all)")
    if text.endswith(".npz") or os.sep in text or Path(text).is_file():
        return _load_cached(str(Path(text).resolve()))
    path = DATA_DIR / f"{text}{SUFFIX}"
    if not path.is_file():
        raise ValueError(
            f"unknown scene {text!r}: available scenes are {', '.join(list_scenes())}, splits "
            f"{', '.join(SPLITS)} (or pass a path to a {SUFFIX} file)"
        )
    return _load_cached(str(path))


def resolve_scenes(spec: Any) -> list[Scene]:
    """Scenes for a split name (``"train"``, ``"test"``, ``"all"``, or a symmetric split of
    :data:`SYMMETRIC_SPLITS`), a scene name, a path, or a list of these (split names in a list
    expand in place); order is kept, duplicates are an error, anything else is a
    ``ValueError`` naming the value."""
    if isinstance(spec, (str, os.PathLike)):
        items: list[Any] = [spec]
    elif isinstance(spec, Iterable) and not isinstance(spec, (bytes, Mapping)):
        items = list(spec)
    else:
        raise ValueError(f"scenes={spec!r}: {_EXPECTED}")
    expanded: list[str] = []
    for item in items:
        if not isinstance(item, (str, os.PathLike)):
            raise ValueError(f"scenes={spec!r}: entry {item!r} is not a name or path; "
                             f"{_EXPECTED}")
        text = os.fspath(item)
        if text in SYMMETRIC_SPLITS:
            expanded.extend(symmetric_scene_paths(SYMMETRIC_SPLITS[text]))
            continue
        expanded.extend(SPLITS.get(text, (text,)))
    if not expanded:
        raise ValueError(f"scenes={spec!r} is empty: {_EXPECTED}")
    scenes = [load_scene(s) for s in expanded]
    names = [s.name for s in scenes]
    if len(set(names)) != len(names):
        raise ValueError(f"scene list {names} names a scene twice")
    return scenes


def symmetric_scene_paths(split: str, out_dir: str | os.PathLike | None = None) -> list[str]:
    """Every kitchen of ``split`` under the 8 grid symmetries, as files
    (:func:`~sb3_essgg.scenes.augment.symmetric_variant_paths`): the evaluation layouts of
    :data:`SYMMETRIC_SPLITS`."""
    return symmetric_variant_paths(resolve_scenes(split), out_dir)


def augmented_scene_paths(split: str = "train", out_dir: str | os.PathLike | None = None
                          ) -> list[str]:
    """The training kitchens of ``split`` under all 8 symmetries — pass them as the env's
    ``scenes``. Refuses any test kitchen: augmentation is for training only."""
    test = [s.name for s in resolve_scenes(split) if s.name in SPLITS["test"]]
    if test:
        raise ValueError(f"augmented_scene_paths({split!r}): {test} are test kitchens; "
                         "augmentation is for training kitchens only")
    return symmetric_scene_paths(split, out_dir)


def scene_spec(scene: Scene) -> str:
    """What reloads ``scene`` with :func:`load_scene`: its name for a shipped kitchen, else the
    absolute path of its file (e.g. for a demo's recorded ``env_kwargs``)."""
    if scene.source is None:
        raise ValueError(f"scene {scene.name!r} was built in memory: save it "
                         f"(sb3_essgg.scenes.scene.save_scene) to refer to it by path")
    shipped = (DATA_DIR / f"{scene.name}{SUFFIX}").resolve()
    return scene.name if Path(scene.source).resolve() == shipped else str(
        Path(scene.source).resolve())
