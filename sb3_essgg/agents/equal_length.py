"""The random walk of a given mean length: the equal-length baseline of every comparison.

:class:`~sb3_essgg.agents.RandomWalkAgent` stops with probability p each step, so under the cap
T = ``max_steps`` its episode length is L = min(G, T) with G geometric on {1, 2, …}, and

    E[L] = Σ_{k=0}^{T-1} (1 − p)^k = (1 − (1 − p)^T) / p,   E[L] → T as p → 0,

which decreases strictly in p from T (p = 0) to 1 (p = 1). :func:`stop_prob_for_mean_length`
inverts it by bisection.
"""

from __future__ import annotations

import numpy as np


def expected_length(stop_prob: float, max_steps: int) -> float:
    """E[L] in steps of the random walk with per-step Stop probability ``stop_prob`` under the
    cap ``max_steps``."""
    p, t = float(stop_prob), int(max_steps)
    if not 0.0 <= p <= 1.0:
        raise ValueError(f"stop_prob={stop_prob!r}: expected a probability in [0, 1]")
    if t < 1:
        raise ValueError(f"max_steps={max_steps!r}: expected a positive integer")
    if p == 0.0:
        return float(t)
    # -expm1(T·log1p(-p)) = 1 − (1 − p)^T without cancellation for small p.
    return float(-np.expm1(t * np.log1p(-p)) / p) if p < 1.0 else 1.0


def stop_prob_for_mean_length(mean_steps: float, max_steps: int, tol: float = 1e-12) -> float:
    """The per-step Stop probability p whose random walk lasts ``mean_steps`` on average under
    the cap ``max_steps`` (``mean_steps == max_steps`` gives p = 0, ``1`` gives p = 1).

    Raises:
        ValueError: ``mean_steps`` outside [1, ``max_steps``].
    """
    t = int(max_steps)
    if t < 1:
        raise ValueError(f"max_steps={max_steps!r}: expected a positive integer")
    target = float(mean_steps)
    if not 1.0 <= target <= t:
        raise ValueError(f"mean_steps={mean_steps!r}: a random walk capped at max_steps={t} "
                         f"lasts between 1 and {t} steps on average; expected a value in that "
                         f"range")
    if target >= t:
        return 0.0
    if target <= 1.0:
        return 1.0
    lo, hi = 0.0, 1.0  # expected_length(lo) > target > expected_length(hi)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if expected_length(mid, t) > target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
