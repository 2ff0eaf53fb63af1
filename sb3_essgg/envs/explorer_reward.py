"""A switchable shaped reward that pays for the evaluation metric directly.

The thesis reward (eq. 17–19) is dominated by edge recall (weight 1 against 0.1 for node
recall), while the agents are judged on Node Recall. :class:`RecallReward` replaces the env's
reward by

    r_t = ΔR_node,t + β · Δ(Σ_i V_i / N)_t − ρ

with R_node the Node Recall (eq. 20), V_i the aggregated visibility of scene object i (0 while
unseen), N the scene's object count and ρ a per-step cost. ρ sets where stopping pays: the
policy should Stop once the expected recall gain of one more step falls below ρ. The reward
reads the env's ground truth (like the thesis reward does); the policy's observation does not.
The thesis reward stays the env's default; this wrapper is opted into (e.g. as a second
rl-zoo ``env_wrapper``).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from sb3_essgg.arguments import checked
from sb3_essgg.envs.essgg_env import ESSGGEnv


def env_name(env: object) -> str:
    """How an error names ``env``: its base class and its registered id, e.g.
    ``CartPoleEnv (CartPole-v1)``."""
    base = env.unwrapped if isinstance(env, gym.Env) else env
    spec = getattr(getattr(env, "spec", None), "id", None)
    return f"{type(base).__name__}{f' ({spec})' if spec else ''}"


def essgg_base(env: object, wrapper: str) -> ESSGGEnv:
    """The ``ESSGG-v0`` env under ``env`` (any wrappers around it), which ``wrapper`` reads;
    a ValueError naming the wrapper and what it got for any other env."""
    base = env.unwrapped if isinstance(env, gym.Env) else env
    if not isinstance(base, ESSGGEnv):
        raise ValueError(f"{wrapper} needs an ESSGG-v0 env (sb3_essgg.envs.ESSGGEnv, in any "
                         f"wrappers), got {env_name(env)}")
    return base


class RecallReward(gym.Wrapper):
    """``r_t = ΔR_node + beta · Δ(ΣV / N) − rho`` (see the module docstring).

    Args:
        env: an ``ESSGG-v0`` env (any wrapper around it).
        rho: per-step cost, every step (Stop included).
        beta: weight of the mean-visibility gain (partial progress on under-seen objects).

    Another env, or a ``rho`` / ``beta`` that is not a finite number ≥ 0 (NaN, a string such
    as ``'0.01'``), is a ValueError naming it.
    """

    def __init__(self, env: gym.Env, rho: float = 0.01, beta: float = 0.1) -> None:
        self.base = essgg_base(env, "RecallReward")
        super().__init__(env)
        self.rho = checked("rho", rho, low=0)
        self.beta = checked("beta", beta, low=0)
        self._last = 0.0

    def _potential(self) -> float:
        st = self.base.state
        return float(st.node_recall + self.beta * st.V.sum() / st.scene.n_objects)

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._last = self._potential()
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, _, terminated, truncated, info = self.env.step(action)
        now = self._potential()
        reward = now - self._last - self.rho
        self._last = now
        return obs, float(reward), terminated, truncated, info
