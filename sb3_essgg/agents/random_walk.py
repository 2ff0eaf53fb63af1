"""Non-learning reference agents with SB3's ``predict`` interface.

Both follow ``predict(observation, state=None, episode_start=None, deterministic=False)`` →
``(actions, state)`` like ``RecurrentPPO``, so they run wherever a trained policy does (our
evaluation loop, the zoo's enjoy script, a VecEnv). Actions are ``(move, rotate)`` pairs of
``MultiDiscrete([5, 3])``; ``(0, 0)`` is Stop.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: All 15 (move, rotate) pairs; row 0 is Stop.
ALL_ACTIONS = np.array([(m, r) for m in range(5) for r in range(3)], dtype=np.int64)
SPIN = np.array([0, 2], dtype=np.int64)  # Pass + RotateRight: turn 90° in place


def batch_state(observation: dict[str, np.ndarray], state: np.ndarray | None
                ) -> tuple[bool, int, np.ndarray]:
    """SB3 ``predict`` inputs of a step-counting agent: (batched, n_envs, steps (n_envs,)
    int64 — zeros when ``state`` is None)."""
    batched = np.asarray(observation["pose"]).ndim == 2
    n = len(observation["pose"]) if batched else 1
    steps = np.zeros(n, dtype=np.int64) if state is None else np.array(state, dtype=np.int64)
    return batched, n, steps


class RandomWalkAgent:
    """Uniform random walk: Stop with probability ``stop_prob``, otherwise one of the 14 other
    actions uniformly. The default ``stop_prob = 1/15`` is uniform over all 15 actions.

    State (per env): the number of steps taken in the current episode, (n_envs,) int64.
    """

    name = "random"

    def __init__(self, stop_prob: float = 1 / 15, seed: int | None = None) -> None:
        if not 0.0 <= stop_prob <= 1.0:
            raise ValueError(f"stop_prob={stop_prob!r}: expected a probability in [0, 1]")
        self.stop_prob = float(stop_prob)
        self.rng = np.random.default_rng(seed)

    def _walk(self, n: int) -> np.ndarray:
        idx = self.rng.integers(1, len(ALL_ACTIONS), size=n)
        idx[self.rng.random(n) < self.stop_prob] = 0
        return ALL_ACTIONS[idx]

    def _act(self, steps: np.ndarray) -> np.ndarray:
        return self._walk(len(steps))

    def predict(self, observation: dict[str, np.ndarray], state: np.ndarray | None = None,
                episode_start: np.ndarray | None = None, deterministic: bool = False
                ) -> tuple[np.ndarray, np.ndarray]:
        """Actions for a single observation ((2,) int64) or a VecEnv batch ((n_envs, 2))."""
        batched, n, steps = batch_state(observation, state)
        if episode_start is not None:
            steps[np.asarray(episode_start, dtype=bool).reshape(n)] = 0
        actions = self._act(steps)
        return (actions if batched else actions[0]), steps + 1

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self._params()})"

    def _params(self) -> str:
        return f"stop_prob={self.stop_prob:.3f}"


class SpinThenRandomWalkAgent(RandomWalkAgent):
    """The loophole policy of thesis section 7.5: turn in place for ``spin_steps`` steps (two
    full turns by default, re-observing the same four views), then random-walk.

    Under ``visibility_update="every_step"`` the repeated views keep raising V, so this scores
    well without exploring; the stricter modes remove that credit.
    """

    name = "spin"

    def __init__(self, spin_steps: int = 8, stop_prob: float = 1 / 15,
                 seed: int | None = None) -> None:
        super().__init__(stop_prob=stop_prob, seed=seed)
        if spin_steps < 0:
            raise ValueError(f"spin_steps={spin_steps!r}: expected ≥ 0")
        self.spin_steps = int(spin_steps)

    def _act(self, steps: np.ndarray) -> np.ndarray:
        actions = self._walk(len(steps))
        actions[steps < self.spin_steps] = SPIN
        return actions

    def _params(self) -> str:
        return f"spin_steps={self.spin_steps}, {super()._params()}"


AGENTS: dict[str, type[RandomWalkAgent]] = {"random": RandomWalkAgent,
                                             "spin": SpinThenRandomWalkAgent}


def make_agent(name: str, **kwargs: Any) -> RandomWalkAgent:
    """A reference agent by name (``"random"`` or ``"spin"``)."""
    if name not in AGENTS:
        raise ValueError(f"unknown agent {name!r}: expected one of {sorted(AGENTS)}")
    return AGENTS[name](**kwargs)
