"""Bounded LRU caches of rendered views: :class:`RenderCache` and the process-wide
:func:`shared_render_cache` every env uses unless given its own."""

from __future__ import annotations

import os
from collections import OrderedDict
from collections.abc import Callable, Hashable
from functools import lru_cache

import numpy as np


class RenderCache:
    """Bounded-memory LRU cache of rendered views ``(rgb, depth)``.

    Keys are any hashable chosen by the caller, e.g. ``(scene_name, pose_index, camera)``.
    Stored arrays are made read-only so no caller can corrupt the cache: copy before editing.
    An entry larger than ``max_bytes`` on its own is returned but not kept. Not thread-safe.
    """

    def __init__(self, max_bytes: int = 1 << 30) -> None:
        if max_bytes < 0:
            raise ValueError(f"max_bytes must be >= 0, got {max_bytes}")
        self.max_bytes = int(max_bytes)
        self._store: OrderedDict[Hashable, tuple[np.ndarray, np.ndarray]] = OrderedDict()
        self.nbytes = 0  # summed nbytes of the stored arrays
        self.hits = 0
        self.misses = 0

    def get_or_render(
        self, key: Hashable, fn: Callable[[], tuple[np.ndarray, np.ndarray]]
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return the cached ``(rgb, depth)`` for ``key``, calling ``fn()`` on a miss."""
        entry = self._store.get(key)
        if entry is not None:
            self._store.move_to_end(key)
            self.hits += 1
            return entry
        self.misses += 1
        rgb, depth = fn()
        rgb.setflags(write=False)
        depth.setflags(write=False)
        self._store[key] = (rgb, depth)
        self.nbytes += rgb.nbytes + depth.nbytes
        while self.nbytes > self.max_bytes and self._store:
            _, (old_rgb, old_depth) = self._store.popitem(last=False)
            self.nbytes -= old_rgb.nbytes + old_depth.nbytes
        return rgb, depth

    def __len__(self) -> int:
        return len(self._store)

    def __contains__(self, key: Hashable) -> bool:
        return key in self._store

    def clear(self) -> None:
        """Drop every entry (hit/miss counters are kept)."""
        self._store.clear()
        self.nbytes = 0


@lru_cache(maxsize=1)
def shared_render_cache() -> RenderCache:
    """The process-wide render cache (renders depend only on the pose): an LRU of
    ``ESSGG_RENDER_CACHE_MB`` MB (default 1536), created on first use."""
    return RenderCache(max_bytes=int(os.environ.get("ESSGG_RENDER_CACHE_MB", "1536")) << 20)
