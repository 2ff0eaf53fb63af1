"""DAgger with the oracle expert, then PPO: imitation on the states the learner itself reaches.

The oracle expert (:class:`~sb3_essgg.expert.expert.ExpertAgent`) re-plans from the env's true
state, so it can label any state, not only those on its own paths — the precondition of DAgger
(Ross et al., 2011). :class:`DAggerPPO` is SB3's PPO with two additions:

1. **Before the first PPO update** (a fresh model's ``learn``): ``dagger_iterations`` rounds.
   Round ``i`` plays ``dagger_states / dagger_iterations`` env steps in the model's own envs;
   each env's step is the expert's action with probability β_i = ``dagger_beta`` ** i (β_0 = 1:
   the expert drives, plain behaviour cloning) and the policy's sampled action otherwise.
   Every visited state is labelled with the expert's action and added to the aggregated
   dataset; then the policy is trained by behaviour cloning (``bc_epochs`` passes of
   −log π(a_expert | s), minibatches of ``bc_batch_size``) on everything gathered so far.
   These env steps count: the model's ``num_timesteps`` starts PPO at the number of states
   labelled, so ``learn(total)`` plays ``total`` env steps in all.
2. **During PPO**: after each PPO update, ``imitation_batches`` extra minibatches of the same
   cloning loss on the aggregated dataset, weighted by ``imitation_coef`` decaying linearly to
   0 over ``imitation_steps`` env steps after the DAgger phase (0 turns it off).

Validation: every tenth episode of each round is held out; ``dagger_metrics`` (saved with the
model) holds per round the states, β, the training loss and the held-out top-1 accuracy of the
policy's most likely ``(move, rotate)`` on the states the round's mixture reached, and the
same metrics go to the logger (``dagger/*``) at the first PPO update. The dataset itself is not
saved: a model loaded from a checkpoint continues PPO without the imitation term.

The expert reads each env's true state, so the model's env must be a ``DummyVecEnv`` (the zoo's
default) of ``ESSGG-v0`` envs; anything else is refused with a message saying so.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecEnvWrapper

from sb3_essgg.expert.expert import ExpertAgent

#: Held-out share of each round's episodes (every tenth).
VALIDATION_EVERY = 10


def dummy_envs(venv: VecEnv) -> list[Any]:
    """The single envs of a (wrapped) ``DummyVecEnv``; a ``ValueError`` for any other."""
    inner = venv
    while isinstance(inner, VecEnvWrapper):
        inner = inner.venv
    if not isinstance(inner, DummyVecEnv):
        raise ValueError(f"DAggerPPO needs a DummyVecEnv (the expert reads each env's true "
                         f"state); got {type(inner).__name__}: train without --vec-env subproc")
    return list(inner.envs)


class ImitationDataset:
    """The aggregated DAgger states and the expert's labels, stored as float16 in chunks.

    Each :meth:`add` appends one env step of every env: observations ``{key: (n_envs, …)}``,
    labels ``(n_envs, 2)`` int64 ``(move, rotate)`` and each state's episode number (for the
    held-out split).
    """

    def __init__(self) -> None:
        self._obs: dict[str, list[np.ndarray]] = {}
        self._labels: list[np.ndarray] = []
        self._episodes: list[np.ndarray] = []
        self._arrays: tuple[dict[str, np.ndarray], np.ndarray, np.ndarray] | None = None

    def __len__(self) -> int:
        return sum(len(lab) for lab in self._labels)

    def add(self, obs: dict[str, np.ndarray], labels: np.ndarray, episodes: np.ndarray) -> None:
        # copies: the caller goes on mutating its arrays (the running episode numbers)
        for key, value in obs.items():
            self._obs.setdefault(key, []).append(np.array(value, dtype=np.float16))
        self._labels.append(np.array(labels, dtype=np.int64).reshape(-1, 2))
        self._episodes.append(np.array(episodes, dtype=np.int64).reshape(-1))
        self._arrays = None

    def arrays(self) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
        """(observations {key: (N, …) float16}, labels (N, 2), episode numbers (N,))."""
        if self._arrays is None:
            self._arrays = ({k: np.concatenate(v) for k, v in self._obs.items()},
                            np.concatenate(self._labels), np.concatenate(self._episodes))
            self._obs = {k: [a] for k, a in self._arrays[0].items()}
            self._labels, self._episodes = [self._arrays[1]], [self._arrays[2]]
        return self._arrays


class DAggerPPO(PPO):
    """PPO preceded by DAgger with the oracle expert, with a decaying imitation term (module
    docstring). PPO's arguments are unchanged; the additions:

    Args:
        dagger_states: env steps labelled by the expert before PPO (all rounds together).
        dagger_iterations: DAgger rounds (β_i = ``dagger_beta`` ** i; round 0 is plain cloning).
        dagger_beta: the decay of the expert's share of the actions per round.
        bc_epochs / bc_batch_size / bc_learning_rate: behaviour cloning after each round (Adam).
        imitation_coef / imitation_steps / imitation_batches: the cloning term during PPO.
        expert_seed: seeds the experts (env ``i`` gets ``expert_seed + i``) and the mixture.
    """

    def __init__(self, policy: Any, env: Any, *, dagger_states: int = 40_000,
                 dagger_iterations: int = 4, dagger_beta: float = 0.5, bc_epochs: int = 4,
                 bc_batch_size: int = 256, bc_learning_rate: float = 3e-4,
                 imitation_coef: float = 1.0, imitation_steps: int = 100_000,
                 imitation_batches: int = 8, expert_seed: int = 0, **kwargs: Any) -> None:
        if int(dagger_states) < 0 or int(dagger_iterations) < 1:
            raise ValueError(f"dagger_states={dagger_states}, dagger_iterations="
                             f"{dagger_iterations}: expected ≥ 0 states and ≥ 1 round")
        if not 0.0 <= float(dagger_beta) <= 1.0 or float(imitation_coef) < 0.0:
            raise ValueError(f"dagger_beta={dagger_beta} must lie in [0, 1] and imitation_coef="
                             f"{imitation_coef} be ≥ 0")
        self.dagger_states = int(dagger_states)
        self.dagger_iterations = int(dagger_iterations)
        self.dagger_beta = float(dagger_beta)
        self.bc_epochs, self.bc_batch_size = int(bc_epochs), int(bc_batch_size)
        self.bc_learning_rate = float(bc_learning_rate)
        self.imitation_coef, self.imitation_steps = float(imitation_coef), int(imitation_steps)
        self.imitation_batches, self.expert_seed = int(imitation_batches), int(expert_seed)
        self.dagger_steps = 0  # env steps played by the DAgger phase (0: not run)
        self.dagger_metrics: list[dict[str, float]] = []
        self._dataset: ImitationDataset | None = None
        self._metrics_logged = False
        super().__init__(policy, env, **kwargs)

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_dataset"]

    # -- DAgger phase -------------------------------------------------------------------------
    def learn(self, total_timesteps: int, callback: Any = None, log_interval: int = 1,
              tb_log_name: str = "DAggerPPO", reset_num_timesteps: bool = True,
              progress_bar: bool = False) -> DAggerPPO:
        if self.num_timesteps == 0 and self.dagger_steps == 0 and self.dagger_states > 0:
            self.run_dagger()
            self.num_timesteps = self.dagger_steps
            total_timesteps, reset_num_timesteps = max(0, total_timesteps - self.dagger_steps), \
                False
        return super().learn(total_timesteps, callback, log_interval, tb_log_name,
                             reset_num_timesteps, progress_bar)

    def run_dagger(self) -> list[dict[str, float]]:
        """The DAgger rounds (module docstring); returns and keeps ``dagger_metrics``."""
        envs = dummy_envs(self.env)
        experts = [ExpertAgent(e, seed=self.expert_seed + i) for i, e in enumerate(envs)]
        rng = np.random.default_rng(self.expert_seed)
        self._dataset = ImitationDataset()
        optimizer = torch.optim.Adam(self.policy.parameters(), lr=self.bc_learning_rate)
        n_envs = self.env.num_envs
        per_round = max(n_envs, self.dagger_states // self.dagger_iterations)
        next_episode = 0
        for i in range(self.dagger_iterations):
            beta = self.dagger_beta ** i
            obs, first = self.env.reset(), len(self._dataset)
            episode = next_episode + np.arange(n_envs)  # a running episode number per env
            next_episode += n_envs
            round_episodes = []
            for _ in range(per_round // n_envs):
                labels = np.stack([ex.predict(None)[0] for ex in experts])
                self._dataset.add(obs, labels, episode)
                round_episodes.append(episode.copy())
                learner, _ = self.policy.predict(obs, deterministic=False)
                take = rng.random(n_envs) < beta
                obs, _, dones, _ = self.env.step(np.where(take[:, None], labels, learner))
                for j in np.flatnonzero(dones):
                    episode[j], next_episode = next_episode, next_episode + 1
            self.dagger_steps += per_round // n_envs * n_envs
            round_eps = np.concatenate(round_episodes)
            loss = self._clone(optimizer, self.bc_epochs)
            held = first + np.flatnonzero(round_eps % VALIDATION_EVERY == VALIDATION_EVERY - 1)
            metrics = {"round": i, "beta": beta, "states": len(self._dataset),
                       "bc_loss": loss, "val_top1": self.top1(held), "val_states": len(held)}
            self.dagger_metrics.append(metrics)
            if self.verbose:
                print("DAgger " + ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else
                                            f"{k} {v}" for k, v in metrics.items()))
        self._last_obs = None  # PPO's learn resets: it starts from fresh episodes
        return self.dagger_metrics

    def _batch(self, idx: np.ndarray) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
        obs, labels, _ = self._dataset.arrays()
        return ({k: torch.as_tensor(v[idx], dtype=torch.float32, device=self.device)
                 for k, v in obs.items()},
                torch.as_tensor(labels[idx], device=self.device))

    def _train_indices(self) -> np.ndarray:
        _, _, episodes = self._dataset.arrays()
        return np.flatnonzero(episodes % VALIDATION_EVERY != VALIDATION_EVERY - 1)

    def _cloning_loss(self, idx: np.ndarray) -> torch.Tensor:
        obs, actions = self._batch(idx)
        _, log_prob, _ = self.policy.evaluate_actions(obs, actions)
        return -log_prob.mean()

    def _cloning_step(self, optimizer: torch.optim.Optimizer, idx: np.ndarray,
                      weight: float = 1.0) -> float:
        """One gradient step on ``weight`` × the cloning loss of the states ``idx`` (gradients
        clipped to ``max_grad_norm``, as PPO's); returns the unweighted loss."""
        loss = self._cloning_loss(idx)
        optimizer.zero_grad()
        (weight * loss).backward()
        torch.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
        optimizer.step()
        return loss.item()

    def _clone(self, optimizer: torch.optim.Optimizer, epochs: int) -> float:
        """Behaviour cloning on the non-held-out states; the last epoch's mean loss."""
        self.policy.set_training_mode(True)
        train = self._train_indices()
        losses = []
        for _ in range(epochs):
            losses, order = [], np.random.permutation(train)  # numpy seeded by set_random_seed
            for start in range(0, len(order), self.bc_batch_size):
                losses.append(self._cloning_step(optimizer,
                                                 order[start:start + self.bc_batch_size]))
        return float(np.mean(losses)) if losses else float("nan")

    @torch.no_grad()
    def top1(self, idx: np.ndarray) -> float:
        """Share of the states ``idx`` where the policy's most likely ``(move, rotate)`` is the
        expert's label (NaN for none)."""
        if len(idx) == 0:
            return float("nan")
        self.policy.set_training_mode(False)
        hits = 0
        for start in range(0, len(idx), 1024):
            obs, labels = self._batch(idx[start:start + 1024])
            mode = self.policy.get_distribution(obs).mode()
            hits += int((mode == labels).all(dim=1).sum())
        return hits / len(idx)

    # -- PPO with the imitation term ----------------------------------------------------------
    def imitation_weight(self) -> float:
        """The cloning term's weight now: ``imitation_coef`` decaying linearly to 0 over
        ``imitation_steps`` env steps after the DAgger phase."""
        if self._dataset is None or len(self._dataset) == 0 or self.imitation_steps <= 0:
            return 0.0
        done = (self.num_timesteps - self.dagger_steps) / self.imitation_steps
        return self.imitation_coef * max(0.0, 1.0 - done)

    def train(self) -> None:
        super().train()
        if not self._metrics_logged and self.dagger_metrics:
            for key, value in self.dagger_metrics[-1].items():
                self.logger.record(f"dagger/{key}", value)
            self._metrics_logged = True
        weight = self.imitation_weight()
        self.logger.record("dagger/imitation_weight", weight)
        if weight <= 0.0:
            return
        train, losses = self._train_indices(), []
        for _ in range(self.imitation_batches):
            losses.append(self._cloning_step(self.policy.optimizer,
                                             np.random.choice(train, self.batch_size), weight))
        self.logger.record("dagger/imitation_loss", float(np.mean(losses)))
