"""Recurrent A2C: n-step advantage actor-critic on sequences (thesis 5.2, eq. 12).

Collection follows sb3-contrib's ``RecurrentPPO.collect_rollouts``: the policy steps every env
once per call with the memory carried across steps (reset where an episode starts), and the
buffer keeps each env's memory from the rollout's first step. Training is SB3 ``A2C.train``
over the whole rollout as one batch of ``n_envs`` sequences of ``n_steps``, replayed in time
order from that stored memory (so an episode spanning two rollouts continues from the memory
it had when acting; gradients stop at the rollout boundary, as in truncated BPTT).

Loss = −mean(A·log π) + ``vf_coef``·MSE(V, R) − ``ent_coef``·mean(H) with GAE(``gae_lambda``)
advantages (1.0: plain n-step returns); the critic bootstraps at truncation
(``TimeLimit.truncated``) and at the rollout's end, never at termination (Stop).

``n_episodes=k`` switches to the thesis code's update: collect ``k`` complete episodes (as
REINFORCE does; the thesis: ``k = 1``, one update after every episode), replay each from zero
memory, and use the Monte-Carlo returns G_t = Σ γ^i r_{t+i} with the step cap treated as the
end (nothing bootstrapped) and A = G − V (``gae_lambda`` and the time-limit bootstrap are not
used); the loss is the same.
"""

from __future__ import annotations

from typing import Any, ClassVar, TypeVar

import numpy as np
import torch
import torch.nn.functional as F
from gymnasium import spaces
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import explained_variance, obs_as_tensor
from stable_baselines3.common.vec_env import VecEnv

import sb3_essgg.recurrent_a2c.policies as policies  # noqa: E402  (module, not the package)
from sb3_essgg.common.sequence.base import SequenceOnPolicyAlgorithm, policy_aliases_of
from sb3_essgg.common.sequence.buffers import EpisodeBuffer, SequenceRolloutBuffer
from sb3_essgg.common.sequence.type_aliases import SequenceSamples
from sb3_essgg.policies import SequenceActorCriticPolicy
from sb3_essgg.policies.cores import select_state

SelfRecurrentA2C = TypeVar("SelfRecurrentA2C", bound="RecurrentA2C")


class RecurrentA2C(SequenceOnPolicyAlgorithm):
    """A2C for actor-critic sequence policies
    (:class:`~sb3_essgg.policies.SequenceActorCriticPolicy`: LSTM, Transformer or none), Dict
    observations and Discrete / MultiDiscrete actions. Defaults are the thesis values (Table 8,
    Table 2's A2C columns).

    :param policy: the policy class or its name in :mod:`sb3_essgg.recurrent_a2c.policies`:
        ``"SequencePolicy"`` (core from ``policy_kwargs["sequence_model"]``, default LSTM),
        ``"MultiInputLstmPolicy"``, ``"MultiInputTransformerPolicy"``, ``"MultiInputPolicy"``
        (feed-forward).
    :param env: the environment (a Gymnasium env, a VecEnv, or a registered id).
    :param learning_rate: Adam's learning rate, or a schedule of the remaining progress
        (thesis: 1e-4).
    :param n_steps: steps per env per update, the replayed sequence length (thesis: 40, an
        episode's length cap).
    :param gamma: discount γ (thesis: 0.99).
    :param gae_lambda: GAE λ (thesis: 1.0, plain n-step returns).
    :param ent_coef: entropy bonus β_ent (thesis: 0.03).
    :param vf_coef: value-loss weight β_val (thesis: 1).
    :param max_grad_norm: gradient-norm clip (thesis: 0.5).
    :param normalize_advantage: normalise advantages over the rollout (thesis: off, as SB3's
        A2C).
    :param n_episodes: ``None`` (default): an update every ``n_steps`` steps per env, as
        above; an integer k: an update on every k complete episodes with Monte-Carlo returns
        (the thesis code: 1; see the module docstring).
    :param stats_window_size: episodes averaged in the ``rollout/*`` logs (SB3's default 100).
    :param tensorboard_log: TensorBoard log folder, or ``None`` for none.
    :param policy_kwargs: keyword arguments of the policy (see
        :class:`~sb3_essgg.policies.SequenceActorCriticPolicy`).
    :param verbose: 0 silent, 1 training info, 2 debug.
    :param seed: seed of the random generators (Python, NumPy, PyTorch, env).
    :param device: PyTorch device; ``"auto"`` (default, as SB3) picks CUDA when available.
    :param _init_setup_model: build the network at construction (SB3's internal flag; ``False``
        when loading).
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = policy_aliases_of(policies)
    needs_critic: ClassVar[bool] = True
    rollout_buffer: SequenceRolloutBuffer

    def __init__(self, policy: str | type[SequenceActorCriticPolicy], env: GymEnv | str,
                 learning_rate: float | Schedule = 1e-4, n_steps: int = 40,
                 gamma: float = 0.99, gae_lambda: float = 1.0, ent_coef: float = 0.03,
                 vf_coef: float = 1.0, max_grad_norm: float = 0.5,
                 normalize_advantage: bool = False, n_episodes: int | None = None,
                 stats_window_size: int = 100,
                 tensorboard_log: str | None = None, policy_kwargs: dict[str, Any] | None = None,
                 verbose: int = 0, seed: int | None = None, device: torch.device | str = "auto",
                 _init_setup_model: bool = True) -> None:
        super().__init__(policy, env, learning_rate=learning_rate, n_steps=n_steps,
                         gamma=gamma, gae_lambda=gae_lambda, ent_coef=ent_coef,
                         vf_coef=vf_coef, max_grad_norm=max_grad_norm, use_sde=False,
                         sde_sample_freq=-1, stats_window_size=stats_window_size,
                         tensorboard_log=tensorboard_log, policy_kwargs=policy_kwargs,
                         verbose=verbose, seed=seed, device=device, _init_setup_model=False,
                         supported_action_spaces=(spaces.Discrete, spaces.MultiDiscrete))
        if n_episodes is not None and (isinstance(n_episodes, bool) or int(n_episodes) < 1):
            raise ValueError(f"n_episodes={n_episodes!r}: expected None (n-step rollouts) or "
                             "a number of complete episodes ≥ 1")
        self.normalize_advantage = normalize_advantage
        self.n_episodes = None if n_episodes is None else int(n_episodes)
        if _init_setup_model:
            self._setup_model()

    def _make_buffer(self) -> SequenceRolloutBuffer | EpisodeBuffer:
        if self.n_episodes is not None:
            return self._episode_buffer(self.n_episodes)
        return SequenceRolloutBuffer(
            self.n_steps, self.observation_space, self.action_space, device=self.device,
            gamma=self.gamma, gae_lambda=self.gae_lambda, n_envs=self.n_envs)

    def _collect_rollouts(self, env: VecEnv, callback: BaseCallback,
                          rollout_buffer: RolloutBuffer, n_rollout_steps: int) -> bool:
        """Fill the buffer with ``n_rollout_steps`` steps per env (dropout off), or with
        ``n_episodes`` complete episodes."""
        if self.n_episodes is not None:
            return self._collect_episodes(env, callback, rollout_buffer)
        assert isinstance(rollout_buffer, SequenceRolloutBuffer)
        assert self._last_obs is not None, "no previous observation"
        self.policy.set_training_mode(False)
        rollout_buffer.reset()
        rollout_buffer.set_initial_state(self._last_seq_state)
        callback.on_rollout_start()
        state = self._last_seq_state
        for _ in range(n_rollout_steps):
            step = self._step_envs(env, callback, state)
            if step is None:
                return False
            actions_np = step.actions
            if isinstance(self.action_space, spaces.Discrete):
                actions_np = actions_np.reshape(-1, 1)
            rewards = self._bootstrap_truncated(step.rewards, step.dones, step.infos,
                                                step.state)
            rollout_buffer.add(self._last_obs, actions_np, rewards, self._last_episode_starts,
                               step.values, step.log_probs, entropy=step.entropy)
            state = self._advance(step)
        dones = self._last_episode_starts
        with torch.inference_mode():  # as _act: the same memo tables, no mode switch
            last_values = self.policy.predict_values(
                obs_as_tensor(self._last_obs, self.device), state,
                torch.as_tensor(dones, dtype=torch.float32, device=self.device))
        rollout_buffer.compute_returns_and_advantage(last_values=last_values, dones=dones)
        callback.on_rollout_end()
        return True

    def _bootstrap_truncated(self, rewards: np.ndarray, dones: np.ndarray,
                             infos: list[dict], state: tuple) -> np.ndarray:
        """r += γ·V(terminal obs) where the episode was cut by the time limit (not Stop); the
        terminal step continues the episode's memory (``state`` is after this step)."""
        rewards = np.array(rewards, dtype=np.float32)
        for idx, done in enumerate(dones):
            info = infos[idx]
            if not (done and info.get("TimeLimit.truncated", False)
                    and info.get("terminal_observation") is not None):
                continue
            terminal_obs = self.policy.obs_to_tensor(info["terminal_observation"])[0]
            with torch.inference_mode():
                value = self.policy.predict_values(
                    terminal_obs, select_state(state, idx),
                    torch.zeros(1, device=self.device))[0]
            rewards[idx] += self.gamma * float(value)
        return rewards

    def evaluate_rollout(self, data: SequenceSamples
                         ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The training forward pass: (values (N,), log_prob (N,), entropy (N,))."""
        values, log_prob, entropy = self.policy.evaluate_actions(
            data.observations, data.actions, data.initial_state, data.episode_starts)
        return values.flatten(), log_prob, entropy

    def train(self) -> None:
        """One gradient step on the whole rollout, or on the batch of complete episodes
        (dropout on); none when the budget ran out before an episode completed."""
        if self.n_episodes is not None:
            if not self.rollout_buffer.complete:
                return
            batch = self.rollout_buffer.batch()
            self._start_update()
            values, log_prob, entropy = self._replay_episodes(batch)
            returns = batch.returns
            advantages = returns - values.detach()
            ev_values, ev_returns = values.detach().cpu().numpy(), returns.cpu().numpy()
        else:
            (data,) = self.rollout_buffer.get()  # the whole rollout, time-major
            self._start_update()
            values, log_prob, entropy = self.evaluate_rollout(data)
            returns, advantages = data.returns, data.advantages
            ev_values = self.rollout_buffer.values.flatten()
            ev_returns = self.rollout_buffer.returns.flatten()
        if self.normalize_advantage:
            advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        policy_loss = -(advantages * log_prob).mean()
        value_loss = F.mse_loss(returns, values)
        entropy_loss = -entropy.mean()
        loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss
        grad_norm = self._clip_and_step(loss)
        self._n_updates += 1
        ev = explained_variance(ev_values, ev_returns)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/explained_variance", ev)
        self.logger.record("train/entropy_loss", entropy_loss.item())
        self.logger.record("train/entropy", -entropy_loss.item())
        self.logger.record("train/policy_loss", policy_loss.item())
        self.logger.record("train/value_loss", value_loss.item())
        self.logger.record("train/loss", loss.item())
        self.logger.record("train/grad_norm", grad_norm)

    def learn(self: SelfRecurrentA2C, total_timesteps: int, callback: MaybeCallback = None,
              log_interval: int | None = 0, tb_log_name: str = "RecurrentA2C",
              reset_num_timesteps: bool = True, progress_bar: bool = False
              ) -> SelfRecurrentA2C:
        return super().learn(total_timesteps=total_timesteps, callback=callback,
                             log_interval=log_interval, tb_log_name=tb_log_name,
                             reset_num_timesteps=reset_num_timesteps,
                             progress_bar=progress_bar)
