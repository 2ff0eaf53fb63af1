"""The episode length the thesis reward pays for, at a given step cost ρ.

The thesis reward (eq. 17–19) is the change of a score S_t, so an episode's return after k steps
is S_k − S_0, and the step cost makes it G_k(0) − ρ·k, with G_k(0) the return at ρ = 0. Along
the trajectories of a fixed explorer, the length that maximises the mean return is what a
return-maximising learner with that explorer's moves would choose: most of the score comes in
the first steps (a new pose shows many new objects and relations), so with a large ρ stopping
early is optimal. Table 2's ρ differ by a factor of five between the thesis's agents (A2C
0.013–0.014, REINFORCE 0.037–0.071), and so do the lengths they pay for.

:func:`return_after_k` plays an agent with ρ = 0 (its own Stop, or none) and returns each
episode's G_k(0); :func:`best_lengths` gives, per ρ, the best fixed length (argmax over k of the
mean over episodes of G_k(0) − ρ·k) and the mean of each episode's own best stop. An episode
that ended at L steps keeps G_L(0) − ρ·L after L (no more reward, no more cost).

    python -m sb3_essgg.experiments.optimal_length --agents frontier random --scenes train \
        --episodes 100 [--rho 0.014 0.071] [--out FILE.csv]
"""

from __future__ import annotations

import argparse
from collections.abc import Iterable, Sequence
from numbers import Real
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pandas as pd

from sb3_essgg import ENV_ID
from sb3_essgg.agents import FrontierExplorerAgent, RandomWalkAgent
from sb3_essgg.arguments import count, index, number
from sb3_essgg.experiments.episodes import run_episodes
from sb3_essgg.io import atomic_open
from sb3_essgg.scripts import run_command

#: Agents whose trajectories are measured: the frontier explorer (its own Stop rule) and the
#: random walk that never stops.
AGENTS = ("frontier", "random")


def _agent(name: str, seed: int) -> Any:
    if name == "frontier":
        return FrontierExplorerAgent(seed=seed)
    if name == "random":
        return RandomWalkAgent(stop_prob=0.0, seed=seed)
    raise ValueError(f"agent {name!r}: expected one of {AGENTS}")


def return_after_k(records: Sequence[dict[str, Any]], max_steps: int) -> tuple[np.ndarray,
                                                                             np.ndarray]:
    """((episodes, T + 1) return G_k after k = 0 … T steps, (episodes,) lengths L) from
    :func:`~sb3_essgg.experiments.episodes.run_episodes` records played with ρ = 0; after L
    steps G stays at G_L."""
    returns = np.zeros((len(records), max_steps + 1))
    lengths = np.zeros(len(records), dtype=np.int64)
    for i, r in enumerate(records):
        g = np.concatenate([[0.0], np.cumsum(r["rewards"][:max_steps])])
        returns[i, : len(g)] = g
        returns[i, len(g):] = g[-1]
        lengths[i] = len(g) - 1
    return returns, lengths


def best_lengths(returns: np.ndarray, lengths: np.ndarray, rhos: Iterable[float]
                 ) -> pd.DataFrame:
    """Per ρ: ``best_fixed_length`` (k maximising the mean of G_k − ρ·min(k, L)),
    ``mean_return_at_best``, ``mean_best_stop`` (mean over episodes of each one's own best k)
    and ``return_at_full_length`` (the mean at k = T). A ρ that is not a finite number ≥ 0
    is a ValueError naming it."""
    k = np.arange(returns.shape[1])
    rows = []
    for rho in rhos:
        if isinstance(rho, bool) or not isinstance(rho, Real) or not np.isfinite(rho) or rho < 0:
            raise ValueError(f"rho {rho!r}: expected a finite number ≥ 0 (a step cost)")
        value = returns - rho * np.minimum(k[None, :], lengths[:, None])
        mean = value.mean(axis=0)
        rows.append({"rho": float(rho), "best_fixed_length": int(mean.argmax()),
                     "mean_return_at_best": float(mean.max()),
                     "mean_best_stop": float(value.argmax(axis=1).mean()),
                     "return_at_full_length": float(mean[-1])})
    return pd.DataFrame(rows)


def measure(agent: str, rhos: Iterable[float], scenes: str = "train", episodes: int = 100,
            max_steps: int = 40, seed: int = 0) -> pd.DataFrame:
    """:func:`best_lengths` along ``episodes`` trajectories of ``agent`` (one of
    :data:`AGENTS`) on ``scenes`` (the thesis setting: ``every_step``), one row per ρ."""
    env = gym.make(ENV_ID, scenes=scenes, max_steps=max_steps, step_penalty=0.0,
                   observe_rgb=False, scene_sampling="cycle")
    try:
        records = run_episodes(env, _agent(agent, seed), episodes, seed=seed)
    finally:
        env.close()
    table = best_lengths(*return_after_k(records, max_steps), rhos)
    table.insert(0, "agent", agent)
    return table


def main(argv: list[str] | None = None) -> pd.DataFrame:
    from sb3_essgg.zoo.thesis import STEP_PENALTY

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--agents", nargs="+", choices=AGENTS, default=list(AGENTS))
    p.add_argument("--rho", nargs="+", type=number(float, low=0),
                   help="step costs, finite and ≥ 0 (default: Table 2's four)")
    p.add_argument("--scenes", default="train")
    p.add_argument("--episodes", type=count, default=100)
    p.add_argument("--max-steps", type=count, default=40)
    p.add_argument("--seed", type=index, default=0)
    p.add_argument("--out", type=Path, help="also write the table as CSV")
    args = p.parse_args(argv)
    table2 = {rho: f"{algo}-{core}" for (algo, core), rho in STEP_PENALTY.items()}
    rhos = args.rho or sorted(table2)
    table = pd.concat([measure(a, rhos, args.scenes, args.episodes, args.max_steps, args.seed)
                       for a in args.agents], ignore_index=True)
    table.insert(2, "table_2_agent", [table2.get(r, "") for r in table["rho"]])
    print(table.to_string(index=False, float_format=lambda x: f"{x:.3f}"))
    if args.out is not None:
        with atomic_open(args.out, "w", newline="") as fh:
            table.to_csv(fh, index=False)
    return table


if __name__ == "__main__":
    run_command(main)
