"""Hierarchical bootstrap of a Node Recall difference and its verdict, on synthetic data."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_essgg.experiments import BootstrapResult, bootstrap_diff, verdict


def _recalls(rng: np.random.Generator, mean: float, n_seeds: int, n_eps: int,
             seed_sd: float = 0.02) -> list[np.ndarray]:
    """Per seed, per-episode recalls around a seed mean that itself varies by ``seed_sd``."""
    return [np.clip(rng.normal(mean + rng.normal(0, seed_sd), 0.15, n_eps), 0, 1)
            for _ in range(n_seeds)]


def test_clear_difference_is_better_or_worse_and_the_ci_covers_it():
    rng = np.random.default_rng(0)
    a, b = _recalls(rng, 0.85, 5, 100), _recalls(rng, 0.65, 5, 100)
    res = bootstrap_diff(a, b, n_boot=1000, seed=1)
    assert isinstance(res, BootstrapResult) and res.low < res.diff < res.high
    assert res.low < 0.2 < res.high  # the true difference
    assert verdict(res) == "better" and verdict(res.ci) == "better"
    assert verdict(bootstrap_diff(b, a, n_boot=1000, seed=1)) == "worse"


def test_identical_distributions_are_mostly_not_distinguishable():
    calls = []
    for k in range(20):
        rng = np.random.default_rng(100 + k)
        a, b = _recalls(rng, 0.7, 3, 60), _recalls(rng, 0.7, 3, 60)
        calls.append(verdict(bootstrap_diff(a, b, n_boot=500, seed=k)))
    # 95 % intervals: about 1 in 20 calls a difference; allow a few.
    assert calls.count("not distinguishable") >= 16, calls


def test_ci_width_shrinks_with_more_episodes():
    rng = np.random.default_rng(3)
    widths = []
    for n in (20, 80, 320):
        a, b = rng.uniform(0.5, 1.0, n), rng.uniform(0.4, 0.9, n)  # single seed: flat arrays
        res = bootstrap_diff(a, b, n_boot=1000, seed=0)
        widths.append(res.high - res.low)
    assert widths[0] > 1.5 * widths[1] > 2.25 * widths[2]
    # Theory: width ≈ 2·1.96·sqrt(2·var/n), var of U(0, 0.5) = 1/48.
    assert widths[2] == pytest.approx(2 * 1.96 * np.sqrt(2 / 48 / 320), rel=0.2)


def test_seed_spread_widens_the_interval_beyond_pooled_episodes():
    rng = np.random.default_rng(4)
    spread = [rng.uniform(0, 0.2, 200) + m for m in (0.4, 0.6, 0.8)]  # seeds differ a lot
    ref = [rng.uniform(0, 0.2, 200) + 0.6 for _ in range(3)]
    hier = bootstrap_diff(spread, ref, n_boot=1000, seed=0)
    pooled = bootstrap_diff(np.concatenate(spread), np.concatenate(ref), n_boot=1000, seed=0)
    assert hier.diff == pytest.approx(pooled.diff, abs=1e-9)
    assert (hier.high - hier.low) > 5 * (pooled.high - pooled.low)
    assert verdict(hier) == "not distinguishable"


def test_deterministic_given_seed_and_clear_errors():
    a, b = [0.9, 0.8, 0.7, 0.95], [0.5, 0.6, 0.4, 0.55]
    assert bootstrap_diff(a, b, seed=7) == bootstrap_diff(a, b, seed=7)
    with pytest.raises(ValueError, match="no seeds"):
        bootstrap_diff([], b)
    with pytest.raises(ValueError, match=r"a\[1\]"):
        bootstrap_diff([[0.5], []], b)
    with pytest.raises(ValueError, match="n_boot"):
        bootstrap_diff(a, b, n_boot=10)
    with pytest.raises(ValueError, match="NaN"):
        bootstrap_diff([0.5, np.nan], b)
    with pytest.raises(ValueError, match="low"):
        verdict((0.2, 0.1))
    assert verdict((-0.1, 0.1)) == "not distinguishable" and verdict((-0.3, -0.1)) == "worse"
