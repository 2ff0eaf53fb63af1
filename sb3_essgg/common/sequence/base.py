"""Pieces shared by :class:`~sb3_essgg.recurrent_a2c.RecurrentA2C` and
:class:`~sb3_essgg.reinforce.REINFORCE`: policy checks, memory-state bookkeeping, the acting
memo's scope around each rollout collection, episode-metric logging, gradient clipping and save
exclusions."""

from __future__ import annotations

from collections import deque
from types import ModuleType
from typing import Any, ClassVar, NamedTuple

import numpy as np
import torch
from stable_baselines3.common.buffers import BaseBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.utils import obs_as_tensor, safe_mean
from stable_baselines3.common.vec_env import VecEnv

from sb3_essgg.common.sequence.buffers import EpisodeBuffer
from sb3_essgg.common.sequence.type_aliases import EpisodeBatch, SeqState
from sb3_essgg.features.state_memo import acting_memo
from sb3_essgg.policies import SequenceActorCriticPolicy

#: The policy names every sequence algorithm offers; its ``policies.py`` defines each.
POLICY_NAMES = ("SequencePolicy", "MultiInputLstmPolicy", "MultiInputTransformerPolicy",
                "MultiInputPolicy")


def policy_aliases_of(policies: ModuleType) -> dict[str, type[BasePolicy]]:
    """``policy_aliases`` of an algorithm: the :data:`POLICY_NAMES` of its ``policies.py``."""
    return {name: getattr(policies, name) for name in POLICY_NAMES}


class EnvStep(NamedTuple):
    """One step of every env (leading dimension n_envs): what the policy did and what the envs
    returned."""

    actions: np.ndarray
    values: torch.Tensor | None
    log_probs: torch.Tensor
    entropy: torch.Tensor
    state: SeqState  # memory after this step
    new_obs: Any
    rewards: np.ndarray
    dones: np.ndarray
    infos: list[dict[str, Any]]


class SequenceOnPolicyAlgorithm(OnPolicyAlgorithm):
    """Episode-metric logging, memory-state bookkeeping and save exclusions.

    Logs ``rollout/node_recall_mean`` and ``rollout/steps_mean`` (from the env's
    ``info["episode_metrics"]``, over the last ``stats_window_size`` episodes) at every dump,
    beside SB3's ``rollout/ep_rew_mean`` / ``ep_len_mean`` (with a Monitor wrapper).

    Subclasses set ``policy_aliases`` (from their ``policies.py``) and ``needs_critic``: whether
    the policy must have a value head (:class:`~sb3_essgg.policies.SequenceActorCriticPolicy`)
    or must not (:class:`~sb3_essgg.policies.SequenceActorPolicy`), and implement
    :meth:`_collect_rollouts`, which :meth:`collect_rollouts` runs inside the extractor's
    acting-memo scope (:func:`~sb3_essgg.features.state_memo.acting_memo`).
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {}
    needs_critic: ClassVar[bool] = True
    policy: SequenceActorCriticPolicy

    def _make_buffer(self) -> Any:
        """The algorithm's rollout storage (set as ``self.rollout_buffer``)."""
        raise NotImplementedError

    def _setup_model(self) -> None:
        self._setup_lr_schedule()
        self.set_random_seed(self.seed)
        self.policy = self.policy_class(self.observation_space, self.action_space,
                                        self.lr_schedule, **self.policy_kwargs)
        self.policy = self.policy.to(self.device)
        self.rollout_buffer = self._make_buffer()
        self._init_sequence_state()

    def collect_rollouts(self, env: VecEnv, callback: BaseCallback, rollout_buffer: BaseBuffer,
                         n_rollout_steps: int) -> bool:
        """:meth:`_collect_rollouts` with the policy's acting memo on: no weight changes while
        a rollout is collected, so the graph encoders reuse what earlier steps computed; the
        memo is emptied and off again when it returns or raises."""
        with acting_memo(self.policy):
            return self._collect_rollouts(env, callback, rollout_buffer, n_rollout_steps)

    def _collect_rollouts(self, env: VecEnv, callback: BaseCallback, rollout_buffer: BaseBuffer,
                          n_rollout_steps: int) -> bool:
        """SB3's ``collect_rollouts``: fill ``rollout_buffer``; False if a callback stopped."""
        raise NotImplementedError

    def _collect_episodes(self, env: VecEnv, callback: BaseCallback,
                          rollout_buffer: EpisodeBuffer) -> bool:
        """Step every env until the :class:`EpisodeBuffer` holds the algorithm's
        ``n_episodes`` complete episodes, or the training budget is spent (the last batch then
        holds the episodes completed so far, so the progress bar does not run past the total).
        A buffer of other sizes (env replaced after loading, ``n_episodes`` changed) is made
        anew."""
        assert self._last_obs is not None, "no previous observation"
        if not isinstance(rollout_buffer, EpisodeBuffer) or (
                rollout_buffer.n_envs, rollout_buffer.buffer_size) != (env.num_envs,
                                                                       self.n_episodes):
            rollout_buffer = self.rollout_buffer = self._make_buffer()
        self.policy.set_training_mode(False)
        rollout_buffer.reset()
        callback.on_rollout_start()
        state = self._last_seq_state
        while not rollout_buffer.full and self.num_timesteps < self._total_timesteps:
            step = self._step_envs(env, callback, state)
            if step is None:
                return False
            rollout_buffer.add(self._last_obs, step.actions, step.rewards,
                               self._last_episode_starts, step.dones, step.log_probs,
                               step.entropy)
            state = self._advance(step)
        callback.on_rollout_end()
        return True

    def _step_envs(self, env: VecEnv, callback: BaseCallback, state: SeqState) -> EnvStep | None:
        """Act on the last observations, step every env, count the steps and run the callback
        (which sees this step's ``dones``, ``infos``, ``rewards``, …); None if it stopped
        training."""
        actions, values, log_probs, entropy, state = self._act(state)
        actions_np = actions.cpu().numpy()
        new_obs, rewards, dones, infos = env.step(actions_np)
        self.num_timesteps += env.num_envs
        callback.update_locals(locals())
        if not callback.on_step():
            return None
        self._update_info_buffer(infos, dones)
        return EnvStep(actions_np, values, log_probs, entropy, state, new_obs, rewards, dones,
                       infos)

    def _advance(self, step: EnvStep) -> SeqState:
        """Make ``step``'s observations, episode starts and memory the last ones; its memory."""
        self._last_obs = step.new_obs
        self._last_episode_starts = step.dones
        self._last_seq_state = step.state
        return step.state

    def _episode_buffer(self, n_episodes: int, on_policy: bool = True) -> EpisodeBuffer:
        """An :class:`EpisodeBuffer` of ``n_episodes`` complete episodes for this model's
        spaces, device, γ and envs."""
        return EpisodeBuffer(n_episodes, self.observation_space, self.action_space,
                             device=self.device, gamma=self.gamma, n_envs=self.n_envs,
                             on_policy=on_policy)

    def _replay_episodes(self, batch: EpisodeBatch
                         ) -> tuple[torch.Tensor | None, torch.Tensor, torch.Tensor]:
        """The training forward pass over a batch of whole episodes, each from zero memory:
        (values (M,) or ``None`` without a critic, log_prob (M,), entropy (M,))."""
        zero = self.policy.initial_state(batch.mask.shape[1])
        values, log_prob, entropy = self.policy.evaluate_actions(
            batch.observations, batch.actions, zero, batch.episode_starts, mask=batch.mask)
        return (None if values is None else values.flatten()), log_prob, entropy

    def _act(self, state: Any) -> tuple[torch.Tensor, ...]:
        """Policy on the last observations, no grad: ``(actions, values, log_probs, entropy,
        state)`` as :meth:`SequenceActorCriticPolicy.act` returns them.

        Inference mode, not only no grad: acting at one env is hundreds of small ops a step,
        and inference mode skips their autograd bookkeeping (≈ 5 % of the acting forward).
        Its outputs are read, never written in place, afterwards (the buffers copy them to
        numpy; the memory is read by the next step and by the replay)."""
        with torch.inference_mode():
            obs_tensor = obs_as_tensor(self._last_obs, self.device)
            starts = torch.as_tensor(self._last_episode_starts, dtype=torch.float32,
                                     device=self.device)
            return self.policy.act(obs_tensor, state, starts)

    def _check_policy(self) -> None:
        name, got = type(self).__name__, type(self.policy).__name__
        if not isinstance(self.policy, SequenceActorCriticPolicy):
            raise ValueError(f"{name} needs a sequence policy (sb3_essgg.policies), got {got}")
        if self.policy.has_critic != self.needs_critic:
            want = ("an actor-critic policy (SequenceActorCriticPolicy or a variant)"
                    if self.needs_critic else
                    "an actor-only policy (SequenceActorPolicy or a variant; a checkpoint "
                    "saved with a value head, from before the actor-only policy, must be "
                    "retrained)")
            raise ValueError(f"{name} needs {want}, got {got}; its policy names: "
                             f"{sorted(self.policy_aliases)}")

    def _init_sequence_state(self) -> None:
        self._check_policy()
        self._last_seq_state: SeqState = self.policy.initial_state(self.n_envs)
        self._recall_buffer: deque[float] = deque(maxlen=self._stats_window_size)
        self._steps_buffer: deque[float] = deque(maxlen=self._stats_window_size)

    def _setup_learn(self, *args: Any, **kwargs: Any) -> Any:
        out = super()._setup_learn(*args, **kwargs)
        if not hasattr(self, "_last_seq_state") or len(self._last_seq_state) and (
                self._last_seq_state[0].shape[1] != self.n_envs):
            self._init_sequence_state()
        if np.all(self._last_episode_starts):  # env was (re)set: start from zero memory
            self._last_seq_state = self.policy.initial_state(self.n_envs)
        return out

    def _update_info_buffer(self, infos: list[dict[str, Any]],
                            dones: np.ndarray | None = None) -> None:
        super()._update_info_buffer(infos, dones)
        for info in infos:
            metrics = info.get("episode_metrics")
            if metrics is not None:
                self._recall_buffer.append(float(metrics["node_recall"]))
                self._steps_buffer.append(float(metrics["steps"]))

    #: ``learn(log_interval=0)``: dump the logs about every this many env steps.
    LOG_EVERY_STEPS = 1000

    def learn(self, total_timesteps: int, callback: Any = None, log_interval: int | None = 0,
              tb_log_name: str = "run", reset_num_timesteps: bool = True,
              progress_bar: bool = False) -> Any:
        """SB3's ``learn``; ``log_interval=0`` dumps about every :attr:`LOG_EVERY_STEPS` env
        steps (not every 100 rollouts, which a short run never reaches), and whatever was
        recorded since the last dump is dumped at the end, so every run writes its scalars."""
        if log_interval == 0:
            per_iteration = self.n_steps * self.n_envs
            log_interval = max(1, round(self.LOG_EVERY_STEPS / per_iteration))
        self._dumped_at = -1
        super().learn(total_timesteps=total_timesteps, callback=callback,
                      log_interval=log_interval, tb_log_name=tb_log_name,
                      reset_num_timesteps=reset_num_timesteps, progress_bar=progress_bar)
        if log_interval is not None and self._dumped_at != self.num_timesteps \
                and self._n_updates > 0:
            self.dump_logs(self._n_updates)
        return self

    def dump_logs(self, iteration: int = 0) -> None:
        self._dumped_at = self.num_timesteps
        if self._recall_buffer:
            self.logger.record("rollout/node_recall_mean", safe_mean(self._recall_buffer))
            self.logger.record("rollout/steps_mean", safe_mean(self._steps_buffer))
        super().dump_logs(iteration)

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "_last_seq_state", "_recall_buffer",
                "_steps_buffer"]

    def _start_update(self) -> None:
        """Training mode (dropout on) and this update's learning rate, before the replay."""
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)

    def _clip_and_step(self, loss: torch.Tensor) -> float:
        """Backward, clip the gradient norm to ``max_grad_norm``, step; returns the norm."""
        self.policy.optimizer.zero_grad()
        loss.backward()
        norm = torch.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
        self.policy.optimizer.step()
        return float(norm)
