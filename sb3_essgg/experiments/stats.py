"""Is agent A better than agent B? A hierarchical bootstrap over seeds × episodes.

The quantity is the difference in mean Node Recall, ``mean(A) − mean(B)``, where an agent's
mean is the mean over its seeds of the per-seed mean over episodes (every seed weighs the same,
whatever its episode count). Each bootstrap replicate resamples, independently for A and B, the
seeds with replacement and then, within every drawn seed, its episodes with replacement — so the
interval carries both the seed-to-seed spread (training runs differ) and the episode noise. With
one seed only the episodes are resampled. The 95 % interval is the percentile interval of the
replicates; :func:`verdict` reads it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

VERDICTS = ("better", "not distinguishable", "worse")


@dataclass(frozen=True)
class BootstrapResult:
    """``diff`` = mean(A) − mean(B); ``low`` / ``high`` its ``level`` percentile interval."""

    diff: float
    low: float
    high: float
    level: float
    n_boot: int

    @property
    def ci(self) -> tuple[float, float]:
        return self.low, self.high


def _per_seed(x: np.ndarray | Sequence[Sequence[float]], name: str) -> list[np.ndarray]:
    """A list of 1-D float arrays, one per seed; a flat array is one seed."""
    flat = np.ndim(x) == 1 if isinstance(x, np.ndarray) else len(x) > 0 and np.ndim(x[0]) == 0
    if flat:
        seeds = [np.asarray(x, dtype=np.float64)]
    else:
        seeds = [np.asarray(s, dtype=np.float64) for s in x]
    if not seeds:
        raise ValueError(f"{name}: no seeds; expected per-seed arrays of per-episode recalls")
    for i, s in enumerate(seeds):
        if s.ndim != 1 or s.size == 0:
            raise ValueError(f"{name}[{i}]: expected a non-empty 1-D array of per-episode "
                             f"recalls, got shape {s.shape}")
        if not np.all(np.isfinite(s)):
            raise ValueError(f"{name}[{i}]: contains NaN or infinite values")
    return seeds


def _replicates(seeds: list[np.ndarray], n_boot: int, rng: np.random.Generator) -> np.ndarray:
    """(n_boot,) hierarchical bootstrap replicates of the mean of per-seed means."""
    s = len(seeds)
    # Episode-resampled mean of each seed, one independent draw per (replicate, position).
    means = np.empty((s, n_boot, s))
    for k, eps in enumerate(seeds):
        idx = rng.integers(len(eps), size=(n_boot, s, len(eps)))
        means[k] = eps[idx].mean(axis=2)
    if s == 1:
        return means[0, :, 0]
    pick = rng.integers(s, size=(n_boot, s))
    return means[pick, np.arange(n_boot)[:, None], np.arange(s)[None, :]].mean(axis=1)


def bootstrap_diff(a: np.ndarray | Sequence[Sequence[float]],
                   b: np.ndarray | Sequence[Sequence[float]], n_boot: int = 2000,
                   seed: int | None = 0, level: float = 0.95) -> BootstrapResult:
    """Difference in mean Node Recall of agent ``a`` minus agent ``b`` with a bootstrap CI.

    Args:
        a, b: per seed, the per-episode Node Recalls (a list of 1-D arrays, lengths may differ),
            or one 1-D array for a single seed.
        n_boot: bootstrap replicates.
        seed: seeds the resampling (same inputs and seed → same interval).
        level: coverage of the percentile interval.
    """
    if int(n_boot) < 100:
        raise ValueError(f"n_boot={n_boot!r}: expected at least 100 replicates")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level={level!r}: expected a coverage in (0, 1)")
    sa, sb = _per_seed(a, "a"), _per_seed(b, "b")
    rng = np.random.default_rng(seed)
    reps = _replicates(sa, int(n_boot), rng) - _replicates(sb, int(n_boot), rng)
    diff = float(np.mean([s.mean() for s in sa]) - np.mean([s.mean() for s in sb]))
    tail = 100 * (1 - level) / 2
    low, high = np.percentile(reps, [tail, 100 - tail])
    return BootstrapResult(diff, float(low), float(high), float(level), int(n_boot))


def verdict(ci: BootstrapResult | tuple[float, float]) -> str:
    """``"better"`` if the interval lies above 0, ``"worse"`` below 0, else
    ``"not distinguishable"``."""
    low, high = ci.ci if isinstance(ci, BootstrapResult) else (float(ci[0]), float(ci[1]))
    if low > high:
        raise ValueError(f"confidence interval ({low}, {high}): expected low ≤ high")
    if low > 0:
        return "better"
    if high < 0:
        return "worse"
    return "not distinguishable"
