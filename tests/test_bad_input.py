"""Bad input gets a clear error naming the thing, the value and what was expected."""

from __future__ import annotations

import gymnasium as gym
import pytest

import sb3_essgg  # noqa: F401  (registers ESSGG-v0)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"step_penalty": float("nan")}, "step_penalty=nan: expected a finite number"),
    ({"lambda_d": float("inf")}, "lambda_d=inf: expected a finite number"),
    ({"alpha": 1.5}, r"alpha=1.5: expected a weight in \[0, 1\]"),
    ({"seen_threshold": 0.0}, r"seen_threshold=0.0: expected \(0, 1\]"),
    ({"step_penalty": "0.01"}, "step_penalty='0.01': expected a finite number"),
    ({"lssg_cache_poses": 0}, "lssg_cache_poses=0: expected a positive integer"),
])
def test_env_numbers_are_checked_at_construction(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gym.make("ESSGG-v0", scenes="FloorPlan4", observe_rgb=False, **kwargs)
