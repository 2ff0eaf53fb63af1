"""Evaluation metrics of the thesis (section 7.1, eq. 20–22), aggregated over episodes.

* Node Recall (eq. 20): fraction of a scene's objects whose aggregated visibility V ≥ 0.8.
* Mean Steps (eq. 21): mean episode length.
* Steps for Score 1 (eq. 22): ``MeanSteps / max(ε, NodeRecall)``, ε = 1e-6 — a heuristic linear
  extrapolation, to be read with the thesis's caveats.
* Recall-after-k-steps curve: mean Node Recall after k steps, an episode that ended earlier
  keeping its final recall.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np

EPSILON = 1e-6


def node_recall(visibility: np.ndarray, threshold: float = 0.8) -> float:
    """Eq. 20 for one scene: ``visibility`` (N,) aggregated V of *all* scene objects (0 if never
    seen)."""
    v = np.asarray(visibility, dtype=np.float64)
    if v.ndim != 1 or v.size == 0:
        raise ValueError(f"visibility must be a non-empty 1-D array, got shape {v.shape}")
    return float(np.mean(v >= threshold))


def mean_steps(steps: Iterable[float]) -> float:
    """Eq. 21: mean episode length."""
    s = np.asarray(list(steps), dtype=np.float64)
    if s.size == 0:
        raise ValueError("mean_steps of no episodes")
    return float(s.mean())


def steps_for_score_1(mean_steps_: float, recall: float, eps: float = EPSILON) -> float:
    """Eq. 22: ``mean_steps / max(eps, recall)``."""
    return float(mean_steps_) / max(eps, float(recall))


def recall_curve(recalls: Sequence[Sequence[float]], max_steps: int) -> np.ndarray:
    """Mean Node Recall after k = 0 … max_steps steps, (max_steps + 1,) float64: the mean of
    :func:`recall_curves`."""
    return recall_curves(recalls, max_steps).mean(axis=0)


def recall_curves(recalls: Sequence[Sequence[float]], max_steps: int) -> np.ndarray:
    """Per-episode Node Recall after k = 0 … max_steps steps, (episodes, max_steps + 1).

    Args:
        recalls: per episode, the Node Recall after 0, 1, …, T steps (T ≤ max_steps; index 0 is
            the reset view). Shorter episodes are padded with their last value.
    """
    if not recalls:
        raise ValueError("recall_curve of no episodes")
    out = np.empty((len(recalls), max_steps + 1), dtype=np.float64)
    for i, r in enumerate(recalls):
        r = np.asarray(r, dtype=np.float64)
        if r.size == 0 or r.size > max_steps + 1:
            raise ValueError(f"episode {i}: {r.size} recall values, expected 1 … {max_steps + 1}")
        out[i, : r.size] = r
        out[i, r.size:] = r[-1]
    return out


def aggregate(episodes: Sequence[Mapping[str, float]]) -> dict[str, float]:
    """``<metric>_mean`` and ``<metric>_std`` over episodes of each per-episode metric
    (``info["episode_metrics"]``), ``steps_for_score_1`` = eq. 22 on the means (the only
    definition: a per-episode ratio explodes when an episode's recall is 0) and ``episodes``
    (an int)."""
    if not episodes:
        raise ValueError("aggregate of no episodes")
    out: dict[str, float] = {"episodes": len(episodes)}
    for key in episodes[0]:
        vals = np.array([float(e[key]) for e in episodes], dtype=np.float64)
        out[f"{key}_mean"] = float(vals.mean())
        out[f"{key}_std"] = float(vals.std())
    out["steps_for_score_1"] = steps_for_score_1(out["steps_mean"], out["node_recall_mean"])
    return out


def mean_and_ci(curves: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(episodes, K) per-episode curves → (mean (K,), 95 % CI half-width of the mean (K,))."""
    curves = np.asarray(curves, dtype=np.float64)
    mean = curves.mean(axis=0)
    if len(curves) < 2:
        return mean, np.zeros_like(mean)
    return mean, 1.96 * curves.std(axis=0, ddof=1) / np.sqrt(len(curves))
