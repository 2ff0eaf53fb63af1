"""Playing evaluation episodes, and their per-episode result tables (one CSV row per episode).

:func:`run_episodes` plays an SB3-style agent and returns one record per episode,
:func:`summarise` aggregates them per scene; :func:`play` turns them into a table with the
columns ``episode`` (index within the evaluation), ``scene``, the env's
``episode_metrics`` (``node_recall``, ``steps``, ``edge_recall``,
``path_length``, ``move_success_rate``, ``return``) and ``r0 … rT``, the Node Recall after
k = 0 … T steps (T = the evaluation's step cap; an episode that ended earlier keeps its final
recall). Files are written atomically, so a table that exists is complete; a table written
by the runner also has a ``settings_hash`` column (:mod:`.identity`), and
:func:`check_table` says why a table cannot be used as the one a setting asks for.
"""

from __future__ import annotations

import re
import warnings
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pandas as pd
from tqdm import tqdm

from sb3_essgg.io import CorruptFileError, atomic_open, read_csv_table, stored
from sb3_essgg.metrics import aggregate

METRICS = ("node_recall", "steps", "edge_recall", "path_length", "move_success_rate", "return")
HASH_COLUMN = "settings_hash"
_FIX = "delete it and rerun the ablation runner to recompute it"


def run_episodes(env: gym.Env, agent: Any, n_episodes: int, seed: int | None = None,
                 deterministic: bool = False, on_episode: Callable[[gym.Env, dict], None]
                 | None = None, progress: bool = False) -> list[dict[str, Any]]:
    """Play ``n_episodes`` with an SB3-style ``agent.predict`` on a single (non-vector) env.

    Returns one record per episode: ``episode_metrics`` entries plus ``scene``, ``recalls``
    (Node Recall after 0 … T steps) and ``rewards`` (the env's reward of each of the T steps).
    ``on_episode(env, record)`` runs before the next reset.
    """
    records = []
    for i in tqdm(range(n_episodes), desc="episodes", disable=not progress):
        obs, info = env.reset(seed=seed if i == 0 else None)
        recalls, state, start, done = [info["node_recall"]], None, np.ones(1, bool), False
        rewards: list[float] = []
        while not done:
            action, state = agent.predict(obs, state=state, episode_start=start,
                                          deterministic=deterministic)
            obs, reward, terminated, truncated, info = env.step(action)
            recalls.append(info["node_recall"])
            rewards.append(float(reward))
            start[:] = False
            done = terminated or truncated
        record = dict(info["episode_metrics"], scene=info["scene"], recalls=recalls,
                      rewards=rewards)
        if on_episode is not None:
            on_episode(env, record)
        records.append(record)
    return records


def summarise(records: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Aggregated metrics per scene and over all episodes (key ``"overall"``)."""
    keys = [k for k in records[0] if k not in ("scene", "recalls", "rewards")]
    groups: dict[str, list[dict]] = defaultdict(list)
    for r in records:
        groups[r["scene"]].append({k: r[k] for k in keys})
    out = {name: aggregate(eps) for name, eps in sorted(groups.items())}
    out["overall"] = aggregate([{k: r[k] for k in keys} for r in records])
    return out


def recall_columns(max_steps: int) -> list[str]:
    """``["r0", …, f"r{max_steps}"]``."""
    return [f"r{k}" for k in range(max_steps + 1)]


def curve(df: pd.DataFrame) -> np.ndarray:
    """(episodes, T + 1) Node Recall after k steps of a table's ``r0 … rT`` columns."""
    cols = sorted((c for c in df.columns if re.fullmatch(r"r\d+", c)), key=lambda c: int(c[1:]))
    return df[cols].to_numpy(dtype=np.float64)


def play(env: gym.Env, agent: Any, n_episodes: int, seed: int, max_steps: int,
         deterministic: bool = False, plot_dir: Path | None = None, plots: int = 0
         ) -> pd.DataFrame:
    """Play ``n_episodes`` of ``agent`` (SB3 ``predict``) in ``env`` from ``reset(seed=seed)``
    and return their table. The starts depend only on ``seed`` and the env's scenes (steps draw
    no randomness), so agents evaluated with one seed face the same episodes. The first
    ``plots`` episodes are drawn top-down into ``plot_dir/episode_<i>.png``."""
    count = [0]

    def draw(env_: gym.Env, record: dict[str, Any]) -> None:
        if plot_dir is not None and count[0] < plots:
            env_.unwrapped.top_down(plot_dir / f"episode_{count[0]}.png")
        count[0] += 1

    records = run_episodes(env, agent, n_episodes, seed=seed, deterministic=deterministic,
                           on_episode=draw)
    rows = []
    for i, r in enumerate(records):
        curve = np.asarray(r["recalls"], dtype=np.float64)
        padded = np.full(max_steps + 1, curve[-1])
        padded[: len(curve)] = curve[: max_steps + 1]
        rows.append({"episode": i, "scene": r["scene"], **{k: r[k] for k in METRICS},
                     **dict(zip(recall_columns(max_steps), padded, strict=True))})
    return pd.DataFrame(rows)


def write_table(df: pd.DataFrame, path: Path, settings_hash: str | None = None) -> Path:
    """Write ``df`` as CSV atomically, with ``settings_hash`` in every row if given."""
    if settings_hash is not None:
        df = df.assign(**{HASH_COLUMN: settings_hash})
    with atomic_open(path, "w", newline="") as fh:
        df.to_csv(fh, index=False)
    return path


def read_table(path: Path) -> pd.DataFrame:
    """A table written by :func:`write_table`; :class:`~sb3_essgg.io.CorruptFileError` (a
    ValueError) naming the file if it does not parse or lacks the episode columns."""
    # A hash of digits and 'e' only would otherwise read as a number.
    return read_csv_table(path, "episode table", _FIX,
                          ("episode", "scene", "node_recall", "steps"), dtype={HASH_COLUMN: str})


def check_table(path: Path, settings_hash: str | None, episodes: int | None
                ) -> tuple[pd.DataFrame | None, str | None]:
    """(the table, None) if ``path`` holds the finished table of ``settings_hash`` with
    ``episodes`` rows, else (None, why not: ``"missing"``, unreadable, other settings, too
    few rows). None for either expectation skips that check."""
    if not stored(path).is_file():
        return None, "missing"
    try:
        df = read_table(path)
    except CorruptFileError as err:
        return None, str(err)
    found = str(df[HASH_COLUMN].iloc[0]) if HASH_COLUMN in df.columns and len(df) else None
    if settings_hash is not None and found != settings_hash:
        return None, (f"computed with other settings (hash {str(found)[:12]}, expected "
                      f"{settings_hash[:12]})")
    if episodes is not None and len(df) != episodes:
        return None, f"has {len(df)} of {episodes} episodes"
    return df, None


def ensure_table(path: Path, settings_hash_: str, episodes: int,
                 compute: Callable[[], pd.DataFrame]) -> pd.DataFrame:
    """The table at ``path`` if it is current (:func:`check_table`), else
    ``compute()`` written there with its hash; a warning says why an existing one is redone."""
    df, problem = check_table(path, settings_hash_, episodes)
    if df is not None:
        return df
    if problem != "missing":
        warnings.warn(f"recomputing {path}: {problem}", stacklevel=2)
    write_table(compute(), path, settings_hash_)
    return read_table(path)


def tables_current(folder: Path, tables: dict[str, str], episodes: int) -> bool:
    """Whether every table ``name → hash`` under ``folder`` is current."""
    return all(check_table(folder / name, h, episodes)[0] is not None
               for name, h in tables.items())
