"""What an artifact was computed with: a hash of its resolved settings.

Every training run, evaluation table and baseline table of an experiment folder records the
sha256 of its settings (:func:`settings_hash`), so a rerun can tell a finished artifact from
one computed with other settings. The hash is over the canonical JSON of the settings
(:func:`canonical_json`: sorted keys, no whitespace, tuples as lists, classes and functions by
their import path), so it does not depend on dict order or on the process. The shipped scene
data enter through :func:`scene_data_fingerprint`, a hash of the files under
``sb3_essgg/scenes/data`` (names and contents), so regenerated scenes make old results stale.
"""

from __future__ import annotations

import functools
import hashlib
import json
from importlib import resources
from pathlib import Path
from typing import Any


def _jsonable(obj: Any) -> Any:
    """A JSON stand-in for the values zoo blocks hold besides JSON types."""
    name = getattr(obj, "__qualname__", None)
    if name is not None and callable(obj):  # classes and functions, e.g. an extractor class
        return f"{obj.__module__}.{name}"
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "item"):  # numpy scalars
        return obj.item()
    # A repr could hold a memory address and change from process to process.
    raise TypeError(f"settings value {obj!r} of type {type(obj).__name__} has no stable "
                    "JSON form; expected JSON types, paths, classes or functions")


def canonical_json(settings: Any) -> str:
    """``settings`` as JSON with sorted keys and no whitespace (the hashed form)."""
    return json.dumps(settings, sort_keys=True, separators=(",", ":"), default=_jsonable,
                      ensure_ascii=False)


def settings_hash(settings: Any) -> str:
    """sha256 (64 hex digits) of :func:`canonical_json` of ``settings``."""
    return hashlib.sha256(canonical_json(settings).encode("utf-8")).hexdigest()


def file_sha256(path: str | Path) -> str:
    """sha256 of a file's bytes (e.g. a warm-start encoder)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@functools.cache
def scene_data_fingerprint() -> str:
    """sha256 over the names and sha256s of the shipped scene data files (about 1 MB, read
    once per process)."""
    data = resources.files("sb3_essgg.scenes") / "data"
    parts = sorted((p.name, hashlib.sha256(p.read_bytes()).hexdigest())
                   for p in data.iterdir() if p.is_file())
    return settings_hash(parts)


def as_plain(settings: Any) -> Any:
    """``settings`` as the plain JSON value it is hashed as (what records store)."""
    return json.loads(canonical_json(settings))


def flat_settings(settings: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(settings, dict) and settings:
        out: dict[str, Any] = {}
        for key, value in settings.items():
            out.update(flat_settings(value, f"{prefix}.{key}" if prefix else str(key)))
        return out
    return {prefix: settings}


def differences(old: Any, new: Any, limit: int = 6) -> str:
    """The settings that differ, as ``key: old → new`` (dotted keys, at most ``limit``)."""
    a, b = flat_settings(as_plain(old)), flat_settings(as_plain(new))
    keys = sorted(k for k in set(a) | set(b) if a.get(k, "∅") != b.get(k, "∅"))
    shown = [f"{k}: {json.dumps(a.get(k))} → {json.dumps(b.get(k))}" for k in keys[:limit]]
    more = f" and {len(keys) - limit} more" if len(keys) > limit else ""
    return ", ".join(shown) + more if shown else "none recorded"
