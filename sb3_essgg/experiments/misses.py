"""Which objects an agent leaves unseen, and how hard each one is to see.

Node Recall counts an object once its aggregated visibility V reaches 0.8 (eq. 20). What an
explorer misses at the end of its episodes is rarely random: most objects reach V ≥ 0.8 from a
single look at tens of poses, a few (stove knobs, small things in receptacles, cabinets seen
edge-on) from only 1–3 % of a kitchen's poses. :func:`object_difficulty` gives each object's
*pose support*: the number of poses whose single view already has v ≥ 0.8. A
:class:`MissRecorder` (the ``on_episode`` hook of
:func:`~sb3_essgg.experiments.episodes.run_episodes`) notes which objects were unseen when each
episode ended, and :func:`miss_table` / :func:`by_support` put the two together: miss rate per
object, and per band of pose support the share of objects, their miss rate and their share of
all misses.

``python -m sb3_essgg.evaluate … --misses`` prints the band table for every evaluated agent
and writes ``misses_<agent>_<rule>.csv`` beside ``metrics.csv``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pandas as pd

from sb3_essgg.scenes.scene import OBJECT_TYPES, Scene

#: Upper edges of the pose-support bands (poses with v ≥ 0.8), the last band open.
SUPPORT_BANDS = (10, 20, 40, 80)


def object_difficulty(scene: Scene, threshold: float = 0.8) -> pd.DataFrame:
    """One row per object of ``scene`` (N rows, in node order).

    Columns: ``scene``, ``node`` (index), ``object_id``, ``type`` (name), ``poses_seen`` (poses
    whose single view has v ≥ ``threshold``), ``poses_visible`` (poses with v > 0),
    ``support`` (``poses_seen`` ÷ the scene's 4P poses) and ``in_receptacle`` (it has a parent
    receptacle).
    """
    n = scene.n_objects
    seen = np.bincount(scene.vis_objects, weights=scene.vis_values >= threshold, minlength=n)
    visible = np.bincount(scene.vis_objects, minlength=n)
    return pd.DataFrame({
        "scene": scene.name, "node": np.arange(n), "object_id": scene.object_ids,
        "type": [OBJECT_TYPES[t] for t in scene.object_types],
        "poses_seen": seen.astype(np.int64), "poses_visible": visible.astype(np.int64),
        "support": seen / scene.n_poses, "in_receptacle": scene.parent >= 0,
    })


class MissRecorder:
    """``on_episode(env, record)`` hook: keeps, per finished episode, the scene and the nodes
    whose V was below the seen threshold when it ended (read from the unwrapped
    :class:`~sb3_essgg.envs.essgg_env.ESSGGEnv`'s ``state``, before the next reset)."""

    def __init__(self) -> None:
        self.episodes: list[tuple[str, np.ndarray]] = []  # (scene, unseen node indices)
        self._scenes: dict[str, Scene] = {}
        self._threshold = 0.8  # the env's seen threshold, read at each episode's end

    def __call__(self, env: gym.Env, record: dict[str, Any]) -> None:
        base = env.unwrapped
        self._scenes[base.scene.name] = base.scene
        self._threshold = base.state.config.seen_threshold
        self.episodes.append((base.scene.name, np.flatnonzero(~base.state.seen_mask())))

    def miss_table(self) -> pd.DataFrame:
        """One row per object of every scene played: :func:`object_difficulty`'s columns plus
        ``episodes`` (episodes played in its scene), ``missed`` (episodes that ended with it
        unseen) and ``miss_rate``."""
        if not self.episodes:
            raise ValueError("MissRecorder: no episode was recorded")
        tables = []
        for name, scene in self._scenes.items():
            table = object_difficulty(scene, self._threshold)
            unseen = [nodes for s, nodes in self.episodes if s == name]
            table["episodes"] = len(unseen)
            table["missed"] = np.bincount(np.concatenate(unseen).astype(np.int64),
                                          minlength=scene.n_objects)
            tables.append(table)
        out = pd.concat(tables, ignore_index=True)
        out["miss_rate"] = out["missed"] / out["episodes"]
        return out


def by_support(misses: pd.DataFrame, bands: tuple[int, ...] = SUPPORT_BANDS) -> pd.DataFrame:
    """Per band of pose support (``poses_seen``): ``objects``, ``share_of_objects``,
    ``miss_rate`` (mean over the band's objects of their per-episode miss rate) and
    ``share_of_misses`` (its share of all (episode, object) misses); ``misses`` is a
    :meth:`MissRecorder.miss_table`."""
    edges = [0, *bands, np.inf]
    labels = [f"{lo}–{hi - 1}" for lo, hi in zip(edges[:-2], edges[1:-1], strict=True)]
    labels.append(f"≥ {bands[-1]}")
    band = pd.cut(misses["poses_seen"], edges, right=False, labels=labels)
    total = max(int(misses["missed"].sum()), 1)
    grouped = misses.groupby(band, observed=False)
    return pd.DataFrame({
        "objects": grouped.size(),
        "share_of_objects": grouped.size() / len(misses),
        "miss_rate": grouped["miss_rate"].mean(),
        "share_of_misses": grouped["missed"].sum() / total,
    }).rename_axis("poses_seen")


def format_summary(misses: pd.DataFrame, top: int = 5) -> str:
    """The band table and the ``top`` most missed object types, as printable text."""
    per_episode = misses["missed"].sum() / misses.groupby("scene")["episodes"].first().sum()
    lines = [f"objects unseen at the end of an episode: {per_episode:.2f} on average",
             by_support(misses).to_string(float_format=lambda x: f"{x:.3f}")]
    types = misses.groupby("type")[["missed", "episodes"]].sum()
    types = types[types["missed"] > 0].sort_values("missed", ascending=False).head(top)
    if len(types):
        lines.append("most missed types (misses / object-episodes): " + ", ".join(
            f"{t} {int(r.missed)}/{int(r.episodes)}" for t, r in types.iterrows()))
    return "\n".join(lines)
