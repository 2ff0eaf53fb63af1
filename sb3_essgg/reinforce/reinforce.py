"""REINFORCE with normalised Monte-Carlo returns (thesis 5.1, eq. 8); no critic.

Each rollout steps all envs until ``n_episodes`` episodes have *ended* (an episode joins the
batch only when complete; one still running carries over to the next batch). The update
replays the batch of whole episodes from zero memory as one padded sequence batch and
minimises −mean_t(Ĝ_t · log π(a_t|h_t)) − ``ent_coef``·mean_t H, G_t = Σ_k γ^k r_{t+k}, with
``normalize_returns``:

* ``"batch"`` (or ``True``): Ĝ = (G − mean(G)) / (std(G) + 1e-8) over all steps of the batch
  (population std), eq. 8 as written;
* ``"episode"``: within each episode, Ĝ = (G − mean(G)) / max(std(G), 0.01) with the sample
  std (1 for a one-step episode, whose Ĝ is 0 anyway) — the thesis code's rule, with
  ``n_episodes=1`` one update after every episode;
* ``"none"`` (or ``False``): Ĝ = G.

Batches are strictly on-policy: with ``n_envs=1`` (the thesis's single worker) a batch closes
exactly when its last episode ends; with more envs the episodes still running when a batch
closes are dropped at the update (their early steps were acted by the old parameters), and each
env's next episode starts a fresh one. ``train/skipped_steps`` logs the env steps so dropped
(they still count in ``num_timesteps``). ``on_policy=False`` keeps the older behaviour: running
episodes carry into the next batch, their first steps one update old.
"""

from __future__ import annotations

from typing import Any, ClassVar, TypeVar

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.vec_env import VecEnv

import sb3_essgg.reinforce.policies as policies  # noqa: E402  (module, not the package)
from sb3_essgg.common.sequence.base import SequenceOnPolicyAlgorithm, policy_aliases_of
from sb3_essgg.common.sequence.buffers import EpisodeBuffer
from sb3_essgg.common.sequence.type_aliases import EpisodeBatch
from sb3_essgg.policies import SequenceActorPolicy

SelfREINFORCE = TypeVar("SelfREINFORCE", bound="REINFORCE")


#: The ``normalize_returns`` rules (see the module docstring).
RETURN_NORMALISATIONS = ("batch", "episode", "none")


def normalise_returns(returns: torch.Tensor, eps: float = 1e-8) -> torch.Tensor:
    """(G − mean) / (std + eps) over the batch (population std: one step gives 0, not NaN)."""
    return (returns - returns.mean()) / (returns.std(unbiased=False) + eps)


def normalise_per_episode(returns: torch.Tensor, mask: torch.Tensor,
                          floor: float = 0.01) -> torch.Tensor:
    """Each episode's (G − mean) / max(std, ``floor``), sample std (1 for a one-step episode).

    :param returns: (M,) the batch's G_t, row-major over the (T, N) ``mask`` (as
        :class:`~sb3_essgg.common.sequence.type_aliases.EpisodeBatch` holds them).
    :param mask: (T, N) bool, the valid steps of each of the N episodes.
    """
    padded = returns.new_zeros(mask.shape)
    padded[mask] = returns
    n = mask.sum(0).to(returns.dtype)
    mean = padded.sum(0) / n
    dev = (padded - mean) * mask
    var = (dev ** 2).sum(0) / (n - 1).clamp(min=1)
    std = torch.where(n > 1, var.sqrt(), torch.ones_like(var)).clamp(min=floor)
    return (dev / std)[mask]


def check_normalisation(value: bool | str) -> str:
    """``normalize_returns`` as one of :data:`RETURN_NORMALISATIONS` (``True`` is ``"batch"``,
    ``False`` ``"none"``)."""
    if isinstance(value, bool):
        return "batch" if value else "none"
    if value not in RETURN_NORMALISATIONS:
        raise ValueError(f"normalize_returns={value!r}: expected one of "
                         f"{RETURN_NORMALISATIONS} (or True / False)")
    return str(value)


class REINFORCE(SequenceOnPolicyAlgorithm):
    """Monte-Carlo policy gradient for actor-only sequence policies
    (:class:`~sb3_essgg.policies.SequenceActorPolicy`: LSTM, Transformer or none; no critic).
    Defaults are the thesis values (Table 8, Table 2's REINFORCE columns).

    :param policy: the policy class or its name in :mod:`sb3_essgg.reinforce.policies`:
        ``"SequencePolicy"`` (core from ``policy_kwargs["sequence_model"]``, default LSTM),
        ``"MultiInputLstmPolicy"``, ``"MultiInputTransformerPolicy"``, ``"MultiInputPolicy"``
        (feed-forward). All are actor-only.
    :param env: the environment (a Gymnasium env, a VecEnv, or a registered id).
    :param learning_rate: Adam's learning rate, or a schedule of the remaining progress
        (thesis: 1e-4).
    :param n_episodes: complete episodes per update, N in eq. 8 (the thesis leaves it open:
        10, one macro-episode, in :mod:`sb3_essgg.zoo.thesis`).
    :param gamma: discount γ of the returns G_t (thesis: 0.99).
    :param ent_coef: entropy bonus (thesis: 0, plain REINFORCE).
    :param max_grad_norm: gradient-norm clip (thesis: 0.5).
    :param normalize_returns: ``"batch"`` / ``True`` (standardise G over the batch's steps,
        eq. 8), ``"episode"`` (within each episode, floor 0.01: the thesis code) or
        ``"none"`` / ``False`` (see the module docstring).
    :param on_policy: drop the episodes still running when a batch closes, so every batch step
        was acted by the parameters being updated (only matters with more than one env).
    :param stats_window_size: episodes averaged in the ``rollout/*`` logs (SB3's default 100).
    :param tensorboard_log: TensorBoard log folder, or ``None`` for none.
    :param policy_kwargs: keyword arguments of the policy (see
        :class:`~sb3_essgg.policies.SequenceActorPolicy`).
    :param verbose: 0 silent, 1 training info, 2 debug.
    :param seed: seed of the random generators (Python, NumPy, PyTorch, env).
    :param device: PyTorch device; ``"auto"`` (default, as SB3) picks CUDA when available.
    :param _init_setup_model: build the network at construction (SB3's internal flag; ``False``
        when loading).
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = policy_aliases_of(policies)
    needs_critic: ClassVar[bool] = False
    policy: SequenceActorPolicy
    rollout_buffer: EpisodeBuffer  # type: ignore[assignment]

    def __init__(self, policy: str | type[SequenceActorPolicy], env: GymEnv | str,
                 learning_rate: float | Schedule = 1e-4, n_episodes: int = 10,
                 gamma: float = 0.99, ent_coef: float = 0.0, max_grad_norm: float = 0.5,
                 normalize_returns: bool | str = True, on_policy: bool = True,
                 stats_window_size: int = 100,
                 tensorboard_log: str | None = None, policy_kwargs: dict[str, Any] | None = None,
                 verbose: int = 0, seed: int | None = None, device: torch.device | str = "auto",
                 _init_setup_model: bool = True) -> None:
        if n_episodes < 1:
            raise ValueError(f"n_episodes={n_episodes!r}: expected ≥ 1")
        # n_steps is unused (rollouts end on episodes); vf_coef/gae_lambda belong to critics.
        super().__init__(policy, env, learning_rate=learning_rate, n_steps=1, gamma=gamma,
                         gae_lambda=1.0, ent_coef=ent_coef, vf_coef=0.0,
                         max_grad_norm=max_grad_norm, use_sde=False, sde_sample_freq=-1,
                         stats_window_size=stats_window_size, tensorboard_log=tensorboard_log,
                         policy_kwargs=policy_kwargs, verbose=verbose, seed=seed,
                         device=device, _init_setup_model=False,
                         supported_action_spaces=(spaces.Discrete, spaces.MultiDiscrete))
        self.n_episodes = int(n_episodes)
        self.normalize_returns = normalize_returns
        check_normalisation(normalize_returns)
        self.on_policy = bool(on_policy)
        if _init_setup_model:
            self._setup_model()

    def _make_buffer(self) -> EpisodeBuffer:
        return self._episode_buffer(self.n_episodes, self.on_policy)

    def _collect_rollouts(self, env: VecEnv, callback: BaseCallback,
                          rollout_buffer: EpisodeBuffer, n_rollout_steps: int) -> bool:
        """Step until ``n_episodes`` episodes are complete (``n_rollout_steps`` is ignored)."""
        return self._collect_episodes(env, callback, rollout_buffer)

    def evaluate_batch(self, batch: EpisodeBatch) -> tuple[torch.Tensor, torch.Tensor]:
        """The training forward pass: (log_prob (M,), entropy (M,)) of the batch's steps."""
        _, log_prob, entropy = self._replay_episodes(batch)
        return log_prob, entropy

    def return_weights(self, batch: EpisodeBatch) -> torch.Tensor:
        """(M,) the Ĝ_t that weight log π in the loss, by ``normalize_returns``."""
        rule = check_normalisation(self.normalize_returns)
        if rule == "batch":
            return normalise_returns(batch.returns)
        if rule == "episode":
            return normalise_per_episode(batch.returns, batch.mask)
        return batch.returns

    def train(self) -> None:
        """One gradient step on the batch of complete episodes (dropout on); none when the
        budget ran out before an episode completed."""
        if not self.rollout_buffer.complete:
            return
        self._start_update()
        batch = self.rollout_buffer.batch()
        log_prob, entropy = self.evaluate_batch(batch)
        weights = self.return_weights(batch)
        policy_loss = -(weights * log_prob).mean()
        entropy_loss = -entropy.mean()
        loss = policy_loss + self.ent_coef * entropy_loss
        grad_norm = self._clip_and_step(loss)
        self._n_updates += 1
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/policy_loss", policy_loss.item())
        self.logger.record("train/entropy_loss", entropy_loss.item())
        self.logger.record("train/entropy", -entropy_loss.item())
        self.logger.record("train/loss", loss.item())
        self.logger.record("train/grad_norm", grad_norm)
        self.logger.record("train/batch_episodes", len(batch.lengths))
        self.logger.record("train/batch_steps", int(batch.lengths.sum()))
        self.logger.record("train/skipped_steps", self.rollout_buffer.skipped_steps)
        self.logger.record("train/return_mean", float(np.mean(batch.episode_returns)))

    def learn(self: SelfREINFORCE, total_timesteps: int, callback: MaybeCallback = None,
              log_interval: int | None = 1, tb_log_name: str = "REINFORCE",
              reset_num_timesteps: bool = True, progress_bar: bool = False) -> SelfREINFORCE:
        return super().learn(total_timesteps=total_timesteps, callback=callback,
                             log_interval=log_interval, tb_log_name=tb_log_name,
                             reset_num_timesteps=reset_num_timesteps,
                             progress_bar=progress_bar)
