"""What an agent's steps do: moves that succeed, moves into walls, and the same failed action
repeated.

An ESSGG-v0 action is (move, rotate); a move onto a blocked cell leaves the agent in place
(``info["move_success"]`` False) while its rotation still happens. A failed move *without* a
rotation is a wasted step, and a deterministic policy whose input does not change after a
failed move tends to repeat it: the pose, the graphs and the last action are then the same as
before. :class:`MoveLog` wraps an env and records every step's action and outcome;
:func:`move_table` counts them per kind.

``python -m sb3_essgg.evaluate … --moves`` prints the table for every evaluated agent and
writes ``moves_<agent>_<rule>.csv`` beside ``metrics.csv``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pandas as pd

#: The kinds of :func:`move_table`, in its row order.
KINDS = ("stop", "rotate only", "move, succeeded", "move, failed", "move + rotate, succeeded",
         "move + rotate, failed")


class MoveLog(gym.Wrapper):
    """Records ``(move, rotate, move_success)`` of every step, one list per episode
    (:attr:`episodes`; the running episode is the last). Observations, rewards and infos pass
    through unchanged."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.episodes: list[list[tuple[int, int, bool]]] = []

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        self.episodes.append([])
        return self.env.reset(**kwargs)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        move, rotate = (int(a) for a in np.asarray(action).reshape(-1)[:2])
        self.episodes[-1].append((move, rotate, bool(info.get("move_success", True))))
        return obs, reward, terminated, truncated, info


def _kind(move: int, rotate: int, ok: bool) -> str:
    if move == 0:
        return "rotate only" if rotate else "stop"
    prefix = "move + rotate" if rotate else "move"
    return f"{prefix}, {'succeeded' if ok else 'failed'}"


def move_table(episodes: list[list[tuple[int, int, bool]]]) -> pd.DataFrame:
    """Per kind of step (:data:`KINDS`, index ``kind``): ``steps`` and ``share`` of all steps,
    and ``repeats``: steps that fail the very action that failed on the step before (same
    move and rotation, same episode)."""
    counts = dict.fromkeys(KINDS, 0)
    repeats = dict.fromkeys(KINDS, 0)
    for steps in episodes:
        for i, (move, rotate, ok) in enumerate(steps):
            kind = _kind(move, rotate, ok)
            counts[kind] += 1
            if i and move and not ok and steps[i - 1] == (move, rotate, False):
                repeats[kind] += 1
    total = max(sum(counts.values()), 1)
    return pd.DataFrame({"steps": counts, "share": {k: v / total for k, v in counts.items()},
                         "repeats": repeats}).rename_axis("kind")


def format_moves(table: pd.DataFrame) -> str:
    """The table as text, with the failed moves' and the repeats' share of all steps."""
    steps = int(table["steps"].sum())
    failed = int(table.loc[["move, failed", "move + rotate, failed"], "steps"].sum())
    moves = failed + int(table.loc[["move, succeeded", "move + rotate, succeeded"],
                                   "steps"].sum())
    return (f"{table.to_string(float_format=lambda v: f'{v:.3f}')}\n"
            f"{steps} steps: moves failed {failed} of {moves}; a failed move without rotation "
            f"(a wasted step) {table.loc['move, failed', 'steps'] / max(steps, 1):.3f} of all "
            f"steps; the same failed action again {int(table['repeats'].sum())}")
