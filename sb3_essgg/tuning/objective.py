"""The thesis's length-calibrated tuning objective (6.4.4).

A trial's score is the mean Node Recall of its evaluation episodes times a length factor f of
their mean length: f = 1 up to ``target_steps`` (25), falling linearly to ``floor`` (0.9) at
``target_steps + window`` (30), and 0 beyond. Episodes are evaluated in blocks (25 episodes in
the thesis, the zoo's ``--eval-episodes``); the score uses the last ``last_blocks`` blocks of
training, and a trial with K seeds averages the K per-seed scores.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LengthObjective:
    """f(mean steps) and the score ``node_recall × f``.

    :param target_steps: mean episode length (steps) up to which f = 1 (thesis: 25).
    :param window: steps over which f falls linearly from 1 to ``floor`` (thesis: 5, so
        f(30) = 0.9); longer episodes score 0.
    :param floor: f at ``target_steps + window`` (thesis: 0.9).
    """

    target_steps: float = 25.0
    window: float = 5.0
    floor: float = 0.9

    def __post_init__(self) -> None:
        if not (math.isfinite(self.target_steps) and self.target_steps > 0):
            raise ValueError(f"target_steps={self.target_steps!r}: expected a finite number > 0")
        if not (math.isfinite(self.window) and self.window > 0):
            raise ValueError(f"window={self.window!r}: expected a finite number > 0 (steps)")
        if not 0.0 <= self.floor <= 1.0:
            raise ValueError(f"floor={self.floor!r}: expected a factor in [0, 1]")

    def length_factor(self, mean_steps: float) -> float:
        """f(mean_steps) ∈ [0, 1]; ``mean_steps`` in env steps per episode."""
        if not (math.isfinite(mean_steps) and mean_steps >= 0):
            raise ValueError(f"mean_steps={mean_steps!r}: expected a finite number ≥ 0")
        over = mean_steps - self.target_steps
        if over <= 0:
            return 1.0
        if over <= self.window:
            return 1.0 - (1.0 - self.floor) * over / self.window
        return 0.0

    def score(self, node_recall: float, mean_steps: float) -> float:
        """``node_recall × f(mean_steps)``; ``node_recall`` ∈ [0, 1]."""
        if not 0.0 <= node_recall <= 1.0:
            raise ValueError(f"node_recall={node_recall!r}: expected a fraction in [0, 1]")
        return node_recall * self.length_factor(mean_steps)


@dataclass(frozen=True)
class EvalBlock:
    """One evaluation of a training run: means over ``episodes`` episodes."""

    node_recall: float
    mean_steps: float
    episodes: int

    @classmethod
    def from_episodes(cls, node_recall: Sequence[float], steps: Sequence[float]) -> EvalBlock:
        """The block of per-episode Node Recall and step counts (equal lengths, ≥ 1)."""
        if len(node_recall) != len(steps) or not node_recall:
            raise ValueError(f"an evaluation block needs ≥ 1 episode and as many recalls as "
                             f"lengths: got {len(node_recall)} recalls, {len(steps)} lengths")
        return cls(float(np.mean(node_recall)), float(np.mean(steps)), len(node_recall))


@dataclass(frozen=True)
class RunScore:
    """The score of one seeded run, from its last evaluation blocks."""

    node_recall: float
    mean_steps: float
    length_factor: float
    value: float
    blocks_used: int


def run_score(blocks: Sequence[EvalBlock], objective: LengthObjective,
              last_blocks: int = 1) -> RunScore:
    """Score a run from the mean Node Recall and mean steps of its last ``last_blocks`` blocks
    (episode-weighted), f applied to that mean length."""
    if last_blocks < 1:
        raise ValueError(f"last_blocks={last_blocks!r}: expected ≥ 1")
    if not blocks:
        raise ValueError("no evaluation block: the run finished before its first evaluation "
                         "(raise -n or lower --n-evaluations)")
    used = blocks[-last_blocks:]
    weights = np.array([b.episodes for b in used], dtype=float)
    recall = float(np.average([b.node_recall for b in used], weights=weights))
    steps = float(np.average([b.mean_steps for b in used], weights=weights))
    factor = objective.length_factor(steps)
    return RunScore(recall, steps, factor, recall * factor, len(used))


@dataclass(frozen=True)
class TrialScore:
    """A trial's value: the mean of its runs' scores; the other fields are run means too."""

    value: float
    node_recall: float
    mean_steps: float
    length_factor: float

    @classmethod
    def mean_of(cls, runs: Sequence[RunScore]) -> TrialScore:
        if not runs:
            raise ValueError("a trial score needs ≥ 1 run")
        return cls(*(float(np.mean([getattr(r, k) for r in runs]))
                     for k in ("value", "node_recall", "mean_steps", "length_factor")))
