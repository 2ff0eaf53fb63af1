"""``SequenceActorCriticPolicy``: the thesis navigation policy (6.2.2) as an SB3 policy.

Per step the features extractor (default :class:`~sb3_essgg.features.ESSGGExtractor`) encodes
the observation; a sequence core (:mod:`sb3_essgg.policies.cores`: 2-layer LSTM 512, causal
Transformer, or none) runs over the episode; a shared trunk (two Linear–LayerNorm–ReLU blocks of
512) feeds a policy head and a value head of the same shape (Linear–LayerNorm–ReLU, then SB3's
``action_net`` / ``value_net`` as the final Linear) over the MultiDiscrete action.

Subclass of SB3's ``ActorCriticPolicy`` with sb3-contrib's recurrent calling convention:
``forward(obs, state, episode_starts)``, ``evaluate_actions(obs, actions, state,
episode_starts)``, ``predict(obs, state=None, episode_start=None, deterministic=False)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.distributions import Distribution
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from torch import nn

from sb3_essgg.features import ESSGGExtractor
from sb3_essgg.policies.cores import SEQUENCE_MODELS, SeqState, make_core


def ln_relu_blocks(in_dim: int, dims: Sequence[int]) -> nn.Sequential:
    """Linear–LayerNorm–ReLU blocks of widths ``dims``."""
    layers: list[nn.Module] = []
    for d in dims:
        layers += [nn.Linear(in_dim, d), nn.LayerNorm(d), nn.ReLU()]
        in_dim = d
    return nn.Sequential(*layers)


class ThesisTrunk(nn.Module):
    """Shared MLP trunk + the hidden part of the policy and value heads; the interface of SB3's
    ``MlpExtractor`` (``forward``, ``forward_actor``, ``forward_critic``, ``latent_dim_*``).

    (N, in_dim) → ((N, latent_dim_pi), (N, latent_dim_vf)).
    """

    def __init__(self, in_dim: int, trunk: Sequence[int], pi: Sequence[int],
                 vf: Sequence[int]) -> None:
        super().__init__()
        self.shared_net = ln_relu_blocks(in_dim, trunk)
        out = trunk[-1] if trunk else in_dim
        self.policy_net, self.value_net = ln_relu_blocks(out, pi), ln_relu_blocks(out, vf)
        self.latent_dim_pi = pi[-1] if pi else out
        self.latent_dim_vf = vf[-1] if vf else out

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        z = self.shared_net(x)
        return self.policy_net(z), self.value_net(z)

    def forward_actor(self, x: torch.Tensor) -> torch.Tensor:
        return self.policy_net(self.shared_net(x))

    def forward_critic(self, x: torch.Tensor) -> torch.Tensor:
        return self.value_net(self.shared_net(x))


class SequenceActorCriticPolicy(ActorCriticPolicy):
    """Actor-critic policy with a sequence core over the episode's history.

    Args:
        sequence_model: ``"lstm"`` | ``"transformer"`` | ``"none"``.
        hidden_dim: LSTM hidden size / Transformer d_model (512). n_layers: 2.
        n_heads, ff_dim, dropout: Transformer (4, 512, 0.1).
        context_window: Transformer context in steps, current one included (40 = max_steps).
        trunk_arch: widths of the shared Linear–LayerNorm–ReLU blocks ((512, 512)).
        net_arch: ``dict(pi=[512], vf=[512])``: hidden blocks of each head before its final
            Linear (SB3's convention; a list means the same for both).
        ortho_init: SB3's orthogonal init; off by default because it would also re-initialise
            a pretrained ResNet inside the features extractor.
        optimizer_class, optimizer_kwargs: Adam with SB3's eps 1e-5 and ``fused=True`` by
            default (same update, one kernel for all parameters).
        Other arguments as in SB3's ``ActorCriticPolicy``.

    Observations inside one call are ``T × B`` steps flattened time-major (step-major); the
    state and ``episode_starts`` give the layout (see :mod:`sb3_essgg.policies.cores`).
    """

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Space,
                 lr_schedule: Schedule, sequence_model: str = "lstm", hidden_dim: int = 512,
                 n_layers: int = 2, n_heads: int = 4, ff_dim: int = 512, dropout: float = 0.1,
                 context_window: int = 40, trunk_arch: Sequence[int] = (512, 512),
                 net_arch: list[int] | dict[str, list[int]] | None = None,
                 activation_fn: type[nn.Module] = nn.ReLU, ortho_init: bool = False,
                 features_extractor_class: type[BaseFeaturesExtractor] = ESSGGExtractor,
                 features_extractor_kwargs: dict[str, Any] | None = None,
                 share_features_extractor: bool = True, normalize_images: bool = True,
                 optimizer_class: type[torch.optim.Optimizer] = torch.optim.Adam,
                 optimizer_kwargs: dict[str, Any] | None = None, **kwargs: Any) -> None:
        if sequence_model not in SEQUENCE_MODELS:
            raise ValueError(f"sequence_model={sequence_model!r}: expected one of "
                             f"{SEQUENCE_MODELS}")
        if not share_features_extractor:
            raise ValueError("SequenceActorCriticPolicy shares one extractor and one core "
                             "between actor and critic (thesis Figure 17)")
        # Read by _build_mlp_extractor, which the parent constructor calls.
        self.sequence_model = sequence_model
        self.core_kwargs = dict(hidden_dim=hidden_dim, n_layers=n_layers, n_heads=n_heads,
                                ff_dim=ff_dim, dropout=dropout, context_window=context_window)
        self.trunk_arch = list(trunk_arch)
        if optimizer_kwargs is None and optimizer_class is torch.optim.Adam:
            # SB3's Adam default (eps 1e-5) with the fused kernel: one pass over all 15 M
            # thesis parameters instead of a Python loop (22 vs 62 ms per update on a CPU).
            optimizer_kwargs = {"eps": 1e-5, "fused": True}
        super().__init__(observation_space, action_space, lr_schedule,
                         net_arch=net_arch if net_arch is not None else dict(pi=[512], vf=[512]),
                         activation_fn=activation_fn, ortho_init=ortho_init,
                         features_extractor_class=features_extractor_class,
                         features_extractor_kwargs=features_extractor_kwargs,
                         share_features_extractor=True, normalize_images=normalize_images,
                         optimizer_class=optimizer_class, optimizer_kwargs=optimizer_kwargs,
                         **kwargs)

    def _build_mlp_extractor(self) -> None:
        self.sequence_core = make_core(self.sequence_model, self.features_dim,
                                       **self.core_kwargs)
        arch = self.net_arch
        pi, vf = (arch.get("pi", []), arch.get("vf", [])) if isinstance(arch, dict) else (
            arch, arch)
        self.mlp_extractor = ThesisTrunk(self.sequence_core.out_dim, self.trunk_arch, pi, vf)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(sequence_model=self.sequence_model, trunk_arch=self.trunk_arch,
                    **self.core_kwargs)
        return data

    # -- state ----------------------------------------------------------------------------
    def initial_state(self, n_envs: int) -> SeqState:
        """Zero memory for ``n_envs`` episodes (an empty tuple for ``"none"``)."""
        return self.sequence_core.initial_state(n_envs, self.device)

    # -- core computation -----------------------------------------------------------------
    def _latent(self, obs: PyTorchObs, state: SeqState, episode_starts: torch.Tensor,
                mask: torch.Tensor | None = None, return_state: bool = True
                ) -> tuple[torch.Tensor, SeqState]:
        """Core outputs of every step in ``obs``.

        Args:
            obs: N steps; N = T·B flattened time-major, or with ``mask`` the N = mask.sum()
                valid entries of a padded (T, B) layout in row-major order.
            state: memory before step 0 of each of the B sequences.
            episode_starts: (T, B) or, for T = 1, (B,).
            mask: optional (T, B) bool of valid (non-padding) entries; padding must follow
                the valid steps of its sequence (it is fed zeros and never read).

        Returns: ((N, out_dim) core outputs, state after step T − 1).
        """
        features = self.extract_features(obs)
        starts = episode_starts.reshape(-1, episode_starts.shape[-1]).float()
        steps, batch = starts.shape
        if self.sequence_model == "none":
            return features, ()
        if mask is None:
            seq = features.reshape(steps, batch, -1)
        else:
            seq = features.new_zeros(steps, batch, features.shape[-1])
            seq[mask] = features
        out, state = self.sequence_core(seq, starts, state, return_state)
        out = out.reshape(steps * batch, -1) if mask is None else out[mask]
        return out, state

    def act(self, obs: PyTorchObs, state: SeqState, episode_starts: torch.Tensor,
            deterministic: bool = False
            ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, SeqState]:
        """One step for B envs: (actions (B, 2), values (B, 1), log_prob (B,), entropy (B,),
        new state). ``episode_starts`` (B,)."""
        latent, state = self._latent(obs, state, episode_starts.reshape(1, -1))
        latent_pi, latent_vf = self.mlp_extractor(latent)
        dist = self._get_action_dist_from_latent(latent_pi)
        actions = dist.get_actions(deterministic=deterministic)
        log_prob, entropy = dist.log_prob(actions), dist.entropy()
        actions = actions.reshape((-1, *self.action_space.shape))
        return actions, self.value_net(latent_vf), log_prob, entropy, state

    def forward(self, obs: PyTorchObs, state: SeqState, episode_starts: torch.Tensor,
                deterministic: bool = False
                ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, SeqState]:
        """(actions, values, log_prob, new state), like sb3-contrib's recurrent policy."""
        actions, values, log_prob, _, state = self.act(obs, state, episode_starts,
                                                       deterministic)
        return actions, values, log_prob, state

    def evaluate_actions(self, obs: PyTorchObs, actions: torch.Tensor, state: SeqState,
                         episode_starts: torch.Tensor, mask: torch.Tensor | None = None
                         ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Training path over whole sequences: (values (N, 1), log_prob (N,), entropy (N,)).
        Layout as in :meth:`_latent`; ``actions`` (N, 2)."""
        latent, _ = self._latent(obs, state, episode_starts, mask, return_state=False)
        latent_pi, latent_vf = self.mlp_extractor(latent)
        dist = self._get_action_dist_from_latent(latent_pi)
        return self.value_net(latent_vf), dist.log_prob(actions), dist.entropy()

    def get_distribution(self, obs: PyTorchObs, state: SeqState,
                         episode_starts: torch.Tensor) -> tuple[Distribution, SeqState]:
        latent, state = self._latent(obs, state, episode_starts.reshape(1, -1))
        return self._get_action_dist_from_latent(self.mlp_extractor.forward_actor(latent)), state

    def predict_values(self, obs: PyTorchObs, state: SeqState,
                       episode_starts: torch.Tensor) -> torch.Tensor:
        """Values (B, 1) of one step per env."""
        latent, _ = self._latent(obs, state, episode_starts.reshape(1, -1), return_state=False)
        return self.value_net(self.mlp_extractor.forward_critic(latent))

    def _predict(self, observation: PyTorchObs, state: SeqState, episode_starts: torch.Tensor,
                 deterministic: bool = False) -> tuple[torch.Tensor, SeqState]:
        dist, state = self.get_distribution(observation, state, episode_starts)
        return dist.get_actions(deterministic=deterministic), state

    def predict(self, observation: np.ndarray | dict[str, np.ndarray],
                state: tuple[np.ndarray, ...] | None = None,
                episode_start: np.ndarray | None = None, deterministic: bool = False
                ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Actions for one observation ((2,)) or a VecEnv batch ((n_envs, 2)) and the next
        state (numpy tuple; ``None`` for ``"none"``). ``state=None`` means zero memory;
        ``episode_start`` (n_envs,) resets it where true, as in RecurrentPPO."""
        self.set_training_mode(False)
        obs, vectorized = self.obs_to_tensor(observation)
        first = obs[next(iter(obs))] if isinstance(obs, dict) else obs
        n_envs = first.shape[0]
        if state is None:
            tstate = self.initial_state(n_envs)
        else:
            tstate = tuple(torch.as_tensor(np.asarray(s), device=self.device) for s in state)
        starts = np.zeros(n_envs, dtype=bool) if episode_start is None else episode_start
        starts_t = torch.as_tensor(np.asarray(starts, dtype=np.float32).reshape(n_envs),
                                   device=self.device)
        with torch.no_grad():
            actions, tstate = self._predict(obs, tstate, starts_t, deterministic)
        actions_np = actions.cpu().numpy().reshape((-1, *self.action_space.shape))
        if not vectorized:
            actions_np = actions_np.squeeze(axis=0)
        out_state = tuple(s.cpu().numpy() for s in tstate) if tstate else None
        return actions_np, out_state
