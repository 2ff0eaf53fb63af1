"""Rollout storage for sequence policies (SB3 buffers that keep time order).

* :class:`SequenceRolloutBuffer` (recurrent A2C): SB3's ``DictRolloutBuffer`` (n_steps × n_envs,
  observations in their own dtypes) plus the memory state of every env at the rollout's first
  step and the rollout-time entropies; :meth:`~SequenceRolloutBuffer.get` hands the rollout back
  time-major, so training replays each env's steps in order from that state.
* :class:`EpisodeBuffer` (REINFORCE): complete episodes only. Steps are appended per env; an
  episode joins the batch when it ends; :meth:`~EpisodeBuffer.batch` lays N episodes out as a
  padded (T_max, N) sequence batch that always starts from zero memory.
"""

from __future__ import annotations

from collections.abc import Generator

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.buffers import BaseBuffer, DictRolloutBuffer
from stable_baselines3.common.vec_env import VecNormalize

from sb3_essgg.common.sequence.type_aliases import EpisodeBatch, SeqState, SequenceSamples
from sb3_essgg.policies.cores import clone_state, select_state


class SequenceRolloutBuffer(DictRolloutBuffer):
    """``DictRolloutBuffer`` that keeps time order and the initial memory of each env.

    Fill it like SB3's: :meth:`reset`, then :meth:`set_initial_state` with the memory before the
    first step, then ``n_steps`` calls of :meth:`add` (with the step's ``entropy``) and
    ``compute_returns_and_advantage``.

    :param buffer_size: steps per env in a rollout (RecurrentA2C's ``n_steps``; thesis: 40).
    :param observation_space: the env's ``Dict`` observation space.
    :param action_space: the env's action space.
    :param device: device of the tensors handed to training (``"auto"``: CUDA when available).
    :param gae_lambda: GAE λ of the advantages (thesis: 1.0, plain n-step returns).
    :param gamma: discount γ (thesis: 0.99).
    :param n_envs: number of parallel envs.
    """

    def __init__(self, buffer_size: int, observation_space: spaces.Dict,
                 action_space: spaces.Space, device: torch.device | str = "auto",
                 gae_lambda: float = 1.0, gamma: float = 0.99, n_envs: int = 1) -> None:
        super().__init__(buffer_size, observation_space, action_space, device, gae_lambda,
                         gamma, n_envs)

    def reset(self) -> None:
        super().reset()
        self.entropies = np.zeros((self.buffer_size, self.n_envs), dtype=np.float32)
        self._initial_state: SeqState | None = None

    def set_initial_state(self, state: SeqState) -> None:
        """Record (a detached copy of) every env's memory before the rollout's first step;
        each tensor has the batch in dim 1, of size ``n_envs`` (``()`` for no memory)."""
        for i, s in enumerate(state):
            if s.dim() < 2 or s.shape[1] != self.n_envs:
                raise ValueError(f"initial state tensor {i} has shape {tuple(s.shape)}: "
                                 f"expected the batch of {self.n_envs} envs in dim 1")
        self._initial_state = clone_state(state)

    @property
    def initial_state(self) -> SeqState:
        """The memory before step 0 (set by :meth:`set_initial_state` after each reset)."""
        if self._initial_state is None:
            raise RuntimeError("no initial state: call set_initial_state() after reset()")
        return self._initial_state

    def add(self, *args, entropy: torch.Tensor, **kwargs) -> None:  # type: ignore[override]
        """SB3's ``add`` (obs, action, reward, episode_start, value, log_prob) plus the step's
        policy ``entropy`` (n_envs,)."""
        self.entropies[self.pos] = entropy.detach().cpu().numpy().reshape(self.n_envs)
        super().add(*args, **kwargs)

    def sequences(self, envs: slice = slice(None)) -> SequenceSamples:
        """The rollout of the envs ``envs`` (default all) as tensors, time-major, no shuffling."""
        if not self.full:
            raise RuntimeError(f"rollout buffer holds {self.pos} of {self.buffer_size} steps: "
                               "fill it before reading sequences")
        state = self.initial_state

        def steps(a: np.ndarray) -> np.ndarray:  # (T, B, ...) → (T·B', ...) time-major
            a = a[:, envs]
            return a.reshape(a.shape[0] * a.shape[1], *a.shape[2:])

        actions = steps(self.actions)
        return SequenceSamples(
            observations={k: torch.as_tensor(steps(v), device=self.device)
                          for k, v in self.observations.items()},
            actions=torch.as_tensor(actions.reshape(len(actions), -1),
                                    device=self.device).long(),
            episode_starts=self.to_torch(self.episode_starts[:, envs]),
            old_values=self.to_torch(steps(self.values)),
            old_log_prob=self.to_torch(steps(self.log_probs)),
            old_entropy=self.to_torch(steps(self.entropies)),
            advantages=self.to_torch(steps(self.advantages)),
            returns=self.to_torch(steps(self.returns)),
            initial_state=select_state(state, envs) if state else ())

    def get(self, batch_size: int | None = None  # type: ignore[override]
            ) -> Generator[SequenceSamples, None, None]:
        """Time-ordered sequences, never shuffled (unlike SB3's ``get``).

        :param batch_size: steps per yielded batch: ``None`` (default) yields the whole rollout
            once; otherwise a multiple of ``buffer_size`` that divides ``buffer_size · n_envs``,
            and each batch holds the whole rollout of ``batch_size / buffer_size`` consecutive
            envs.
        """
        if batch_size is None:
            yield self.sequences()
            return
        total = self.buffer_size * self.n_envs
        if batch_size <= 0 or batch_size % self.buffer_size or total % batch_size:
            raise ValueError(f"batch_size={batch_size!r}: expected a multiple of buffer_size="
                             f"{self.buffer_size} dividing {total} (whole sequences of whole "
                             "envs), or None")
        per = batch_size // self.buffer_size
        for first in range(0, self.n_envs, per):
            yield self.sequences(slice(first, first + per))

    def _get_samples(self, batch_inds: np.ndarray, env: VecNormalize | None = None):
        raise NotImplementedError("SequenceRolloutBuffer keeps time order and is not sampled "
                                  "by index: use get() or sequences()")


def discounted_returns(rewards: np.ndarray, gamma: float) -> np.ndarray:
    """G_t = Σ_k γ^k r_{t+k} within one episode: (T,) → (T,) float32."""
    out = np.zeros(len(rewards), dtype=np.float64)
    acc = 0.0
    for t in range(len(rewards) - 1, -1, -1):
        acc = float(rewards[t]) + gamma * acc
        out[t] = acc
    return out.astype(np.float32)


class EpisodeBuffer(BaseBuffer):
    """Per-env open episodes plus the list of completed ones (the next update's batch).

    An episode whose first step was not recorded (e.g. the buffer was created mid-episode) is
    never completed, so a batch only ever holds whole episodes. ``pos`` / :meth:`size` count
    complete episodes; ``full`` is set once there are ``buffer_size`` (more may complete on the
    same step: all are kept).

    With ``on_policy=True`` (default) :meth:`reset` also forgets the episodes still running, so
    a batch holds only episodes that started after the last update: every step of it was acted
    by the parameters that are about to be updated. Their remaining steps are skipped (counted
    in ``skipped_steps``); with one env nothing is skipped, since a batch then closes exactly
    when its episode ends. ``on_policy=False`` carries running episodes into the next batch
    (their first steps one update old).

    :param buffer_size: complete episodes per batch (REINFORCE's ``n_episodes``, N in eq. 8).
    :param observation_space: the env's ``Dict`` observation space.
    :param action_space: the env's action space.
    :param device: device of the tensors handed to training (``"auto"``: CUDA when available).
    :param gamma: discount γ of the Monte-Carlo returns (thesis: 0.99).
    :param n_envs: number of parallel envs.
    :param on_policy: drop episodes begun before the last :meth:`reset` (see above).
    """

    def __init__(self, buffer_size: int, observation_space: spaces.Dict,
                 action_space: spaces.Space, device: torch.device | str = "auto",
                 gamma: float = 0.99, n_envs: int = 1, on_policy: bool = True) -> None:
        if buffer_size < 1:
            raise ValueError(f"buffer_size={buffer_size!r}: expected ≥ 1 episode")
        super().__init__(buffer_size, observation_space, action_space, device, n_envs)
        self.gamma = float(gamma)
        self._open: list[dict[str, list] | None] = [None] * n_envs
        self.complete: list[dict[str, np.ndarray]] = []
        self.on_policy = bool(on_policy)
        self.skipped_steps = 0

    def reset(self) -> None:
        """Forget completed episodes, and with ``on_policy`` the running ones too (their
        early steps were acted by parameters the next update no longer has)."""
        super().reset()
        self.complete = []
        self.skipped_steps = 0
        if self.on_policy:
            self._open = [None] * self.n_envs

    def size(self) -> int:
        """Number of complete episodes."""
        return len(self.complete)

    def add(self, obs: dict[str, np.ndarray], actions: np.ndarray,  # type: ignore[override]
            rewards: np.ndarray, episode_starts: np.ndarray, dones: np.ndarray,
            log_probs: torch.Tensor, entropies: torch.Tensor) -> None:
        """One VecEnv step: arrays with a leading n_envs dimension."""
        lp = log_probs.detach().cpu().numpy().reshape(self.n_envs)
        ent = entropies.detach().cpu().numpy().reshape(self.n_envs)
        for i in range(self.n_envs):
            if episode_starts[i]:
                self._open[i] = {"obs": [], "actions": [], "rewards": [], "log_prob": [],
                                 "entropy": []}
            ep = self._open[i]
            if ep is None:  # its start was not recorded, or it began before the last reset
                self.skipped_steps += 1
                continue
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
        self.pos = len(self.complete)
        self.full = self.pos >= self.buffer_size

    def batch(self) -> EpisodeBatch:
        """All completed episodes, in completion order, as one padded sequence batch."""
        return self._get_samples(np.arange(self.size()))

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> EpisodeBatch:
        """``batch_size`` complete episodes drawn uniformly with replacement (as SB3's)."""
        if not self.complete:
            raise RuntimeError("no complete episode collected")
        return self._get_samples(np.random.randint(0, self.size(), size=batch_size), env)

    def _get_samples(self, batch_inds: np.ndarray,
                     env: VecNormalize | None = None) -> EpisodeBatch:
        """The episodes ``batch_inds`` as an :class:`EpisodeBatch`. ``env`` is unused, as in
        SB3's rollout buffers: observations are stored as the VecEnv returned them."""
        if len(batch_inds) == 0:
            raise RuntimeError("no complete episode collected")
        eps = [self.complete[i] for i in batch_inds]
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
