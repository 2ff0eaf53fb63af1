"""Rollout storage for sequence policies.

* :class:`SequenceRolloutBuffer` (recurrent A2C): SB3's ``DictRolloutBuffer`` (n_steps × n_envs,
  observations in their own dtypes) plus the memory state of every env at the rollout's first
  step and the rollout-time entropies; :meth:`~SequenceRolloutBuffer.sequences` hands the whole
  rollout back time-major, so training replays each env's steps in order from that state.
* :class:`EpisodeBuffer` (REINFORCE): complete episodes only. Steps are appended per env; an
  episode joins the batch when it ends; :meth:`~EpisodeBuffer.batch` lays N episodes out as a
  padded (T_max, N) sequence batch that always starts from zero memory.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.buffers import DictRolloutBuffer

from sb3_essgg.policies.cores import SeqState


class SequenceSamples(NamedTuple):
    """A rollout of T steps × B envs; per-step arrays flattened time-major (N = T·B)."""

    observations: dict[str, torch.Tensor]  # (N, *shape)
    actions: torch.Tensor  # (N, action_dim) long
    episode_starts: torch.Tensor  # (T, B)
    old_values: torch.Tensor  # (N,)
    old_log_prob: torch.Tensor  # (N,)
    old_entropy: torch.Tensor  # (N,)
    advantages: torch.Tensor  # (N,)
    returns: torch.Tensor  # (N,)
    initial_state: SeqState  # memory before step 0, batch dim 1 = B


class SequenceRolloutBuffer(DictRolloutBuffer):
    """``DictRolloutBuffer`` that keeps time order and the initial memory of each env."""

    def __init__(self, buffer_size: int, observation_space: spaces.Dict,
                 action_space: spaces.Space, device: torch.device | str = "auto",
                 gae_lambda: float = 1.0, gamma: float = 0.99, n_envs: int = 1) -> None:
        self.initial_state: SeqState = ()
        super().__init__(buffer_size, observation_space, action_space, device, gae_lambda,
                         gamma, n_envs)

    def reset(self) -> None:
        super().reset()
        self.entropies = np.zeros((self.buffer_size, self.n_envs), dtype=np.float32)

    def add(self, *args, entropy: torch.Tensor, **kwargs) -> None:  # type: ignore[override]
        self.entropies[self.pos] = entropy.detach().cpu().numpy().reshape(self.n_envs)
        super().add(*args, **kwargs)

    def sequences(self) -> SequenceSamples:
        """The whole rollout as tensors (no shuffling, no copying into env-major order)."""
        assert self.full, "rollout buffer must be full"
        n = self.buffer_size * self.n_envs

        def flat(a: np.ndarray) -> torch.Tensor:
            return self.to_torch(a.reshape(n, *a.shape[2:]))

        return SequenceSamples(
            observations={k: torch.as_tensor(v.reshape(n, *v.shape[2:]), device=self.device)
                          for k, v in self.observations.items()},
            actions=torch.as_tensor(self.actions.reshape(n, -1), device=self.device).long(),
            episode_starts=self.to_torch(self.episode_starts),
            old_values=flat(self.values), old_log_prob=flat(self.log_probs),
            old_entropy=flat(self.entropies), advantages=flat(self.advantages),
            returns=flat(self.returns), initial_state=self.initial_state)


class EpisodeBatch(NamedTuple):
    """N complete episodes, padded to (T, N); per-step arrays hold the M = Σ T_i valid steps in
    row-major order of the (T, N) layout (step 0 of every episode, then step 1, …)."""

    observations: dict[str, torch.Tensor]  # (M, *shape)
    actions: torch.Tensor  # (M, action_dim) long
    mask: torch.Tensor  # (T, N) bool
    episode_starts: torch.Tensor  # (T, N), 1 at step 0
    returns: torch.Tensor  # (M,) discounted Monte-Carlo returns G_t
    old_log_prob: torch.Tensor  # (M,) rollout-time values, for checks
    old_entropy: torch.Tensor  # (M,)
    lengths: np.ndarray  # (N,)
    episode_returns: np.ndarray  # (N,) undiscounted sums of rewards


def discounted_returns(rewards: np.ndarray, gamma: float) -> np.ndarray:
    """G_t = Σ_k γ^k r_{t+k} within one episode: (T,) → (T,) float32."""
    out = np.zeros(len(rewards), dtype=np.float64)
    acc = 0.0
    for t in range(len(rewards) - 1, -1, -1):
        acc = float(rewards[t]) + gamma * acc
        out[t] = acc
    return out.astype(np.float32)


class EpisodeBuffer:
    """Per-env open episodes plus the list of completed ones (the next update's batch).

    An episode whose first step was not recorded (e.g. the buffer was created mid-episode) is
    never completed, so a batch only ever holds whole episodes.
    """

    def __init__(self, observation_space: spaces.Dict, action_space: spaces.Space,
                 device: torch.device | str, gamma: float, n_envs: int) -> None:
        self.observation_space, self.action_space = observation_space, action_space
        self.device, self.gamma, self.n_envs = torch.device(device), float(gamma), n_envs
        self._open: list[dict[str, list] | None] = [None] * n_envs
        self.complete: list[dict[str, np.ndarray]] = []

    def reset(self) -> None:
        """Forget completed episodes (open ones continue into the next batch)."""
        self.complete = []

    def add(self, obs: dict[str, np.ndarray], actions: np.ndarray, rewards: np.ndarray,
            episode_starts: np.ndarray, dones: np.ndarray, log_probs: torch.Tensor,
            entropies: torch.Tensor) -> None:
        """One VecEnv step: arrays with a leading n_envs dimension."""
        lp = log_probs.detach().cpu().numpy().reshape(self.n_envs)
        ent = entropies.detach().cpu().numpy().reshape(self.n_envs)
        for i in range(self.n_envs):
            if episode_starts[i]:
                self._open[i] = {"obs": [], "actions": [], "rewards": [], "log_prob": [],
                                 "entropy": []}
            ep = self._open[i]
            if ep is None:
                continue  # the start of this episode was not recorded
            ep["obs"].append({k: np.array(v[i]) for k, v in obs.items()})
            ep["actions"].append(np.array(actions[i]).reshape(-1))
            ep["rewards"].append(float(rewards[i]))
            ep["log_prob"].append(lp[i])
            ep["entropy"].append(ent[i])
            if dones[i]:
                self.complete.append({
                    "obs": {k: np.stack([o[k] for o in ep["obs"]]) for k in ep["obs"][0]},
                    "actions": np.stack(ep["actions"]),
                    "rewards": np.asarray(ep["rewards"], dtype=np.float32),
                    "log_prob": np.asarray(ep["log_prob"], dtype=np.float32),
                    "entropy": np.asarray(ep["entropy"], dtype=np.float32)})
                self._open[i] = None

    def batch(self) -> EpisodeBatch:
        """The completed episodes as one padded sequence batch."""
        eps = self.complete
        if not eps:
            raise RuntimeError("no complete episode collected")
        lengths = np.array([len(e["rewards"]) for e in eps])
        mask = np.arange(lengths.max())[:, None] < lengths[None, :]  # (T, N)
        t_idx, e_idx = np.nonzero(mask)  # row-major: step-major order
        offsets = np.concatenate([[0], np.cumsum(lengths)[:-1]])
        flat = offsets[e_idx] + t_idx  # index into the episode-major concatenation

        def gather(key: str) -> np.ndarray:
            return np.concatenate([e[key] for e in eps])[flat]

        obs = {k: torch.as_tensor(np.concatenate([e["obs"][k] for e in eps])[flat],
                                  device=self.device) for k in eps[0]["obs"]}
        returns = np.concatenate([discounted_returns(e["rewards"], self.gamma) for e in eps])
        starts = np.zeros(mask.shape, dtype=np.float32)
        starts[0] = 1.0

        def tensor(a: np.ndarray) -> torch.Tensor:
            return torch.as_tensor(a, device=self.device)

        return EpisodeBatch(
            observations=obs, actions=tensor(gather("actions")).long(),
            mask=tensor(mask), episode_starts=tensor(starts), returns=tensor(returns[flat]),
            old_log_prob=tensor(gather("log_prob")), old_entropy=tensor(gather("entropy")),
            lengths=lengths, episode_returns=np.array([e["rewards"].sum() for e in eps]))
